#include "eval/metrics.h"

#include <algorithm>
#include <cmath>

#include "core/status.h"

namespace px {

std::vector<float> luma(std::span<const Rgba8> rgb) {
  std::vector<float> out(rgb.size());
  for (std::size_t i = 0; i < rgb.size(); ++i)
    out[i] = 0.299f * float(red(rgb[i])) + 0.587f * float(green(rgb[i])) + 0.114f * float(blue(rgb[i]));
  return out;
}

namespace {

constexpr double kC1 = (0.01 * 255) * (0.01 * 255), kC2 = (0.03 * 255) * (0.03 * 255);

double ssim_from_moments(double mx, double my, double vx, double vy, double cxy) {
  return ((2 * mx * my + kC1) * (2 * cxy + kC2)) / ((mx * mx + my * my + kC1) * (vx + vy + kC2));
}

}  // namespace

double ssim(std::span<const float> x, std::span<const float> y, int w, int h) {
  PX_ASSERT(x.size() == std::size_t(w) * h && y.size() == x.size());
  constexpr int R = 5;  // radius of the 11-tap window
  if (w < 2 * R + 1 || h < 2 * R + 1) {
    double mx = 0, my = 0;
    for (std::size_t i = 0; i < x.size(); ++i) { mx += x[i]; my += y[i]; }
    mx /= double(x.size());
    my /= double(x.size());
    double vx = 0, vy = 0, cxy = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      vx += (x[i] - mx) * (x[i] - mx); vy += (y[i] - my) * (y[i] - my); cxy += (x[i] - mx) * (y[i] - my);
    }
    const double n = double(x.size());
    return ssim_from_moments(mx, my, vx / n, vy / n, cxy / n);
  }
  double g[2 * R + 1], sum = 0;
  for (int k = -R; k <= R; ++k) sum += g[k + R] = std::exp(-k * k / (2 * 1.5 * 1.5));
  for (double& v : g) v /= sum;
  // Separable filtering of the five moment images, valid region only.
  const int vw = w - 2 * R, vh = h - 2 * R;
  std::vector<double> rows(std::size_t(5) * vw * h);
  auto row_at = [&](int m, int xx, int yy) -> double& { return rows[(std::size_t(m) * h + yy) * vw + xx]; };
  for (int yy = 0; yy < h; ++yy)
    for (int xx = 0; xx < vw; ++xx) {
      double s[5] = {0, 0, 0, 0, 0};
      for (int k = 0; k <= 2 * R; ++k) {
        const double a = x[std::size_t(yy) * w + xx + k], b = y[std::size_t(yy) * w + xx + k], gk = g[k];
        s[0] += gk * a; s[1] += gk * b; s[2] += gk * a * a; s[3] += gk * b * b; s[4] += gk * a * b;
      }
      for (int m = 0; m < 5; ++m) row_at(m, xx, yy) = s[m];
    }
  double total = 0;
  for (int yy = 0; yy < vh; ++yy)
    for (int xx = 0; xx < vw; ++xx) {
      double s[5] = {0, 0, 0, 0, 0};
      for (int k = 0; k <= 2 * R; ++k)
        for (int m = 0; m < 5; ++m) s[m] += g[k] * row_at(m, xx, yy + k);
      total += ssim_from_moments(s[0], s[1], s[2] - s[0] * s[0], s[3] - s[1] * s[1], s[4] - s[0] * s[1]);
    }
  return total / (double(vw) * vh);
}

double psnr(std::span<const float> x, std::span<const float> y) {
  PX_ASSERT(x.size() == y.size() && !x.empty());
  double se = 0;
  for (std::size_t i = 0; i < x.size(); ++i) se += double(x[i] - y[i]) * double(x[i] - y[i]);
  const double mse = se / double(x.size());
  if (mse <= 0) return kPsnrIdentical;
  return std::min(kPsnrIdentical, 10.0 * std::log10(255.0 * 255.0 / mse));
}

}  // namespace px
