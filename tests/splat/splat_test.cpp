#include "splat/splat.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "scene/scene.h"
#include "support/fixtures.h"

namespace px {
namespace {

PointCloud one_point(double x, double y, double z, float radius, Rgba8 c) {
  PointCloud p;
  p.push(float(x), float(y), float(z));
  p.color.push_back(c);
  p.radius.push_back(radius);
  return p;
}

bool covered(const SplatTarget& t, int x, int y) { return std::isfinite(key_depth(t.key.at(x, y))); }

TEST(Splat, DepthKeySortsLikeTheFloat) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1e6f, 1e6f);
  std::vector<float> v = {-std::numeric_limits<float>::infinity(), -1.0f, -0.0f, 0.0f, 1e-30f, 1.0f,
                          std::numeric_limits<float>::infinity()};
  for (int i = 0; i < 1000; ++i) v.push_back(u(rng) * (i % 3 ? 1.0f : 1e-6f));
  for (float a : v) {
    EXPECT_EQ(key_depth(std::uint64_t(depth_key(a)) << 32), a);
    for (int k = 0; k < 5; ++k) {
      const float b = v[std::size_t(rng() % v.size())];
      if (a < b) { EXPECT_LT(depth_key(a), depth_key(b)) << a << " " << b; }
      if (a > b) { EXPECT_GT(depth_key(a), depth_key(b)) << a << " " << b; }
    }
  }
}

TEST(Splat, ASubpixelPointCoversTheSubpixelThatContainsIt) {
  const Display d = test::small_display(16, 9, 4, 4);
  const PointCloud c = one_point(0.0123, -0.0071, -0.01, 0.0f, pack_rgba(255, 255, 255));
  const int S = 4;
  const SplatPoints pts = prepare_splat_points(c, d, S);
  ASSERT_EQ(pts.size(), 1u);
  const ViewId v{3, 1};
  const Projection pr = project(d, v, 0.0123, -0.0071, -0.01);
  SplatTarget t;
  t.reset(d.lenses_x() * S, d.lenses_y() * S, pack_rgba(0, 0, 0));
  splat_points(pts, 0, 1, d.slope_x(v.a), d.slope_y(v.b), t);
  const int sx = int(std::floor(pr.u * S)), sy = int(std::floor(pr.v * S));
  int count = 0;
  for (int y = 0; y < t.key.height; ++y)
    for (int x = 0; x < t.key.width; ++x) count += covered(t, x, y);
  EXPECT_EQ(count, 1);
  EXPECT_TRUE(covered(t, sx, sy));
  EXPECT_NEAR(key_depth(t.key.at(sx, sy)), pr.q, 1e-7);
  // One subsample of 16 is white: the pixel is 255 / 16 = 15.9 -> 16 grey.
  std::vector<Rgba8> out(std::size_t(d.lenses_x()) * d.lenses_y());
  resolve_view(t, S, out);
  EXPECT_EQ(red(out[std::size_t(sy / S) * d.lenses_x() + sx / S]), 16);
}

TEST(Splat, EllipseCoversExactlyTheCentresInsideIt) {
  const Display d = test::small_display(16, 9, 4, 4);
  const int S = 4;
  // A radius of 2.3 subpixels at the ZPP: 0.1 m / 64 subpixels per metre -> r = 2.3 * 0.1 / 64.
  const double r = 2.3 * d.zpp_width_m() / (d.lenses_x() * S);
  const PointCloud c = one_point(0.0011, 0.0007, 0.0, float(r), pack_rgba(255, 0, 0));
  const SplatPoints pts = prepare_splat_points(c, d, S);
  EXPECT_NEAR(pts.rx[0], 2.3, 1e-5);
  EXPECT_NEAR(pts.ry[0], 2.3, 1e-5);  // square pixels, square lenses: a circle
  SplatTarget t;
  t.reset(d.lenses_x() * S, d.lenses_y() * S, 0);
  splat_points(pts, 0, 1, 0.0, 0.0, t);
  for (int y = 0; y < t.key.height; ++y)
    for (int x = 0; x < t.key.width; ++x) {
      const double dx = x + 0.5 - pts.u0[0], dy = y + 0.5 - pts.v0[0];
      const bool inside = dx * dx + dy * dy <= 2.3 * 2.3 * (1 + 1e-6);
      const bool containing = x == int(pts.u0[0]) && y == int(pts.v0[0]);
      EXPECT_EQ(covered(t, x, y), inside || containing) << x << "," << y;
    }
}

TEST(Splat, NearestWinsWhateverThePointOrder) {
  const Display d = test::small_display(16, 9, 4, 4);
  PointCloud c = one_point(0.0, 0.0, -0.01, 0.002f, pack_rgba(255, 0, 0));         // far, red
  test::append(c, one_point(0.0005, 0.0, 0.01, 0.002f, pack_rgba(0, 255, 0)));    // near, green
  PointCloud rev = one_point(0.0005, 0.0, 0.01, 0.002f, pack_rgba(0, 255, 0));
  test::append(rev, one_point(0.0, 0.0, -0.01, 0.002f, pack_rgba(255, 0, 0)));
  SplatTarget t1, t2;
  for (auto* t : {&t1, &t2}) t->reset(64, 36, 0);
  const SplatPoints p1 = prepare_splat_points(c, d, 4), p2 = prepare_splat_points(rev, d, 4);
  splat_points(p1, 0, 2, 0.1, 0.0, t1);
  splat_points(p2, 0, 2, 0.1, 0.0, t2);
  EXPECT_EQ(t1.key.data, t2.key.data);
  // Every subsample the near (green) splat covers alone is green with the far one too;
  // the far (red) one shows only where the near one is absent.
  SplatTarget alone;
  alone.reset(64, 36, 0);
  splat_points(p2, 0, 1, 0.1, 0.0, alone);
  int green = 0, red_seen = 0;
  for (std::size_t k = 0; k < alone.key.data.size(); ++k) {
    if (std::isfinite(key_depth(alone.key.data[k]))) { ++green; EXPECT_EQ(key_color(t1.key.data[k]), pack_rgba(0, 255, 0)); }
    red_seen += key_color(t1.key.data[k]) == pack_rgba(255, 0, 0);
  }
  EXPECT_GT(green, 3);
  EXPECT_GT(red_seen, 0);
}

TEST(Splat, PointsAtOrBehindTheNearPlaneAndNonFinitePointsAreCulled) {
  const Display d = test::small_display(16, 9, 4, 4);
  PointCloud c = one_point(0, 0, 2.0, 0.001f, 1);                                   // camera plane
  test::append(c, one_point(0, 0, 5.0, 0.001f, 2));                                 // behind cameras
  test::append(c, one_point(std::numeric_limits<double>::quiet_NaN(), 0, 0, 0.001f, 3));
  test::append(c, one_point(0, 0, 2.0 - kNearPlaneM / 2, 0.001f, 4));               // inside near
  test::append(c, one_point(0, 0, 0.5, 0.001f, 5));                                 // fine
  const SplatPoints pts = prepare_splat_points(c, d, 2);
  EXPECT_EQ(pts.size(), 1u);
  EXPECT_EQ(pts.culled, 4u);
  EXPECT_EQ(pts.color[0], 5u);
  for (float v : {pts.u0[0], pts.v0[0], pts.du[0], pts.dv[0], pts.rx[0], pts.q[0]}) EXPECT_TRUE(std::isfinite(v));
}

TEST(Splat, DenseJitteredPlaneWithKnnRadiiHasNoHoles) {
  // Grid spacing h = 1.5 mm, each point jittered by up to 0.1 h per axis: every spot of the
  // plane lies within h / sqrt(2) + 0.1 sqrt(2) h = 0.85 h of a point. The k-NN rule
  // (kRadiusPerSpacing x mean 8-NN distance, 1.21 h here) must close every gap.
  const Display d = test::small_display(32, 18, 4, 4);  // 0.78 mm subpixels at S = 4
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> jitter(-0.1, 0.1);
  const double h = 0.0015, half = 0.03, z = 0.02;
  PointCloud c;
  for (int j = 0; j * h < 2 * half; ++j)
    for (int i = 0; i * h < 2 * half; ++i) {
      c.push(float(-half + (i + jitter(rng)) * h), float(-half + (j + jitter(rng)) * h), float(z));
      c.color.push_back(pack_rgba(200, 200, 200));
    }
  complete_attributes(c);
  ASSERT_EQ(c.radius.size(), c.size());
  const int S = 4;
  const SplatPoints pts = prepare_splat_points(c, d, S);
  for (ViewId v : {ViewId{0, 0}, ViewId{3, 3}, ViewId{1, 2}}) {
    SplatTarget t;
    t.reset(d.lenses_x() * S, d.lenses_y() * S, 0);
    splat_points(pts, 0, pts.size(), d.slope_x(v.a), d.slope_y(v.b), t);
    // One spacing in from the plane's edges, in this view's subpixels.
    const Projection lo = project(d, v, -half + h, half - h, z), hi = project(d, v, half - 2 * h, -half + 2 * h, z);
    int holes = 0, inside = 0;
    // The plane's interior, clipped to the view (the plane is taller than the view).
    const int y0 = std::max(0, int(std::ceil(lo.v * S))), y1 = std::min(t.key.height, int(hi.v * S));
    const int x0 = std::max(0, int(std::ceil(lo.u * S))), x1 = std::min(t.key.width, int(hi.u * S));
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        ++inside;
        holes += !covered(t, x, y);
      }
    EXPECT_GT(inside, 1000);
    EXPECT_EQ(holes, 0) << "view " << v.a << "," << v.b;
  }
}

}  // namespace
}  // namespace px
