#include "eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <map>
#include <random>

#include <gtest/gtest.h>

#include "eval/chart.h"

namespace px {
namespace {

std::vector<float> random_image(int w, int h, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 255.0f);
  std::vector<float> v(std::size_t(w) * h);
  for (float& x : v) x = u(rng);
  return v;
}

TEST(Ssim, IdenticalImagesScoreOne) {
  const auto x = random_image(48, 27, 1);
  EXPECT_NEAR(ssim(x, x, 48, 27), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(psnr(x, x), kPsnrIdentical);
}

TEST(Ssim, ConstantImagesByHand) {
  // Two flat images, 100 and 110: every window has zero variance and covariance, so
  // SSIM = (2 * 100 * 110 + C1) / (100^2 + 110^2 + C1) * (C2 / C2), C1 = (0.01 * 255)^2 = 6.5025:
  // 22006.5025 / 22106.5025 = 0.99547640...
  const double want = 22006.5025 / 22106.5025;
  EXPECT_NEAR(want, 0.9954764, 1e-7);
  for (auto [w, h] : {std::pair{48, 27}, std::pair{8, 6}}) {  // windowed, and global (< 11 px)
    const std::vector<float> x(std::size_t(w) * h, 100.0f), y(std::size_t(w) * h, 110.0f);
    EXPECT_NEAR(ssim(x, y, w, h), want, 1e-9) << w << "x" << h;
  }
  // PSNR of a uniform error of 5: 10 log10(255^2 / 25) = 34.1514 dB.
  const std::vector<float> x(100, 50.0f), y(100, 55.0f);
  EXPECT_NEAR(psnr(x, y), 34.1514, 1e-4);
}

TEST(Ssim, ContrastChangeByHand) {
  // y = 2x - mean(x) keeps the mean and doubles the deviation: in every window
  // sigma_y = 2 sigma_x and sigma_xy = 2 sigma_x^2, so with C2 negligible against the
  // variances, SSIM -> (4 sigma_x^2) / (5 sigma_x^2) = 0.8 (luminance term 1).
  std::vector<float> x(48 * 27), y(48 * 27);
  for (int j = 0; j < 27; ++j)
    for (int i = 0; i < 48; ++i) {
      x[std::size_t(j) * 48 + i] = ((i + j) % 2) ? 200.0f : 56.0f;  // mean 128, sigma 72
      y[std::size_t(j) * 48 + i] = ((i + j) % 2) ? 272.0f : -16.0f;
    }
  // Exact: (2 * 72^2 * 2 + C2) / (72^2 + 4 * 72^2 + C2), C2 = 58.5225; the luminance term is 1
  // up to the checkerboard's window mean differing slightly from 128 (tolerance below).
  const double c2 = 58.5225, s2 = 72.0 * 72.0;
  EXPECT_NEAR(ssim(x, y, 48, 27), (4 * s2 + c2) / (5 * s2 + c2), 2e-3);
}

TEST(Ssim, IsSymmetricAndDropsWithNoise) {
  const auto x = random_image(60, 40, 2);
  auto y = x;
  std::mt19937 rng(3);
  std::normal_distribution<float> n(0.0f, 20.0f);
  for (float& v : y) v += n(rng);
  const double a = ssim(x, y, 60, 40), b = ssim(y, x, 60, 40);
  EXPECT_DOUBLE_EQ(a, b);
  // The value computed independently with scikit-image 0.19.3 on these same two images
  // (dumped by this code with libstdc++'s mt19937 / distributions):
  // structural_similarity(x, y, data_range=255, gaussian_weights=True, sigma=1.5,
  // use_sample_covariance=False) = 0.9613638042102403.
  EXPECT_NEAR(a, 0.9613638042102403, 1e-9);
  EXPECT_DOUBLE_EQ(psnr(x, y), psnr(y, x));
}

TEST(Chart, HeatMapAndPlotDrawWhatTheyAreGiven) {
  const Rgba8 kBlack = pack_rgba(0, 0, 0), kWhite = pack_rgba(255, 255, 255);
  std::vector<double> v(16, 0.9);
  v[5] = 1.0;
  v[6] = std::nan("");
  const Image<Rgba8> h = heat_map(v, 4, 4, 0.9, 1.0, "SSIM");
  EXPECT_GT(h.width, 4 * 160);
  // The cell of view (1, 1) is the top of the ramp, view (0, 0) the bottom, (2, 1) grey.
  // These pixel offsets (the grid at (60, 50), cells of 640 / 4 pixels) are chart.cpp's own
  // layout constants, not an independent expectation; the legend check below is.
  const int cell = 640 / 4;
  EXPECT_EQ(h.at(60 + cell + cell / 2, 50 + cell + cell / 2), ramp_color(1.0));
  EXPECT_EQ(h.at(60 + cell / 2, 50 + cell / 2), ramp_color(0.0));
  EXPECT_EQ(h.at(60 + 2 * cell + cell / 2, 50 + cell + cell / 2), pack_rgba(225, 225, 225));
  // The legend lies inside the image, whatever the layout: some column holds the ramp's
  // top colour above its bottom colour (the colour scale), right of every grid cell; tick
  // labels (black) follow right of it; and nothing touches the image's right or bottom edge.
  int scale_x = -1;
  for (int x = h.width - 1; x >= 0 && scale_x < 0; --x) {
    int top = -1, bottom = -1;
    for (int y = 0; y < h.height; ++y) {
      if (top < 0 && h.at(x, y) == ramp_color(1.0)) top = y;
      if (h.at(x, y) == ramp_color(0.0)) bottom = y;
    }
    if (top >= 0 && bottom > top) scale_x = x;
  }
  ASSERT_GE(scale_x, 0) << "no colour scale";
  int last_cell_x = -1, last_label_x = -1;
  for (int y = 0; y < h.height; ++y)
    for (int x = 0; x < h.width; ++x) {
      if (h.at(x, y) == pack_rgba(225, 225, 225)) last_cell_x = std::max(last_cell_x, x);  // the NaN cell
      if (x > scale_x && h.at(x, y) == kBlack) last_label_x = std::max(last_label_x, x);
    }
  EXPECT_GT(scale_x, last_cell_x);
  EXPECT_GT(last_label_x, scale_x) << "no tick labels right of the scale";
  for (int y = 0; y < h.height; ++y) EXPECT_EQ(h.at(h.width - 1, y), kWhite) << "right edge, row " << y;
  for (int x = 0; x < h.width; ++x) EXPECT_EQ(h.at(x, h.height - 1), kWhite) << "bottom edge, column " << x;

  // The scatter plot: each series in a colour of its own (not grey), B's point at a larger x
  // (right) and a larger y (up) than A's, and both inside the image.
  const Image<Rgba8> p = scatter_plot({{10, 0.95, "A", 0}, {1000, 0.99, "B", 1}}, "T", "X", "Y");
  EXPECT_EQ(p.width, 900);
  struct Sum { double x = 0, y = 0; int n = 0; };
  std::map<Rgba8, Sum> coloured;
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x) {
      const Rgba8 c = p.at(x, y);
      if (red(c) == green(c) && green(c) == blue(c)) continue;  // white, black, greys
      Sum& s = coloured[c];
      s.x += x; s.y += y; ++s.n;
    }
  ASSERT_EQ(coloured.size(), 2u) << "one colour per series";
  const Sum a = coloured.begin()->second, b = std::next(coloured.begin())->second;
  const bool a_left = a.x / a.n < b.x / b.n;
  const Sum& left = a_left ? a : b;
  const Sum& right = a_left ? b : a;
  EXPECT_GT(right.x / right.n - left.x / left.n, 100) << "10 and 1000 on a log axis are far apart";
  EXPECT_LT(right.y / right.n, left.y / left.n) << "B (y 0.99) is above A (y 0.95)";
}

}  // namespace
}  // namespace px
