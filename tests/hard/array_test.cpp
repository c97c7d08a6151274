// The camera array: a parallel array (viewing distance infinite) and a very short one
// (0.3 m); 1 x 1, 2 x 2, 1 x 80, 80 x 1 and 100 x 100 views; lens pitch unequal in x and y;
// a panel that is not a whole number of lenses.
//
// One closed form covers every array (docs/geometry.md sec. 3): a point of parallax depth q
// moves (s_b - s_a) q L / W pixels between views a and b, whatever D (finite or not), the
// view count or the lens shape, so the tests measure that shift in each configuration by
// every path. Degenerate grids have no special case in the code: with one view column the
// MDIBR corner references coincide (interpolation weight 0, display slopes equal), and with
// 1 x 1 or 2 x 2 views every view is a reference and must come out exactly as MVR renders it.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "hard/hard_support.h"
#include "support/fixtures.h"

namespace px {
namespace {

const Rgba8 kWhite = pack_rgba(255, 255, 255);

// A white patch of parallax depth q centred on the ZPP's centre, fx x fy of the ZPP's size.
// A plane 1 cm behind the panel and a white square 2 cm in front of it: depth for the warp.
PointCloud plane_and_square() {
  PointCloud c = test::plane(-0.06, 0.06, -0.04, 0.04, -0.01, 200, 150);
  test::append(c, hard::flat(-0.01, 0.01, -0.01, 0.01, 0.02, 40, 40, kWhite));
  return c;
}

PointCloud patch_at_q(const Display& d, double q, double fx, double fy, int n = 80) {
  const double D = d.viewing_distance_m;
  const double Z = d.infinite_distance() ? -q : -q * D / (D - q);
  const double m = d.infinite_distance() ? 1.0 : D / (D - Z);
  const double hx = 0.5 * fx * d.zpp_width_m() / m, hy = 0.5 * fy * d.zpp_height_m() / m;
  return hard::flat(-hx, hx, -hy, hy, Z, n, n, kWhite);
}

// Intensity-weighted centroid of a view, pixels.
std::pair<double, double> centroid(const ViewSet& s, ViewId v) {
  double sum = 0, sx = 0, sy = 0;
  const auto view = s.view(v);
  for (std::size_t i = 0; i < view.size(); ++i) {
    const double w = red(view[i]);
    sum += w;
    sx += w * (double(i % std::size_t(s.view_w)) + 0.5);
    sy += w * (double(i / std::size_t(s.view_w)) + 0.5);
  }
  return {sx / sum, sy / sum};
}

// The patch moves by the closed form between the extreme views of the middle row (and, in a
// second render, of the middle column), in MVR and in MDIBR (whose middle views are warped,
// not references). q is chosen per axis so the shift is px_shift pixels, a whole number of
// subsamples: the patch's edges then fall the same way in both views and MVR's centroid is
// exact to float rounding.
void expect_shift_by_formula(const Display& d, const std::string& what, double px_shift = 3.0) {
  const int nx = d.views_x(), ny = d.views_y();
  for (int axis = 0; axis < 2; ++axis) {
    const int n = axis == 0 ? nx : ny;
    if (n < 2) continue;
    const double ds = axis == 0 ? d.slope_x(nx - 1) - d.slope_x(0) : d.slope_y(0) - d.slope_y(ny - 1);
    const double per_q = axis == 0 ? ds * d.lenses_x() / d.zpp_width_m() : ds * d.lenses_y() / d.zpp_height_m();
    const double q = px_shift / per_q;
    const hard::Paths p = hard::render_paths(patch_at_q(d, q, 0.3, 0.3), d, {.supersample = 8, .lod = false});
    hard::expect_sane(d, p, what);
    const ViewId first = axis == 0 ? ViewId{0, ny / 2} : ViewId{nx / 2, 0};
    const ViewId last = axis == 0 ? ViewId{nx - 1, ny / 2} : ViewId{nx / 2, ny - 1};
    for (const auto& [s, name, tol] : {std::tuple{&p.all.views, "mvr", 2e-3}, std::tuple{&p.warped.views, "mdibr", 0.05}}) {
      const auto a = centroid(*s, first), b = centroid(*s, last);
      const double along = axis == 0 ? b.first - a.first : b.second - a.second;
      const double across = axis == 0 ? b.second - a.second : b.first - a.first;
      EXPECT_NEAR(along, px_shift, tol) << what << " " << name << (axis == 0 ? " (x)" : " (y)");
      EXPECT_NEAR(across, 0.0, tol) << what << " " << name << (axis == 0 ? " (x)" : " (y)");
    }
  }
}

// A textured plane on the ZPP: the same in every view by every path, MDIBR equal to MVR.
void expect_zpp_plane_identical(const Display& d, const std::string& what, int supersample = 2, int n = 200) {
  PointCloud c = test::plane(-0.6 * d.zpp_width_m(), 0.6 * d.zpp_width_m(), -0.6 * d.zpp_height_m(),
                             0.6 * d.zpp_height_m(), 0.0, n, n);
  const hard::Paths p = hard::render_paths(c, d, {.supersample = supersample});
  hard::expect_sane(d, p, what);
  EXPECT_EQ(hard::views_unlike_first(p.all.views), 0u) << what;
  EXPECT_EQ(hard::views_unlike_first(p.lod.views), 0u) << what;
  EXPECT_EQ(p.warped.views.color, p.all.views.color) << what;
}

TEST(CameraArray, ParallelArray) {
  // D = infinity: m = 1, q = -Z, the camera slopes are directions. Expected: the shift formula
  // holds (MVR to 2e-3 px, MDIBR to 0.05 px), a ZPP plane is the same in every view.
  const Display d = test::small_display(32, 18, 7, 7, std::numeric_limits<double>::infinity());
  expect_shift_by_formula(d, "parallel");
  expect_zpp_plane_identical(d, "parallel");
}

TEST(CameraArray, VeryShortViewingDistance) {
  // D = 0.3 m (validate() accepts D > 0.02 m): the cameras span +-0.11 m at 0.3 m, the near
  // plane is 0.29 m in front of the panel. Same expectations.
  const Display d = test::small_display(32, 18, 7, 7, 0.3);
  expect_shift_by_formula(d, "D = 0.3");
  expect_zpp_plane_identical(d, "D = 0.3");
  // And a scene reaching 28 cm towards the cameras (1 cm short of the near plane): finite
  // and sane in every path.
  PointCloud c = test::plane(-0.06, 0.06, -0.04, 0.04, -0.02, 200, 150);
  test::append(c, hard::flat(-0.001, 0.001, -0.001, 0.001, 0.28, 20, 20, kWhite));
  const hard::Paths p = hard::render_paths(c, d);
  hard::expect_sane(d, p, "D = 0.3 near");
  EXPECT_EQ(p.culled, 0u);
}

TEST(CameraArray, UnequalLensPitch) {
  // 9 x 5 pixels per lens: 9 x 5 views, tan(fov_y / 2) = tan(fov / 2) 5 / 9; the shift
  // formula holds along each axis with its own slope step.
  const Display d = test::small_display(24, 16, 9, 5);
  EXPECT_NEAR(d.tan_half_fov_y(), std::tan(20.0 * M_PI / 180) * 5 / 9, 1e-12);
  expect_shift_by_formula(d, "9x5 lenses");
  expect_zpp_plane_identical(d, "9x5 lenses");
}

TEST(CameraArray, OneByOneViewIsTheEiaItself) {
  // One view: the EIA is that view, pixel for pixel, and MDIBR's four references are all the
  // view itself (weights 0): equal to MVR for any scene, here one with depth.
  const Display d = test::small_display(16, 9, 1, 1);
  const PointCloud c = plane_and_square();
  const hard::Paths p = hard::render_paths(c, d);
  hard::expect_sane(d, p, "1x1");
  EXPECT_EQ(p.all.eia.data, p.all.views.color);
  EXPECT_EQ(p.warped.views.color, p.all.views.color);
  EXPECT_EQ(p.warped.holes->holes, 0u);
}

TEST(CameraArray, TwoByTwoViewsAreTheFourReferences) {
  const Display d = test::small_display(16, 9, 2, 2);
  const PointCloud c = plane_and_square();
  const hard::Paths p = hard::render_paths(c, d);
  hard::expect_sane(d, p, "2x2");
  EXPECT_EQ(p.warped.views.color, p.all.views.color);
  EXPECT_GT(hard::views_unlike_first(p.all.views), 0u);
}

TEST(CameraArray, OneByEightyAndEightyByOneViews) {
  // Lenses 1 pixel wide and 80 high (and the transpose). The vertical field of view follows
  // the lens shape: tan(fov_y / 2) = tan(20 deg) 80 = 29.1 (176 degrees) for 1 x 80, and
  // tan(20 deg) / 80 for 80 x 1; the slopes stay finite and the shift formula holds.
  for (const auto& [rx, ry] : {std::pair{1, 80}, std::pair{80, 1}}) {
    const Display d = test::small_display(16, 9, rx, ry);
    const std::string what = std::to_string(rx) + "x" + std::to_string(ry);
    EXPECT_NEAR(d.tan_half_fov_y(), std::tan(20.0 * M_PI / 180) * ry / rx, 1e-9) << what;
    expect_shift_by_formula(d, what);
    expect_zpp_plane_identical(d, what);
  }
}

TEST(CameraArray, HundredByHundredViews) {
  // 10,000 views of 4 x 3 pixels (a 400 x 300 panel). Expected: every view round-trips through
  // the EIA in every path, a ZPP plane is identical in all of them, MDIBR equals MVR on it.
  const Display d = test::small_display(4, 3, 100, 100);
  ASSERT_EQ(d.view_count(), 10000);
  expect_zpp_plane_identical(d, "100x100", 2, 80);
  // A scene with depth: MDIBR's 9,996 warped views stay close to MVR (below).
  PointCloud c = test::plane(-0.08, 0.08, -0.06, 0.06, -0.005, 80, 60);
  test::append(c, hard::flat(-0.01, 0.01, -0.01, 0.01, 0.005, 20, 20, kWhite));
  const hard::Paths p = hard::render_paths(c, d, {.lod = false});
  hard::expect_sane(d, p, "100x100 depth");
  EXPECT_GT(hard::views_unlike_first(p.all.views), 100u);
  // Close, pixel by pixel (views of 4 x 3 are too small for SSIM's window): the mean error of
  // a channel under 10 of 255 (6.7 measured) and no pixel off by more than 80 (58 measured).
  double sum = 0, worst = 0;
  for (std::size_t i = 0; i < p.all.views.color.size(); ++i) {
    const Rgba8 t = p.all.views.color[i], w = p.warped.views.color[i];
    for (const auto& [x, y] : {std::pair{red(t), red(w)}, std::pair{green(t), green(w)}, std::pair{blue(t), blue(w)}}) {
      const double e = std::fabs(double(x) - double(y));
      sum += e;
      worst = std::max(worst, e);
    }
  }
  EXPECT_LT(sum / (3.0 * double(p.all.views.color.size())), 10.0);
  EXPECT_LE(worst, 80.0);
}

TEST(CameraArray, PartialLensesAtTheEdgeAreBackgroundAndChangeNoView) {
  // A panel 3 pixels wider and 4 taller than its whole 5 x 5-pixel lenses, same pixel pitch.
  // Documented behaviour (docs/geometry.md sec. 1): the lens array, hence the ZPP, is the
  // whole lenses from the top-left pixel; the partial columns and rows belong to no view and
  // are background in every path (expect_sane checks it); the views equal those of the panel
  // cut to its whole lenses.
  const Display whole = test::small_display(16, 9, 5, 5);
  Display partial = whole;
  partial.panel_px_x += 3;
  partial.panel_px_y += 4;
  partial.panel_width_m = whole.panel_width_m * partial.panel_px_x / whole.panel_px_x;
  ASSERT_EQ(partial.lenses_x(), 16);
  ASSERT_EQ(partial.lenses_y(), 9);
  ASSERT_DOUBLE_EQ(partial.zpp_width_m(), whole.zpp_width_m());
  const PointCloud c = plane_and_square();
  const hard::Paths a = hard::render_paths(c, whole), b = hard::render_paths(c, partial);
  hard::expect_sane(partial, b, "partial lenses");
  EXPECT_EQ(b.all.views.color, a.all.views.color);
  EXPECT_EQ(b.lod.views.color, a.lod.views.color);
  EXPECT_EQ(b.warped.views.color, a.warped.views.color);
}

}  // namespace
}  // namespace px
