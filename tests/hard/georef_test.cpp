// Georeferenced scans: coordinates near (500,000, 4,000,000) m (UTM-like) with millimetre
// detail must place and render as the same scan at the origin does.
//
// Why it works: positions are float offsets from a double origin (core/point_cloud.h); the
// readers take the first point as the origin (io/ply.cpp) and fit_to_display subtracts the
// centre in double before rounding (scene.cpp). Expected outcome, and what is asserted: the
// placed display-space positions agree with the origin scan's to 6e-9 m (the float step of
// the scan's offsets up to 0.2 m, 1.5e-8 m, times the fit's scale 0.4; measured: 3.7e-9 m),
// and every image of every path is
// identical, pixel for pixel, to the origin scan's: a shift of nanometres moves no splat edge
// across a subsample centre here. The negative control (float coordinates without the origin)
// shows the comparison can fail.
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "hard/hard_support.h"
#include "io/ply.h"
#include "scene/scene.h"
#include "support/fixtures.h"

namespace px {
namespace {

// A 0.2 m x 0.2 m scan patch with millimetre detail: points every 1 mm, relief in 1 mm steps
// over 8 mm tiles, a 4 mm colour checker. Local coordinates, metres, double.
struct Scan {
  std::vector<std::array<double, 3>> p;
  std::vector<Rgba8> c;
};

Scan scan_patch() {
  Scan s;
  constexpr int n = 200;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      s.p.push_back({0.001 * i, 0.001 * j, 0.001 * ((i / 8 + j / 8) % 3)});
      const bool dark = (i / 4 + j / 4) % 2;
      s.c.push_back(dark ? pack_rgba(30, 40, 160) : pack_rgba(240, 210, 60 + 60 * ((i / 8) % 3)));
    }
  return s;
}

// The scan moved by `offset` (double), stored as the readers store it: the first point as the
// origin, float offsets from it rounded once.
PointCloud georeferenced(const Scan& s, std::array<double, 3> offset) {
  PointCloud c;
  for (int k = 0; k < 3; ++k) c.origin[k] = offset[k] + s.p[0][k];
  for (std::size_t i = 0; i < s.p.size(); ++i) {
    double w[3];
    for (int k = 0; k < 3; ++k) w[k] = offset[k] + s.p[i][k];  // world coordinates, as a file holds them
    c.push(float(w[0] - c.origin[0]), float(w[1] - c.origin[1]), float(w[2] - c.origin[2]));
  }
  c.color = s.c;
  c.has_file_color = true;
  return c;
}

// complete_attributes (radii from the k-NN spacing) and fit_to_display, as `parallax render` does.
PointCloud placed(PointCloud c, const Display& d) {
  complete_attributes(c);
  fit_to_display(c, d, FitMode::Auto);
  return c;
}

const Display kDisplay = test::small_display(64, 36, 4, 4);  // 1 subpixel = 1 mm of the scan

TEST(Georeferenced, UtmScanRendersIdenticallyToTheSameScanAtTheOrigin) {
  const Scan s = scan_patch();
  const PointCloud ref = placed(georeferenced(s, {0, 0, 0}), kDisplay);
  const hard::Paths r = hard::render_paths(ref, kDisplay, {.supersample = 4});
  hard::expect_sane(kDisplay, r, "origin");
  ASSERT_GT(hard::views_unlike_first(r.all.views), 0u);  // the relief shows parallax
  for (const std::array<double, 3> offset :
       {std::array<double, 3>{500000, 4000000, 0}, std::array<double, 3>{499999.123, 4000000.789, 312.5},
        std::array<double, 3>{-500000.25, -4000000.5, -1000}}) {
    const std::string what = std::to_string(offset[0]) + ", " + std::to_string(offset[1]);
    const PointCloud geo = placed(georeferenced(s, offset), kDisplay);
    ASSERT_EQ(geo.size(), ref.size());
    double worst = 0;
    for (std::size_t i = 0; i < geo.size(); ++i)
      worst = std::max({worst, std::fabs(double(geo.x[i]) - ref.x[i]), std::fabs(double(geo.y[i]) - ref.y[i]),
                        std::fabs(double(geo.z[i]) - ref.z[i])});
    EXPECT_LT(worst, 6e-9) << what << ": display-space positions, metres";
    const hard::Paths g = hard::render_paths(geo, kDisplay, {.supersample = 4});
    hard::expect_sane(kDisplay, g, what);
    EXPECT_EQ(hard::differing_pixels(g.all.views, r.all.views), 0u) << what << " (mvr)";
    EXPECT_EQ(hard::differing_pixels(g.lod.views, r.lod.views), 0u) << what << " (lod)";
    EXPECT_EQ(hard::differing_pixels(g.warped.views, r.warped.views), 0u) << what << " (mdibr)";
  }
}

TEST(Georeferenced, PlyAtUtmCoordinatesReadsAndRendersLikeTheOriginScan) {
  // The file path: an ASCII PLY with the coordinates printed to 0.1 mm, read by parse_ply
  // (double, then offsets from the first point).
  const Scan s = scan_patch();
  std::string text = "ply\nformat ascii 1.0\nelement vertex " + std::to_string(s.p.size()) +
                     "\nproperty double x\nproperty double y\nproperty double z\n"
                     "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
  char line[160];
  for (std::size_t i = 0; i < s.p.size(); ++i) {
    std::snprintf(line, sizeof line, "%.4f %.4f %.4f %u %u %u\n", 500000.0 + s.p[i][0], 4000000.0 + s.p[i][1],
                  250.0 + s.p[i][2], red(s.c[i]), green(s.c[i]), blue(s.c[i]));
    text += line;
  }
  StatusOr<PointCloud> read = parse_ply({text.data(), text.size()}, "utm.ply");
  ASSERT_TRUE(read.ok()) << read.status().message();
  const PointCloud& c = read.value();
  EXPECT_EQ(c.origin[0], 500000.0);
  EXPECT_EQ(c.origin[1], 4000000.0);
  for (std::size_t i = 0; i < c.size(); ++i) {  // offsets hold the millimetres
    ASSERT_NEAR(c.x[i], s.p[i][0], 2e-8);
    ASSERT_NEAR(c.y[i], s.p[i][1], 2e-8);
    ASSERT_NEAR(c.z[i], s.p[i][2], 2e-8);
  }
  const PointCloud ref = placed(georeferenced(s, {0, 0, 0}), kDisplay);
  const hard::Paths r = hard::render_paths(ref, kDisplay, {.supersample = 4, .lod = false});
  const hard::Paths g = hard::render_paths(placed(c, kDisplay), kDisplay, {.supersample = 4, .lod = false});
  EXPECT_EQ(hard::differing_pixels(g.all.views, r.all.views), 0u);
  EXPECT_EQ(hard::differing_pixels(g.warped.views, r.warped.views), 0u);
}

TEST(Georeferenced, FloatCoordinatesWithoutTheOriginWouldLoseTheDetail) {
  // Negative control: the same scan stored as plain floats at UTM scale (no double origin).
  // A float near 4,000,000 has a step of 0.25 m (0.03 m near 500,000): the 0.2 m patch
  // collapses onto a few positions, and the comparison above would fail by far.
  const Scan s = scan_patch();
  PointCloud naive;
  for (const auto& p : s.p) naive.push(float(500000.0 + p[0]), float(4000000.0 + p[1]), float(p[2]));
  naive.color = s.c;
  naive.has_file_color = true;
  const PointCloud ref = placed(georeferenced(s, {0, 0, 0}), kDisplay);
  const hard::Paths r = hard::render_paths(ref, kDisplay, {.lod = false});
  const hard::Paths g = hard::render_paths(placed(naive, kDisplay), kDisplay, {.lod = false});
  EXPECT_GT(hard::differing_pixels(g.all.views, r.all.views), r.all.views.color.size() / 4);
  EXPECT_LT(hard::min_view_ssim(g.all.views, r.all.views), 0.5);
}

}  // namespace
}  // namespace px
