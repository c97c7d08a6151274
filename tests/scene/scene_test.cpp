#include "scene/scene.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "support/fixtures.h"

namespace px {
namespace {

TEST(DefaultScene, IsAMillionColouredPointsInFrontOnAndBehindTheZpp) {
  PointCloud c = default_scene();
  EXPECT_GE(c.size(), 1000000u);
  EXPECT_EQ(c.color.size(), c.size());
  EXPECT_EQ(c.radius.size(), c.size());
  const Display d = paper_display();
  fit_to_display(c, d, FitMode::Auto);
  std::size_t front = 0, on = 0, behind = 0;
  for (float z : c.z) {
    if (z > 0.005f) ++front;
    else if (z < -0.005f) ++behind;
    else ++on;
  }
  EXPECT_GT(front, 100000u);
  EXPECT_GT(behind, 100000u);
  EXPECT_GT(on, 10000u);
  for (float r : c.radius) ASSERT_GT(r, 0.0f);
}

TEST(DefaultScene, IsDeterministicAndAnimates) {
  const PointCloud a = default_scene(), b = default_scene(), later = default_scene(1.0);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.z, b.z);
  EXPECT_EQ(a.color, b.color);
  EXPECT_EQ(a.size(), later.size());
  EXPECT_NE(a.z, later.z);
}

// The default size's parts, in the order they are made: backdrop 800 x 450, sphere 300,000,
// torus 600 x 400, five cubes of 6 x 60 x 60.
constexpr std::size_t kSphere = 360000, kTorus = 660000, kCubes = 900000, kCube = 21600;

TEST(DefaultScene, AFrameMovesOnlyTheMovingPartsAsWholes) {
  const DefaultScene scene;
  ASSERT_EQ(scene.size(), kDefaultScenePoints);
  const PointCloud a = scene.at(0.0), b = scene.at(1.3);
  EXPECT_EQ(a.color, b.color);
  EXPECT_EQ(a.radius, b.radius);
  for (std::size_t i = 0; i < kSphere; ++i) {  // the backdrop stays
    ASSERT_EQ(a.x[i], b.x[i]);
    ASSERT_EQ(a.y[i], b.y[i]);
    ASSERT_EQ(a.z[i], b.z[i]);
  }
  const double dz = 0.08 * std::sin(1.3 * 1.3);  // the sphere moves in depth, all of it, and stays a sphere
  for (std::size_t i = kSphere; i < kTorus; ++i) {
    ASSERT_EQ(a.x[i], b.x[i]);
    ASSERT_EQ(a.y[i], b.y[i]);
    ASSERT_NEAR(b.z[i] - a.z[i], dz, 1e-6) << i;
    ASSERT_NEAR(std::hypot(b.x[i] + 0.18, b.y[i] - 0.03, b.z[i] - (0.16 + dz)), 0.14, 1e-6) << i;
  }
  std::size_t torus_moved = 0;  // the torus turns about its axis: still the same tube (radii 0.13, 0.04)
  const double ct = std::cos(1.1), st = std::sin(1.1);
  for (std::size_t i = kTorus; i < kCubes; ++i) {
    const double x = b.x[i] - 0.2, yt = b.y[i] - 0.02, zt = b.z[i];
    const double y = yt * ct + zt * st, z = -yt * st + zt * ct;  // its tilt undone
    ASSERT_NEAR(std::hypot(std::hypot(x, y) - 0.13, z), 0.04, 1e-6) << i;
    torus_moved += a.x[i] != b.x[i];
  }
  EXPECT_GT(torus_moved, (kCubes - kTorus) * 9 / 10);
  for (std::size_t c = 0; c < 5; ++c) {  // each cube slides across, a cube still (side 0.07, 60 samples)
    const double dx = 0.03 * (std::sin(1.3 + double(c)) - std::sin(double(c)));
    const std::size_t first = kCubes + c * kCube;
    for (std::size_t i = first; i < first + kCube; ++i) {
      ASSERT_NEAR(b.x[i] - a.x[i], dx, 1e-6) << i;
      ASSERT_EQ(a.y[i], b.y[i]);
      ASSERT_EQ(a.z[i], b.z[i]);
    }
    const auto [lo, hi] = std::minmax_element(b.x.begin() + std::ptrdiff_t(first), b.x.begin() + std::ptrdiff_t(first + kCube));
    EXPECT_NEAR(*hi - *lo, 0.07, 1e-6) << c;  // the faces at x = +-0.035
  }
}

TEST(DefaultScene, AFrameIntoAnEarlierFramesBuffersIsTheFrameAlone) {
  const DefaultScene scene(20000);
  PointCloud out = scene.at(2.0);
  for (float& x : out.x) x += 1.0f;  // what a placement does to a frame
  out.intensity.assign(out.size(), 0.5f);
  for (double t : {0.4, 0.1, 3.0}) {
    scene.at(t, out);
    const PointCloud fresh = DefaultScene(20000).at(t);
    EXPECT_EQ(out.x, fresh.x);
    EXPECT_EQ(out.y, fresh.y);
    EXPECT_EQ(out.z, fresh.z);
    EXPECT_EQ(out.color, fresh.color);
    EXPECT_TRUE(out.intensity.empty());
  }
}

float median_radius(const PointCloud& c) {
  std::vector<float> r = c.radius;
  std::nth_element(r.begin(), r.begin() + std::ptrdiff_t(r.size() / 2), r.end());
  return r[r.size() / 2];
}

TEST(DefaultScene, ItsOwnSizeIsTheDefaultSceneExactly) {
  EXPECT_EQ(kDefaultScenePoints, 1008000u);
  for (double t : {0.0, 0.7}) {
    const PointCloud a = default_scene(t), b = default_scene(t, kDefaultScenePoints);
    EXPECT_EQ(a.size(), 1008000u);
    EXPECT_EQ(a.x, b.x);
    EXPECT_EQ(a.y, b.y);
    EXPECT_EQ(a.z, b.z);
    EXPECT_EQ(a.color, b.color);
    EXPECT_EQ(a.radius, b.radius);
    EXPECT_TRUE(b.has_file_color);
  }
}

TEST(DefaultScene, ScalesToNPointsWithRadiiFromTheSpacing) {
  const PointCloud base = default_scene(0.5);
  const Bounds bb = bounds(base);
  const float r0 = median_radius(base);
  for (std::size_t n : {std::size_t(10000), std::size_t(100000), std::size_t(2000000), std::size_t(5000000)}) {
    SCOPED_TRACE(n);
    const PointCloud c = default_scene(0.5, n);
    EXPECT_EQ(c.size(), n);  // exactly: the sphere takes up the other parts' rounding
    ASSERT_EQ(c.color.size(), c.size());
    ASSERT_EQ(c.radius.size(), c.size());
    for (float r : c.radius) ASSERT_GT(r, 0.0f);
    // The same scene: the same box (within a sample of the coarser sampling), radii scaled
    // by the spacing, 1 / sqrt(n / default) (so the surfaces stay closed).
    const double scale = std::sqrt(double(n) / double(kDefaultScenePoints));
    const Bounds b = bounds(c);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(b.min[k], bb.min[k], 0.004 / std::min(1.0, scale));
      EXPECT_NEAR(b.max[k], bb.max[k], 0.004 / std::min(1.0, scale));
    }
    EXPECT_NEAR(median_radius(c) * scale / r0, 1.0, 0.03);
  }
}

TEST(Fit, AutoCentresOnTheZppAndFills80PercentWithoutFlattening) {
  const Display d = paper_display();  // ZPP 0.3456 x 0.1944 m
  PointCloud c;
  c.origin = {1000.0, 2000.0, 3000.0};
  // 10 x 2 x 4 units: width binds (10 / 0.3456 > 2 / 0.1944).
  c.push(-5, -1, -2); c.push(5, 1, 2); c.push(0, 0, 0);
  c.radius = {0.1f, 0.1f, 0.1f};
  const Placement p = fit_to_display(c, d, FitMode::Auto);
  const double s = 0.8 * 0.3456 / 10;
  EXPECT_NEAR(p.scale, s, 1e-12);
  EXPECT_NEAR(p.centre[0], 1000.0, 1e-9);
  EXPECT_NEAR(c.x[1] - c.x[0], 0.8 * 0.3456, 1e-6);
  EXPECT_NEAR(c.z[1], 2 * s, 1e-6);  // depth scaled by the same factor
  EXPECT_NEAR(c.z[0], -2 * s, 1e-6);
  EXPECT_NEAR(c.radius[0], 0.1 * s, 1e-7);
  EXPECT_EQ(c.origin[0], 0.0);
  // Height binds for a tall cloud.
  PointCloud t;
  t.push(0, -3, 0); t.push(1, 3, 0);
  EXPECT_NEAR(fit_to_display(t, d, FitMode::Auto).scale, 0.8 * 0.1944 / 6, 1e-12);
}

TEST(Fit, NoneKeepsFileCoordinatesAsMetres) {
  PointCloud c;
  c.origin = {0.5, 0.0, -0.25};
  c.push(0.01f, 0.02f, 0.03f);
  fit_to_display(c, paper_display(), FitMode::None);
  EXPECT_FLOAT_EQ(c.x[0], 0.51f);
  EXPECT_FLOAT_EQ(c.y[0], 0.02f);
  EXPECT_FLOAT_EQ(c.z[0], -0.22f);
}

TEST(Shading, LitSideIsBrighterAndHeightSetsTheHue) {
  PointCloud c;
  c.push(0, 0, 0); c.push(0, 0, 0); c.push(0, 1, 0);
  const float k = 1.0f / std::sqrt(1.0125f);
  // Point 0 faces the light, point 1 away from it (the opposite normal).
  shade_by_shape(c, {{-0.35f * k, 0.5f * k, 0.8f * k}, {0.35f * k, -0.5f * k, -0.8f * k}, {-0.35f * k, 0.5f * k, 0.8f * k}});
  EXPECT_EQ(c.color[0], pack_rgba(68, 1, 84));       // bottom of the ramp, fully lit
  // Facing away: the ambient term alone, 0.2 of the ramp's bottom (68, 1, 84) x 0.2 =
  // (13.6, 0.2, 16.8), rounded.
  EXPECT_EQ(c.color[1], pack_rgba(14, 0, 17));
  EXPECT_EQ(c.color[2], pack_rgba(253, 231, 37));    // top of the ramp
}

TEST(Attributes, UncolouredCloudsGetRadiiAndShapeColours) {
  PointCloud c = test::plane(-0.5, 0.5, -0.5, 0.5, 0.0, 50, 50);
  c.color.clear();
  c.radius.clear();
  complete_attributes(c);
  ASSERT_EQ(c.radius.size(), c.size());
  ASSERT_EQ(c.color.size(), c.size());
  // Interior of a grid with spacing h = 0.02: mean 8-NN distance (4 h + 4 sqrt(2) h) / 8.
  const std::size_t mid = 25 * 50 + 25;
  EXPECT_NEAR(c.radius[mid], kRadiusPerSpacing * 0.02 * (1 + std::sqrt(2.0)) / 2, 1e-6);
  EXPECT_NE(c.color[0], c.color[c.size() - 1]);  // bottom and top of the ramp
}

}  // namespace
}  // namespace px
