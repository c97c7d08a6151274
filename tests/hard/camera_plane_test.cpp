// Points on, in front of and behind the camera plane, and at the near plane.
//
// The cameras sit on the plane Z = D; a point is drawn only when its distance from that plane,
// z = D - Z, exceeds the near distance kNearPlaneM = 0.01 m (display.h). prepare_splat_points
// culls everything else before any division can blow up: behind the cameras (z < 0), on their
// plane (z = 0, where m = D / z is infinite), on or inside the near plane, and non-finite
// values. What survives has m <= D / 0.01 (200 at 2 m): finite splats. The parallel array
// (D = infinity) has no camera plane and culls nothing finite. Pixel indices are clipped in
// float before any conversion to int, so no splat, however large or far off, wraps around.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "hard/hard_support.h"
#include "support/fixtures.h"

namespace px {
namespace {

constexpr double kD = 2.0;
const Rgba8 kGrey = pack_rgba(120, 120, 120), kRed = pack_rgba(250, 20, 20);

// A backdrop 1 cm behind the panel, wider than every view's frustum.
PointCloud backdrop() { return hard::flat(-0.07, 0.07, -0.05, 0.05, -0.01, 140, 100, kGrey); }

void add(PointCloud& c, double x, double y, double z, float radius, Rgba8 col = kRed) {
  c.push(float(x), float(y), float(z));
  c.color.push_back(col);
  c.radius.push_back(radius);
}

TEST(CameraPlane, PointsBehindOnAndInsideTheNearPlaneAreCulledInEveryPath) {
  // Expected: each hazard is culled (counted in SplatPoints::culled), so every image of every
  // path equals the backdrop's alone, pixel for pixel.
  const Display d = test::small_display(16, 9, 5, 5, kD);
  const PointCloud clean = backdrop();
  PointCloud c = clean;
  add(c, 0, 0, kD + 1.0, 0.01f);                 // behind the cameras
  add(c, 0.01, 0, kD, 0.01f);                    // on the camera plane (m would be infinite)
  add(c, 0, 0.01, kD - kNearPlaneM, 0.01f);      // on the near plane (culled: z must exceed it)
  add(c, 0, 0, kD - 0.5 * kNearPlaneM, 0.01f);   // between the near plane and the cameras
  add(c, 0.02, 0, kD - 1e-7, 0.01f);             // a hair in front of the cameras
  add(c, -0.3, 0.2, kD + 1e-7, 0.01f);           // a hair behind them
  const hard::Paths a = hard::render_paths(clean, d), b = hard::render_paths(c, d);
  hard::expect_sane(d, b, "near-plane hazards");
  EXPECT_EQ(b.culled, 6u);
  EXPECT_EQ(b.all.views.color, a.all.views.color);
  EXPECT_EQ(b.warped.views.color, a.warped.views.color);
  // The LOD's octree spans the hazards too (its cells change), so its images are compared with
  // the full-resolution ones: the culled points must not show up as red anywhere.
  for (Rgba8 px : b.lod.views.color) ASSERT_NE(px, kRed);
  EXPECT_GT(hard::min_view_ssim(b.lod.views, b.all.views), 0.95);
}

TEST(CameraPlane, NonFiniteCoordinatesAndRadiiAreCulled) {
  // Readers drop NaN and infinite coordinates (PointCloud::dropped), but a cloud built in code
  // can still hold them, and a radius can be anything: prepare_splat_points culls every point
  // whose splat would not be finite. Expected: the images equal the backdrop's.
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  for (double D : {kD, std::numeric_limits<double>::infinity()}) {
    const Display d = test::small_display(16, 9, 5, 5, D);
    const PointCloud clean = backdrop();
    PointCloud c = clean;
    add(c, nan, 0, 0, 0.01f);
    add(c, 0, inf, 0, 0.01f);
    add(c, 0, 0, -inf, 0.01f);  // infinitely far: m = 0, q = inf * 0
    add(c, 0, 0, inf, 0.01f);
    add(c, 0.01, 0.01, 0, nan);  // a radius that is not a number
    add(c, 0.01, 0.01, 0, inf);  // an infinite splat
    add(c, 1e37, 0, 0, 0.01f);   // a finite float, but beyond float range in subpixels
    const hard::Paths a = hard::render_paths(clean, d, {.lod = false}), b = hard::render_paths(c, d, {.lod = false});
    hard::expect_sane(d, b, "non-finite");
    EXPECT_EQ(b.culled, 7u) << "D = " << D;
    EXPECT_EQ(b.all.views.color, a.all.views.color) << "D = " << D;
    EXPECT_EQ(b.warped.views.color, a.warped.views.color) << "D = " << D;
  }
}

TEST(CameraPlane, PointJustInFrontOfTheNearPlaneFillsOnlyTheViewItIsInFrontOf) {
  // A 1 mm point 1.01 cm from the camera plane, on the ray from camera (0, 0) to the ZPP's
  // centre: magnified m = 2 / 0.0101 = 198 times, it covers 0.2 m of the ZPP, more than the
  // whole 0.1 m view (0, 0), at its centre. Its parallax depth q = -394 m moves it ~57 m of the
  // ZPP to the next camera: no other view sees it. Expected: view (0, 0) is entirely red in
  // every path (for MDIBR it is a reference corner); every other view is the backdrop (MVR:
  // exactly); nothing NaN or infinite.
  const Display d = test::small_display(16, 9, 5, 5, kD);
  const double tx = d.slope_x(0) * kD, ty = d.slope_y(0) * kD, z = 0.0101, k = z / kD;
  const PointCloud clean = backdrop();
  PointCloud c = clean;
  add(c, tx * (1 - k), ty * (1 - k), kD - z, 0.001f);
  const Projection p = project(d, {0, 0}, c.x.back(), c.y.back(), c.z.back());
  ASSERT_TRUE(p.visible);
  EXPECT_NEAR(p.m, 198.0, 0.1);
  EXPECT_NEAR(p.u, 8.0, 1e-3);
  EXPECT_NEAR(p.v, 4.5, 1e-3);
  const hard::Paths a = hard::render_paths(clean, d), b = hard::render_paths(c, d);
  hard::expect_sane(d, b, "near point");
  EXPECT_EQ(b.culled, 0u);
  EXPECT_LT(b.q_min, -390.0f);
  for (const ViewSet* s : {&b.all.views, &b.lod.views, &b.warped.views})
    for (Rgba8 px : s->view({0, 0})) ASSERT_EQ(px, kRed);
  for (int v = 1; v < d.view_count(); ++v) {
    const ViewId id = ViewId::at(std::size_t(v), d.views_x());
    const auto x = b.all.views.view(id), y = a.all.views.view(id);
    EXPECT_TRUE(std::equal(x.begin(), x.end(), y.begin())) << "mvr view " << id.a << "," << id.b;
    for (Rgba8 px : b.warped.views.view(id)) ASSERT_NE(px, kRed) << "mdibr view " << id.a << "," << id.b;
  }
}

TEST(CameraPlane, SplatsLargerThanTheIntRangeCoverTheViewInsteadOfWrapping) {
  // A point whose ellipse spans ~3e9 subpixels (radius 1e7 m on the ZPP, 320 subpixels per
  // metre): every subpixel centre lies inside it. Pixel bounds computed in int would overflow
  // (undefined; on x86 they become INT_MIN and the splat vanishes); they are clipped in float
  // first. Expected: the point covers every view, in every path. And one 5e9 subpixels off
  // to the side (beyond the int range) is not drawn at all.
  for (double D : {kD, std::numeric_limits<double>::infinity()}) {
    const Display d = test::small_display(16, 9, 5, 5, D);
    PointCloud c = backdrop();
    add(c, 0, 0, 0.005, 1e7f);
    const hard::Paths b = hard::render_paths(c, d, {.lod = false});
    hard::expect_sane(d, b, "huge splat");
    for (const ViewSet* s : {&b.all.views, &b.warped.views})
      for (Rgba8 px : s->color) ASSERT_EQ(px, kRed) << "D = " << D;
    PointCloud far = backdrop();
    add(far, 5e9 / 320.0, 0, 0.005, 0.01f);
    add(far, -5e9 / 320.0, 3e9 / 320.0, 0.005, 0.01f);
    const hard::Paths f = hard::render_paths(far, d, {.lod = false});
    for (Rgba8 px : f.all.views.color) ASSERT_NE(px, kRed) << "D = " << D;
    for (Rgba8 px : f.warped.views.color) ASSERT_NE(px, kRed) << "D = " << D;
  }
}

TEST(CameraPlane, TheParallelArrayCullsNothingFinite) {
  // D = infinity: no camera plane, m = 1 and q = -Z for every Z. A red patch 10 m in front of
  // the panel is not culled; its parallax q = -10 m shifts it by s_x q 160 px per unit slope,
  // so it shows where project() says, in the views whose ray hits it.
  const Display d = test::small_display(16, 9, 5, 5, std::numeric_limits<double>::infinity());
  PointCloud c = backdrop();
  // Centred on the ray of view (2, 2) (slope 0): at Z = 10 it projects to the ZPP centre.
  test::append(c, hard::flat(-0.01, 0.01, -0.01, 0.01, 10.0, 40, 40, kRed));
  const hard::Paths b = hard::render_paths(c, d);
  hard::expect_sane(d, b, "parallel");
  EXPECT_EQ(b.culled, 0u);
  EXPECT_FLOAT_EQ(b.q_min, -10.0f);
  for (const ViewSet* s : {&b.all.views, &b.lod.views}) {
    EXPECT_EQ(hard::at(*s, {2, 2}, 8, 4), kRed);
    EXPECT_NE(hard::at(*s, {1, 2}, 8, 4), kRed);  // 0.146 slope x 10 m = 1.46 m away
  }
  // MDIBR warps what its four corner references see, and none sees a patch that moves 1.46 m
  // per view step: it is missing from every warped view (the method's limit, not a fault:
  // docs/robustness.md). The backdrop shows there instead.
  EXPECT_EQ(hard::at(b.warped.views, {2, 2}, 8, 4), kGrey);
}

}  // namespace
}  // namespace px
