#include "render/frame_renderer.h"

#include <cmath>

#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "scene/scene.h"
#include "support/fixtures.h"

namespace px {
namespace {

ViewSet mvr(const PointCloud& c, const Display& d) { return test::render_frame(c, d).views; }

test::RenderedFrame warped(const PointCloud& c, const Display& d, Method m) { return test::render_frame(c, d, m); }

double view_ssim(const ViewSet& a, const ViewSet& b, ViewId v) {
  return ssim(luma(a.view(v)), luma(b.view(v)), a.view_w, a.view_h);
}

PointCloud coloured_plane(double half_w, double half_h, double z, int n, Rgba8 c) {
  PointCloud p = test::plane(-half_w, half_w, -half_h, half_h, z, n, n, false);
  for (Rgba8& col : p.color) col = c;
  return p;
}

TEST(Mdibr, FrontoParallelPlaneOffTheZppEqualsMvrInEveryView) {
  // A smooth, textured plane 1.5 cm behind the panel, larger than every view's frustum.
  const Display d = test::small_display(32, 18, 7, 7);
  PointCloud c = test::plane(-0.09, 0.09, -0.06, 0.06, -0.015, 600, 400, false);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double u = c.x[i] * 60, v = c.y[i] * 45;
    c.color[i] = pack_rgba(std::uint8_t(128 + 100 * std::sin(u)), std::uint8_t(128 + 100 * std::cos(v)), std::uint8_t(128 + 60 * std::sin(u + v)));
  }
  const ViewSet truth = mvr(c, d);
  const test::RenderedFrame f = warped(c, d, Method::Mdibr);
  double worst = 1.0;
  for (int b = 0; b < d.views_y(); ++b)
    for (int a = 0; a < d.views_x(); ++a) worst = std::min(worst, view_ssim(truth, f.views, {a, b}));
  EXPECT_GT(worst, 0.999);
  EXPECT_EQ(f.holes->holes, 0u);
}

TEST(Mdibr, ATargetThatIsAReferenceReproducesIt) {
  const Display d = test::small_display(24, 16, 5, 5);
  PointCloud c = test::plane(-0.06, 0.06, -0.04, 0.04, -0.01, 300, 200);
  test::append(c, coloured_plane(0.012, 0.012, 0.012, 60, pack_rgba(255, 0, 0)));
  const ViewSet truth = mvr(c, d);
  const test::RenderedFrame f = warped(c, d, Method::MdibrNoHoles);
  for (ViewId v : {ViewId{0, 0}, ViewId{4, 0}, ViewId{0, 4}, ViewId{4, 4}}) {
    const auto a = truth.view(v), b = f.views.view(v);
    EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin())) << v.a << "," << v.b;
  }
}

TEST(Mdibr, NearObjectKeepsOccludingAndTheDisocclusionShowsTheFarSurface) {
  // A red square 2 cm in front of the panel over a yellow plane 2 cm behind it.
  const Display d = test::small_display(32, 18, 9, 9);
  PointCloud c = coloured_plane(0.09, 0.06, -0.02, 500, pack_rgba(230, 200, 40));
  test::append(c, coloured_plane(0.01, 0.01, 0.02, 120, pack_rgba(220, 20, 20)));
  const ViewSet truth = mvr(c, d);
  const test::RenderedFrame f = warped(c, d, Method::Mdibr);
  for (int b = 0; b < d.views_y(); ++b)
    for (int a = 0; a < d.views_x(); ++a) {
      const auto v = f.views.view({a, b});
      auto px = [&](double X, double Y, double Z) {
        const Projection p = project(d, {a, b}, X, Y, Z);
        return v[std::size_t(p.v) * f.views.view_w + std::size_t(p.u)];
      };
      EXPECT_EQ(px(0.0, 0.0, 0.02), pack_rgba(220, 20, 20)) << "near square centre, view " << a << "," << b;
      // Just beside the square on each side, at the panel: the far plane, never the square.
      for (double dx : {-0.016, 0.016}) {
        const Rgba8 p = px(dx, 0.0, 0.02);
        EXPECT_GT(green(p), 150) << "view " << a << "," << b << " dx " << dx;
      }
      // Silhouettes: the warped square is the union of the references' squares, each exact to
      // half a subpixel, so it can grow by a subpixel (a quarter pixel at S = 4) per side.
      EXPECT_GT(view_ssim(truth, f.views, {a, b}), 0.95) << "view " << a << "," << b;
    }
}

TEST(Mdibr, BeatsSingleReferenceDibrOnOcclusions) {
  const Display d = test::small_display(32, 18, 9, 9);
  PointCloud c = test::plane(-0.09, 0.09, -0.06, 0.06, -0.025, 500, 330);
  for (int k = 0; k < 3; ++k) test::append(c, coloured_plane(0.006, 0.02, 0.0, 60, pack_rgba(250, 250, 250)));
  for (std::size_t i = c.size() - 3 * 3600; i < c.size(); ++i) {  // three posts, in front
    const std::size_t k = (i - (c.size() - 3 * 3600)) / 3600;
    c.x[i] += float(-0.03 + 0.03 * double(k));
    c.z[i] = float(0.01 + 0.01 * double(k));
  }
  const ViewSet truth = mvr(c, d);
  const test::RenderedFrame m = warped(c, d, Method::Mdibr), s = warped(c, d, Method::Dibr);
  int better = 0, total = 0;
  double sm = 0, ss = 0, worst_m = 1, worst_s = 1;
  for (int b = 0; b < d.views_y(); ++b)
    for (int a = 0; a < d.views_x(); ++a) {
      const double x = view_ssim(truth, m.views, {a, b}), y = view_ssim(truth, s.views, {a, b});
      sm += x;
      ss += y;
      worst_m = std::min(worst_m, x);
      worst_s = std::min(worst_s, y);
      better += x > y;
      ++total;
    }
  // DIBR's reference is the centre view, so on the centre column and row (one short warp for
  // DIBR, two long ones for MDIBR) it can be ahead by a little; over the grid, and where
  // DIBR's disocclusions are largest, MDIBR wins by far.
  EXPECT_GE(better, total * 3 / 4);
  EXPECT_GT(sm / total, ss / total + 0.01);
  EXPECT_GT(worst_m, worst_s + 0.05);
}

TEST(Mdibr, HoleFillingUsesThePreviousFrame) {
  // Single-reference DIBR leaves a disoccluded band beside a near post in off-centre views.
  // The post moves between frames; where frame 1's band was visible at frame 0, the filler
  // takes frame 0's depth there and finds the far surface's texture in frame 0's reference:
  // closer to the ground truth than the first-frame rule (which has no such texture).
  const Display d = test::small_display(32, 18, 9, 9);
  auto scene = [&](double post_x) {
    PointCloud c = test::plane(-0.09, 0.09, -0.06, 0.06, -0.03, 600, 400);  // checkered far plane
    PointCloud post = coloured_plane(0.008, 0.03, 0.03, 100, pack_rgba(250, 250, 250));
    for (float& x : post.x) x += float(post_x);
    test::append(c, post);
    return c;
  };
  RenderSettings settings;
  settings.method = Method::Dibr;
  settings.lod.enabled = false;
  FrameRenderer stream(d, settings, true);
  stream.render(scene(-0.03));
  ASSERT_FALSE(stream.view_depths().empty());
  ASSERT_EQ(stream.references().size(), 1u);
  const PointCloud c1 = scene(0.0);
  const ViewSet truth = mvr(c1, d);
  stream.render(c1);
  const test::RenderedFrame with_prev = test::copy_frame(stream);
  const test::RenderedFrame first = warped(c1, d, Method::Dibr);
  EXPECT_GT(with_prev.holes->from_previous, 100u);
  double e_prev = 0, e_first = 0;
  for (ViewId v : {ViewId{0, 4}, ViewId{8, 4}, ViewId{1, 1}, ViewId{7, 7}}) {
    e_prev += 1.0 - view_ssim(truth, with_prev.views, v);
    e_first += 1.0 - view_ssim(truth, first.views, v);
  }
  EXPECT_LT(e_prev, e_first * 0.8);
}

}  // namespace
}  // namespace px
