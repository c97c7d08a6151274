// Image quality against the ground truth: SSIM (Wang et al. 2004) and PSNR, on luma.
#pragma once

#include <span>
#include <vector>

#include "core/point_cloud.h"

namespace px {

// BT.601 luma, 0..255: 0.299 R + 0.587 G + 0.114 B.
std::vector<float> luma(std::span<const Rgba8> rgb);

// Mean SSIM of two w x h luma images: 11 x 11 Gaussian window (sigma 1.5, truncated at
// 3.5 sigma), K1 = 0.01, K2 = 0.03, dynamic range 255, population (not sample) variances,
// averaged over the pixels whose window lies inside the image (5 pixels in from each edge),
// as scikit-image's structural_similarity(gaussian_weights=True, sigma=1.5,
// use_sample_covariance=False, data_range=255) computes it. Images smaller than the window
// use one window over the whole image (plain global statistics).
double ssim(std::span<const float> x, std::span<const float> y, int w, int h);

// PSNR in dB of luma y against x (peak 255); identical images give kPsnrIdentical.
inline constexpr double kPsnrIdentical = 100.0;
double psnr(std::span<const float> x, std::span<const float> y);

}  // namespace px
