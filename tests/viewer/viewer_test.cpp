#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "eval/metrics.h"
#include "interleave/interleave.h"
#include "render/frame_renderer.h"
#include "scene/scene.h"
#include "support/fixtures.h"
#include "viewer/preview.h"
#include "viewer/quilt.h"

namespace px {
namespace {

Image<Rgba8> random_eia(const Display& d, unsigned seed) {
  std::mt19937 rng(seed);
  Image<Rgba8> eia(d.panel_px_x, d.panel_px_y);
  for (Rgba8& p : eia.data) p = Rgba8(rng()) | 0xff000000u;
  return eia;
}

std::vector<Rgba8> extracted(const Display& d, const Image<Rgba8>& eia, ViewId v) {
  std::vector<Rgba8> out(std::size_t(d.lenses_x()) * d.lenses_y());
  extract_view(d, eia, v, out);
  return out;
}

TEST(Preview, EyeAtAViewpointSeesThatViewBitExactly) {
  // Every view of a display with unequal lens pitch, a partial lens column and D = 0.7 m,
  // and a spread of the paper display's 80 x 80 views, against extract_view on random pixels.
  Display small = test::small_display(9, 6, 7, 5, 0.7);
  small.panel_px_x += 3;
  const Display paper = paper_display();
  for (const Display& d : {small, paper}) {
    const Image<Rgba8> eia = random_eia(d, 7);
    const int step = d.views_x() > 10 ? 13 : 1;
    for (int b = 0; b < d.views_y(); b += step)
      for (int a = 0; a < d.views_x(); a += step) {
        const StatusOr<Image<Rgba8>> p = preview(d, eia, eye_at_view(d, {a, b}));
        ASSERT_TRUE(p.ok()) << p.status().message();
        ASSERT_EQ(p.value().width, d.lenses_x());
        ASSERT_EQ(p.value().height, d.lenses_y());
        ASSERT_EQ(p.value().data, extracted(d, eia, {a, b})) << "view " << a << "," << b << " of " << d.views_x();
      }
  }
}

TEST(Preview, NearerEyeSeesOtherViewsThroughOtherLenses) {
  // Eye on the axis at D / 2: s = C / D + (0 - C) / (D / 2) = -C / D, so lens l (centre
  // C_x = ((l + 0.5) / L_x - 0.5) W) shows a = (-C_x / (D T) + 1) n / 2 - 0.5: right lenses
  // show left views. 10 lenses of 8 views, W = 0.1 m, D = 2 m, T = tan 20 deg.
  const Display d = test::small_display(10, 1, 8, 1);
  const double T = std::tan(20.0 * M_PI / 180.0);
  for (int l = 0; l < 10; ++l) {
    const double cx = ((l + 0.5) / 10 - 0.5) * 0.1;
    const ViewPosition p = view_through_lens(d, {l, 0}, {0.0, 0.0, 1.0});
    EXPECT_NEAR(p.a, (-cx / (2.0 * T) + 1.0) * 4.0 - 0.5, 1e-12) << "lens " << l;
    EXPECT_TRUE(p.inside);
  }
  EXPECT_GT(view_through_lens(d, {0, 0}, {0, 0, 1.0}).a, view_through_lens(d, {9, 0}, {0, 0, 1.0}).a);
  // Farther than D the order turns round: left lenses show left views.
  EXPECT_LT(view_through_lens(d, {0, 0}, {0, 0, 4.0}).a, view_through_lens(d, {9, 0}, {0, 0, 4.0}).a);
  // At D, on the axis, every lens shows the middle of the grid (a = 3.5).
  for (int l = 0; l < 10; ++l) EXPECT_NEAR(view_through_lens(d, {l, 0}, {0, 0, 2.0}).a, 3.5, 1e-12);
}

TEST(Preview, BetweenTwoViewpointsIsTheRoundedMeanOfTheirPixels) {
  const Display d = test::small_display(6, 4, 5, 3);
  const Image<Rgba8> eia = random_eia(d, 3);
  const Eye left = eye_at_view(d, {1, 2}), right = eye_at_view(d, {2, 2});
  const Image<Rgba8> p = preview(d, eia, {(left.x + right.x) / 2, left.y, left.z}).value();
  const std::vector<Rgba8> v1 = extracted(d, eia, {1, 2}), v2 = extracted(d, eia, {2, 2});
  for (std::size_t i = 0; i < v1.size(); ++i)
    for (int shift = 0; shift < 32; shift += 8) {
      const double mean = (double((v1[i] >> shift) & 0xff) + double((v2[i] >> shift) & 0xff)) / 2;
      EXPECT_EQ((p.data[i] >> shift) & 0xff, Rgba8(std::lround(mean))) << "pixel " << i << " channel " << shift / 8;
    }
}

TEST(Preview, EdgeViewWithinHalfAViewBlackBeyondTheZone) {
  const Display d = test::small_display(6, 4, 5, 3);
  const Image<Rgba8> eia = random_eia(d, 5);
  const double D = d.viewing_distance_m, half_view = d.tan_half_fov_x() / d.views_x();  // slope of half a view
  // A quarter of a view left of view (0, 1): still the edge view, unchanged.
  const Eye edge = eye_at_view(d, {0, 1});
  const Image<Rgba8> clamped = preview(d, eia, {edge.x - 0.5 * half_view * D, edge.y, D}).value();
  EXPECT_EQ(clamped.data, extracted(d, eia, {0, 1}));
  // One and a half views left: outside the viewing zone, every lens black (or the colour given).
  const Eye beyond{edge.x - 3 * half_view * D, edge.y, D};
  EXPECT_FALSE(view_through_lens(d, {0, 0}, beyond).inside);
  const Image<Rgba8> black = preview(d, eia, beyond).value(), coloured = preview(d, eia, beyond, 42).value();
  EXPECT_EQ(black.data, std::vector<Rgba8>(black.size(), pack_rgba(0, 0, 0)));
  EXPECT_EQ(coloured.data, std::vector<Rgba8>(coloured.size(), 42u));
}

TEST(Preview, RejectsAnEiaOfTheWrongSizeAndAnEyeBehindThePanel) {
  const Display d = test::small_display(6, 4, 5, 3);
  const StatusOr<Image<Rgba8>> wrong = preview(d, Image<Rgba8>(31, 12), {0, 0, 2});
  ASSERT_FALSE(wrong.ok());
  EXPECT_EQ(wrong.status().message(), "the EIA is 31x12 pixels but the display's panel is 30x12");
  EXPECT_FALSE(preview(d, Image<Rgba8>(30, 12), {0, 0, 0}).ok());
  EXPECT_FALSE(preview(d, Image<Rgba8>(30, 12), {0, 0, -1}).ok());
  EXPECT_FALSE(preview(d, Image<Rgba8>(30, 12), {NAN, 0, 1}).ok());
}

TEST(Preview, ScaleUpRepeatsEveryPixel) {
  Image<Rgba8> img(2, 1);
  img.data = {1, 2};
  const Image<Rgba8> big = scale_up(img, 3);
  ASSERT_EQ(big.width, 6);
  ASSERT_EQ(big.height, 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 6; ++x) EXPECT_EQ(big.at(x, y), x < 3 ? 1u : 2u);
}

TEST(Quilt, FourViewsOfTwoByTwoInTwoColumnsByHand) {
  const QuiltLayout q = quilt_layout(4, 2, 2, 2).value();
  EXPECT_EQ(q.rows, 2);
  ViewSet views;
  views.view_w = 2, views.view_h = 2, views.nx = 4, views.ny = 1;
  for (int v = 0; v < 4; ++v)
    for (int p = 0; p < 4; ++p) views.color.push_back(Rgba8(10 * v + p));  // view v, pixel p = y * 2 + x
  const Image<Rgba8> quilt = tile_quilt(q, views);
  // View 0 (the leftmost camera) bottom left, view 1 bottom right, views 2 and 3 above.
  const unsigned expected[4][4] = {
      {20, 21, 30, 31},
      {22, 23, 32, 33},
      {0, 1, 10, 11},
      {2, 3, 12, 13},
  };
  ASSERT_EQ(quilt.width, 4);
  ASSERT_EQ(quilt.height, 4);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) EXPECT_EQ(quilt.at(x, y), expected[y][x]) << "quilt pixel (" << x << ", " << y << ")";
  EXPECT_EQ(quilt_file_name("scene", q), "scene_qs2x2a1.png");
}

TEST(Quilt, RowsRoundUpUnusedTilesBlackAndTheAspectInTheName) {
  const QuiltLayout q = quilt_layout(3, 2, 1, 1).value();
  ViewSet views;
  views.view_w = 1, views.view_h = 1, views.nx = 3, views.ny = 1;
  views.color = {5, 6, 7};
  const Image<Rgba8> quilt = tile_quilt(q, views);
  EXPECT_EQ(quilt.data, (std::vector<Rgba8>{7, pack_rgba(0, 0, 0), 5, 6}));
  EXPECT_EQ(quilt_file_name("x", quilt_layout(48, 8, 420, 560).value()), "x_qs8x6a0.75.png");
  EXPECT_EQ(quilt_file_name("x", quilt_layout(45, 5, 16, 9).value()), "x_qs5x9a1.7778.png");
  EXPECT_FALSE(quilt_layout(0, 1, 4, 4).ok());
  EXPECT_FALSE(quilt_layout(4, 0, 4, 4).ok());
  EXPECT_EQ(quilt_layout(4, 5, 4, 4).status().message(), "columns 5: more columns than views (4)");
  EXPECT_FALSE(quilt_layout(4, 2, 0, 4).ok());
}

// The column of the centroid of non-background pixels in view v.
// Mean x of the lit pixels of the quilt tile of view v.
double centroid_x(const Image<Rgba8>& quilt, const QuiltLayout& q, int v) {
  const TileOrigin o = tile_origin(q, v);
  double sum = 0, n = 0;
  for (int y = 0; y < q.view_h; ++y)
    for (int x = 0; x < q.view_w; ++x)
      if (quilt.at(o.x + x, o.y + y) != pack_rgba(0, 0, 0)) sum += x, n += 1;
  return n > 0 ? sum / n : NAN;
}

TEST(Quilt, RenderedCamerasRunLeftToRightFromTheBottomLeftTile) {
  // A small square in front of the panel: the leftmost camera sees it right of centre, the
  // rightmost left of centre; in the quilt the leftmost camera's view is the bottom-left tile.
  const QuiltLayout q = quilt_layout(6, 3, 40, 30).value();
  const Display d = quilt_display(q, 40.0, 2.0, 0.1).value();
  EXPECT_EQ(d.views_x(), 6);
  EXPECT_EQ(d.lenses_x(), 40);
  EXPECT_EQ(d.lenses_y(), 30);
  // Square view pixels: the ZPP has the views' aspect.
  EXPECT_DOUBLE_EQ(d.zpp_width_m() / d.zpp_height_m(), 40.0 / 30.0);
  RenderSettings s;
  s.lod.enabled = false;
  const PointCloud square = test::plane(-0.01, 0.01, -0.005, 0.005, 0.02, 20, 20, false);
  const Image<Rgba8> quilt = render_quilt(q, d, square, s);
  ASSERT_EQ(quilt.width, 120);
  ASSERT_EQ(quilt.height, 60);
  ASSERT_GT(centroid_x(quilt, q, 0), 20.5);
  ASSERT_LT(centroid_x(quilt, q, 5), 18.5);
  for (int v = 1; v < 6; ++v) EXPECT_LT(centroid_x(quilt, q, v), centroid_x(quilt, q, v - 1)) << "view " << v;
  // The square is square in every view (4 x 2 cm seen as 2:1, not squeezed N times).
  const TileOrigin o = tile_origin(q, 2);
  int x0 = 99, x1 = -1, y0 = 99, y1 = -1;
  for (int y = 0; y < q.view_h; ++y)
    for (int x = 0; x < q.view_w; ++x)
      if (quilt.at(o.x + x, o.y + y) != pack_rgba(0, 0, 0)) x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  EXPECT_NEAR(double(x1 - x0 + 1) / double(y1 - y0 + 1), 2.0, 0.35);
  // The cameras' row: slope 0 for an odd count.
  const QuiltLayout odd = quilt_layout(5, 5, 40, 30).value();
  EXPECT_EQ(quilt_display(odd, 40.0, 2.0, 0.1).value().slope_y(quilt_row(odd)), 0.0);
  EXPECT_FALSE(quilt_display(quilt_layout(2000, 8, 420, 560).value(), 40.0, 2.0, 0.1).ok());
}

TEST(Quilt, TakesAnyMethodEachCloseToEveryCameraSplatted) {
  // The default scene's quilt of 8 cameras of 64 x 48 with MDIBR (fast, the CPU's) and PRR
  // against MVR's, camera by camera: the method is the one asked for (its pixels are not
  // MVR's), and its views are what MVR's are, nearly.
  const QuiltLayout q = quilt_layout(8, 4, 64, 48).value();
  const Display d = quilt_display(q, 40.0, 0.5, 0.12).value();
  PointCloud c = default_scene(0.0, 60000);
  fit_to_display(c, d, FitMode::Auto);
  const auto quilt_of = [&](Method m) {
    RenderSettings s;
    s.method = m;
    return render_quilt(q, d, c, s);
  };
  const Image<Rgba8> mvr = quilt_of(Method::Mvr);
  const auto tile = [&](const Image<Rgba8>& quilt, int v) {
    std::vector<Rgba8> t(std::size_t(q.view_w) * q.view_h);
    const TileOrigin o = tile_origin(q, v);
    for (int y = 0; y < q.view_h; ++y)
      for (int x = 0; x < q.view_w; ++x) t[std::size_t(y) * q.view_w + x] = quilt.at(o.x + x, o.y + y);
    return t;
  };
  for (const Method m : {Method::Mdibr, Method::Prr}) {
    const Image<Rgba8> got = quilt_of(m);
    EXPECT_NE(got.data, mvr.data) << method_name(m);
    double sum = 0, worst = 1;
    for (int v = 0; v < q.views; ++v) {
      const double x = ssim(luma(tile(mvr, v)), luma(tile(got, v)), q.view_w, q.view_h);
      sum += x;
      worst = std::min(worst, x);
    }
    std::printf("quilt, %s against mvr: mean SSIM %.4f, worst camera %.4f\n", method_name(m), sum / q.views, worst);
    EXPECT_GT(sum / q.views, 0.95) << method_name(m);  // (measured: mdibr 0.9809, prr 0.9714)
    EXPECT_GT(worst, 0.94) << method_name(m);  // (0.9688, 0.9634)
  }
}

}  // namespace
}  // namespace px
