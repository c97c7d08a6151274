#include "render/frame_renderer.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "scene/scene.h"
#include "support/fixtures.h"

namespace px {
namespace {

test::RenderedFrame render(const PointCloud& c, const Display& d, int supersample = 4) {
  return test::render_frame(c, d, Method::Mvr, supersample);
}

// Intensity-weighted centroid (pixels, centre of pixel (0,0) at (0.5, 0.5)) of a view.
std::pair<double, double> centroid(std::span<const Rgba8> view, int w) {
  double sum = 0, sx = 0, sy = 0;
  for (std::size_t i = 0; i < view.size(); ++i) {
    const double v = red(view[i]);
    sum += v;
    sx += v * (double(i % std::size_t(w)) + 0.5);
    sy += v * (double(i / std::size_t(w)) + 0.5);
  }
  return {sx / sum, sy / sum};
}

PointCloud white_patch(double cx, double cy, double z, double size, int n) {
  PointCloud p = test::plane(cx - size / 2, cx + size / 2, cy - size / 2, cy + size / 2, z, n, n, false);
  for (Rgba8& c : p.color) c = pack_rgba(255, 255, 255);
  return p;
}

TEST(Mvr, PlaneOnTheZeroParallaxPlaneLooksTheSameInEveryView) {
  const Display d = test::small_display(16, 9, 5, 5);
  const test::RenderedFrame f = render(test::plane(-0.03, 0.035, -0.02, 0.021, 0.0, 300, 200), d);
  const auto ref = f.views.view({0, 0});
  std::size_t lit = 0;
  for (Rgba8 c : ref) lit += c != pack_rgba(0, 0, 0);
  EXPECT_GT(lit, ref.size() / 2);
  for (int b = 0; b < d.views_y(); ++b)
    for (int a = 0; a < d.views_x(); ++a) {
      const auto v = f.views.view({a, b});
      EXPECT_TRUE(std::equal(v.begin(), v.end(), ref.begin())) << "view " << a << "," << b;
    }
}

TEST(Mvr, PatchAtKnownDepthMovesByTheFormulaBetweenViews) {
  // ZPP 0.1 m over 32 lenses (320 px per metre), 9 x 9 views: views 0 and 8 differ in slope by
  // ds = 8 * 2 tan(20 deg) / 9 = 0.647058. A patch whose parallax depth is
  // q = 4 px / (ds * 320 px/m) = 0.0193182 m (Z = -q D / (D - q) = -1.95072 cm for D = 2 m,
  // Z = -q for the parallel array) must move exactly 4 px: 32 subpixels at S = 8, so view 8
  // is view 0 shifted and the centroids differ by 4 px to within float rounding.
  for (double D : {2.0, std::numeric_limits<double>::infinity()}) {
    const Display d = test::small_display(32, 18, 9, 9, D);
    const double ds = d.slope_x(8) - d.slope_x(0);
    EXPECT_NEAR(ds, 0.647058, 1e-6);
    const double q = 4.0 * d.zpp_width_m() / (ds * d.lenses_x());
    const double Z = std::isinf(D) ? -q : -q * D / (D - q);
    const test::RenderedFrame f = render(white_patch(0.004, 0.003, Z, 0.012, 120), d, 8);
    const auto c0 = centroid(f.views.view({0, 4}), f.views.view_w), c8 = centroid(f.views.view({8, 4}), f.views.view_w);
    EXPECT_NEAR(c8.first - c0.first, 4.0, 1e-3) << "D = " << D;  // behind the panel: moves with the camera
    EXPECT_NEAR(c8.second - c0.second, 0.0, 1e-3);
    // Vertically the slope step is ds * 9 / 9 (square lenses) and 18 lenses span H = 0.05625 m:
    // the same q moves (s_y(0) - s_y(8)) q L_y / H = ds q 320 = 4 px down.
    const auto r0 = centroid(f.views.view({4, 0}), f.views.view_w), r8 = centroid(f.views.view({4, 8}), f.views.view_w);
    EXPECT_NEAR(r8.second - r0.second, 4.0, 1e-3) << "D = " << D;
    EXPECT_NEAR(r8.first - r0.first, 0.0, 1e-3);
  }
}

TEST(Mvr, NearSurfaceOccludesFarSurfaceInEveryView) {
  const Display d = test::small_display(16, 9, 5, 5);
  PointCloud c = test::plane(-0.04, 0.04, -0.025, 0.025, -0.01, 300, 200, false);  // far, yellow
  PointCloud near = test::plane(-0.01, 0.01, -0.01, 0.01, 0.01, 100, 100, false);
  for (Rgba8& col : near.color) col = pack_rgba(255, 0, 0);
  test::append(c, near);
  const test::RenderedFrame f = render(c, d);
  for (int b = 0; b < d.views_y(); ++b)
    for (int a = 0; a < d.views_x(); ++a) {
      const Projection p = project(d, {a, b}, 0.0, 0.0, 0.01);  // the near square's centre
      const Rgba8 px = f.views.view({a, b})[std::size_t(p.v) * f.views.view_w + std::size_t(p.u)];
      EXPECT_EQ(px, pack_rgba(255, 0, 0)) << "view " << a << "," << b;
    }
}

TEST(Mvr, EdgesAreAntiAliased) {
  // A white plane on the ZPP whose right edge falls exactly half-way across pixel 10:
  // that pixel averages 2 of 4 subsample columns, 255 / 2 -> 128.
  const Display d = test::small_display(16, 9, 3, 3);
  const double px_w = d.zpp_width_m() / d.lenses_x();
  const double edge = (10.5 - 8.0) * px_w;  // u = 10.5
  PointCloud c = test::plane(-0.04, edge, -0.02, 0.02, 0.0, 800, 400, false);
  for (Rgba8& col : c.color) col = pack_rgba(255, 255, 255);
  for (float& r : c.radius) r = 0.0f;  // no overshoot past the edge: point samples only
  const test::RenderedFrame f = render(c, d, 4);
  const auto v = f.views.view({1, 1});
  const int row = 4;
  EXPECT_EQ(red(v[std::size_t(row) * 16 + 9]), 255);
  EXPECT_EQ(red(v[std::size_t(row) * 16 + 10]), 128);
  EXPECT_EQ(red(v[std::size_t(row) * 16 + 11]), 0);
}

PointCloud random_scene(std::uint32_t seed, std::size_t n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  PointCloud c;
  for (std::size_t i = 0; i < n; ++i) {
    c.push(float(0.05 * u(rng)), float(0.03 * u(rng)), float(0.03 * u(rng)));
    c.color.push_back(pack_rgba(std::uint8_t(rng()), std::uint8_t(rng()), std::uint8_t(rng())));
    c.radius.push_back(float(0.002 * (u(rng) + 1.0)));
  }
  return c;
}

TEST(Mvr, EveryViewReadBackOutOfTheEiaEqualsTheRenderedView) {
  Display d = test::small_display(12, 9, 8, 6);
  d.panel_px_x += 5;  // partial lens column too
  const test::RenderedFrame f = render(random_scene(5, 20000), d);
  ASSERT_EQ(f.eia.width, d.panel_px_x);
  std::vector<Rgba8> back(f.views.view_pixels());
  for (int b = 0; b < d.views_y(); ++b)
    for (int a = 0; a < d.views_x(); ++a) {
      extract_view(d, f.eia, {a, b}, back);
      const auto v = f.views.view({a, b});
      ASSERT_TRUE(std::equal(back.begin(), back.end(), v.begin())) << "view " << a << "," << b;
    }
  // Adjacent views differ: the scene has depth.
  const auto v0 = f.views.view({0, 0}), v1 = f.views.view({7, 5});
  EXPECT_FALSE(std::equal(v0.begin(), v0.end(), v1.begin()));
}

TEST(Mvr, OutputDoesNotDependOnThreadCountOrPointOrder) {
  const Display d = test::small_display(16, 9, 6, 6);
  PointCloud c = random_scene(11, 30000);
  const test::RenderedFrame many = render(c, d);
  test::RenderedFrame one;
  {
    tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
    one = render(c, d);
  }
  EXPECT_EQ(many.eia.data, one.eia.data);
  // Reversed point order: nearest wins, equal depths break ties by colour, not by order.
  PointCloud r;
  for (std::size_t i = c.size(); i-- > 0;) {
    r.push(c.x[i], c.y[i], c.z[i]);
    r.color.push_back(c.color[i]);
    r.radius.push_back(c.radius[i]);
  }
  EXPECT_EQ(render(r, d).eia.data, many.eia.data);
}

TEST(Mvr, DefaultSceneHasParallaxAndFillsTheViews) {
  const Display d = test::small_display(48, 27, 4, 4);
  PointCloud c = default_scene();
  fit_to_display(c, d, FitMode::Auto);
  const test::RenderedFrame f = render(c, d, 2);
  const auto left = f.views.view({0, 2}), right = f.views.view({3, 2});
  EXPECT_FALSE(std::equal(left.begin(), left.end(), right.begin()));
  std::size_t lit = 0;
  for (Rgba8 px : f.views.view({2, 2})) lit += px != pack_rgba(0, 0, 0);
  EXPECT_GT(lit, f.views.view_pixels() * 6 / 10);  // the backdrop fills most of the view
}

}  // namespace
}  // namespace px
