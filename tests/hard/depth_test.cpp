// Depth: surfaces 1 mm apart at the panel seen from 2 m, and a scene from the near plane to
// 10 km.
//
// Depth is the parallax depth q = -Z D / (D - Z) as a float (display.h): at the panel
// q ~ Z, so 1 mm is 1e-3 against a float step of 1e-10 there; q is monotonic in Z, bounded by
// D far away (q -> 2 m at 2 m viewing distance), and the splatter's "nearest wins" compares
// the float's bits (splat.h), so every finite q orders exactly. Far away q's step grows like
// the square of the distance: at 10 km, q ~ 1.9996 has float steps of 1.2e-7, one per ~3 m
// of depth. Surfaces 1 km apart there differ by ~370 steps and order correctly; surfaces a
// metre apart can tie, and a tie goes to the smaller colour value in every view and path (never
// to the point order).
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "hard/hard_support.h"
#include "support/fixtures.h"
#include "warp/warp.h"

namespace px {
namespace {

const Rgba8 kRed = pack_rgba(250, 20, 20), kBlue = pack_rgba(20, 40, 230), kGreen = pack_rgba(30, 220, 60),
            kYellow = pack_rgba(240, 220, 30);

// Where view pixel (x, y) of view v looks on the ZPP (metres), its centre.
std::pair<double, double> zpp_of_pixel(const Display& d, int x, int y) {
  return {((x + 0.5) / d.lenses_x() - 0.5) * d.zpp_width_m(), (0.5 - (y + 0.5) / d.lenses_y()) * d.zpp_height_m()};
}

TEST(Depth, SurfacesOneMillimetreApartAtThePanelResolveInEveryViewAndPath) {
  // A red square 0.5 mm in front of the panel over a blue plane 0.5 mm behind it, seen from
  // 2 m (q differs by 1e-3 m). Expected, in every view of MVR, LOD and MDIBR and whichever
  // surface comes first in the cloud: every pixel whose footprint lies inside the square's
  // projection is exactly red, every pixel wholly outside it exactly blue (the parallax
  // between the two surfaces, 1e-3 m x slope, is under a fifth of a pixel from one corner
  // view to the other: the square's outline is the same in every view to a pixel).
  const Display d = test::small_display(32, 18, 5, 5);
  const PointCloud back = hard::flat(-0.07, 0.07, -0.05, 0.05, -0.0005, 280, 200, kBlue);
  const PointCloud front = hard::flat(-0.02, 0.02, -0.015, 0.015, 0.0005, 120, 90, kRed);
  for (bool front_first : {true, false}) {
    PointCloud c = front_first ? front : back;
    test::append(c, front_first ? back : front);
    const hard::Paths p = hard::render_paths(c, d, {.supersample = 4});
    hard::expect_sane(d, p, "1 mm");
    if (front_first) hard::save_for_docs("one_mm", p, {{0, 0}, {2, 2}, {4, 4}});
    const double px = d.zpp_width_m() / d.lenses_x();
    std::size_t red = 0, blue = 0;
    for (const ViewSet* s : {&p.all.views, &p.lod.views, &p.warped.views})
      for (int v = 0; v < d.view_count(); ++v) {
        const ViewId id = ViewId::at(std::size_t(v), d.views_x());
        for (int y = 0; y < d.lenses_y(); ++y)
          for (int x = 0; x < d.lenses_x(); ++x) {
            const auto [xs, ys] = zpp_of_pixel(d, x, y);
            const double ex = std::fabs(xs) - 0.02, ey = std::fabs(ys) - 0.015;  // < 0 inside
            const Rgba8 got = hard::at(*s, id, x, y);
            if (ex < -px && ey < -px) { ASSERT_EQ(got, kRed) << "view " << id.a << "," << id.b << " px " << x << "," << y; ++red; }
            if (ex > px || ey > px) { ASSERT_EQ(got, kBlue) << "view " << id.a << "," << id.b << " px " << x << "," << y; ++blue; }
          }
      }
    EXPECT_GT(red, 3u * 25 * 60);
    EXPECT_GT(blue, 3u * 25 * 300);
  }
}

TEST(Depth, TheLodKeepsApartSurfacesFartherApartThanItsCells) {
  // The level of detail averages the points of each cell, but only those within half a cell
  // of the cell's front (kLodFrontSlab, lod.h), so two surfaces closer than a cell do not
  // blend: the front one wins. At the paper display's pixel (0.3456 m / 48 = 7.2 mm), 1 mm
  // is 0.139 view pixels. Expected, wherever the octree's cells fall (three offsets): with a
  // tolerance of 0.13 px the square is exactly red inside; with the default 0.25 (cells of
  // 1.56 mm here, so both surfaces share cells) every pixel is still red but for at most one
  // of its 16 subsamples, where the back surface shows through a gap between the level's
  // splats, in under 1% of the pixels; MVR over every point and MDIBR stay exact.
  Display d = test::small_display(48, 27, 5, 5);
  d.panel_width_m = 0.3456;
  const double px = d.zpp_width_m() / d.lenses_x();
  std::size_t checked = 0, leaked = 0;
  for (double zb : {-0.0005, -0.0002, -0.0001}) {
    PointCloud c = hard::flat(-0.2, 0.2, -0.15, 0.15, zb, 400, 300, kBlue);
    test::append(c, hard::flat(-0.08, 0.08, -0.05, 0.05, zb + 0.001, 160, 100, kRed));
    test::append(c, hard::flat(-0.2, -0.19, 0.1, 0.11, -0.1234, 20, 20, kGreen));  // moves the octree's cube
    for (double tol : {0.13, 0.25}) {
      const hard::Paths p = hard::render_paths(c, d, {.supersample = 4, .lod_view = {.tolerance_px = tol}});
      for (const ViewSet* s : {&p.all.views, &p.lod.views, &p.warped.views})
        for (int v = 0; v < d.view_count(); ++v) {
          const ViewId id{v % 5, v / 5};
          for (int y = 0; y < d.lenses_y(); ++y)
            for (int x = 0; x < d.lenses_x(); ++x) {
              const auto [xs, ys] = zpp_of_pixel(d, x, y);
              if (std::max(std::fabs(xs) - 0.08, std::fabs(ys) - 0.05) > -px) continue;  // inside the square only
              const Rgba8 got = hard::at(*s, id, x, y);
              if (s == &p.lod.views && tol == 0.25) {
                // One blue subsample of 16 moves red by (250 - 20) / 16 = 14.4 (16 with rounding).
                ++checked;
                leaked += got != kRed;
                ASSERT_GE(red(got), 250 - 16) << "zb " << zb << " view " << id.a << "," << id.b;
                ASSERT_LE(blue(got), 20 + 16) << "zb " << zb << " view " << id.a << "," << id.b;
                continue;
              }
              ASSERT_EQ(got, kRed) << "zb " << zb << " tolerance " << tol << " view " << id.a << "," << id.b;
            }
        }
    }
  }
  ASSERT_GT(checked, 0u);
  EXPECT_LT(double(leaked), 0.01 * double(checked)) << leaked << " of " << checked;
}

TEST(Depth, FromTheNearPlaneToTenKilometres) {
  // D = 2 m, coordinates in metres (no fitting). A blue backdrop 10 km behind the panel and a
  // yellow band 9 km behind it (upper half, Y >= 0); a green square on the panel; a red speck
  // 2 cm from the camera plane (magnified 100 times) on the centre camera's axis. Depths span
  // q = -198 m to 1.9996 m.
  // Expected (MVR over every point and over the LOD): every pixel shows the nearest surface
  // its ray meets, exactly, away from the outlines: red in the centre view's middle, green
  // over the square in every view, and beyond them yellow or blue as the ray's height at 9 km
  // says. The two far surfaces are 1 km apart, 372 float steps of q.
  // MDIBR: the far surfaces move q ds k = 93 pixels from a corner reference to the centre,
  // more than the 16-pixel view: the references see none of what the middle views see far
  // away, which hole filling can only approximate (docs/robustness.md). Asserted: sane
  // values, the square in every view, and holes reported.
  const double D = 2.0;
  const Display d = test::small_display(16, 9, 5, 5, D);
  PointCloud c = hard::flat(-4000, 4000, -4000, 4000, -10000, 250, 250, kBlue);
  test::append(c, hard::flat(-4000, 4000, 0, 4000, -9000, 250, 125, kYellow));
  test::append(c, hard::flat(-0.015, 0.015, -0.015, 0.015, 0.0, 60, 60, kGreen));
  test::append(c, hard::flat(-1e-4, 1e-4, -1e-4, 1e-4, D - 0.02, 20, 20, kRed));  // 2 cm on the ZPP
  const hard::Paths p = hard::render_paths(c, d);
  hard::expect_sane(d, p, "deep");
  hard::save_for_docs("deep", p, {{0, 0}, {2, 2}, {4, 4}});
  EXPECT_EQ(p.culled, 0u);
  EXPECT_NEAR(p.q_min, -198.0f, 0.1f);
  EXPECT_NEAR(p.q_max, 2.0 * 10000 / 10002, 1e-5);
  const double px = d.zpp_width_m() / d.lenses_x();
  std::size_t checked[4] = {0, 0, 0, 0};
  for (const ViewSet* s : {&p.all.views, &p.lod.views})
    for (int v = 0; v < d.view_count(); ++v) {
      const ViewId id = ViewId::at(std::size_t(v), d.views_x());
      const double tx = d.slope_x(id.a) * D, ty = d.slope_y(id.b) * D;
      for (int y = 0; y < d.lenses_y(); ++y)
        for (int x = 0; x < d.lenses_x(); ++x) {
          const auto [xs, ys] = zpp_of_pixel(d, x, y);
          const Rgba8 got = hard::at(*s, id, x, y);
          const bool centre_view = id.a == 2 && id.b == 2;
          const double red_edge = std::max(std::fabs(xs), std::fabs(ys)) - 0.01;
          const double green_edge = std::max(std::fabs(xs), std::fabs(ys)) - 0.015;
          if (centre_view && red_edge < -px) { ASSERT_EQ(got, kRed); ++checked[0]; continue; }
          if (centre_view && red_edge < px) continue;
          if (green_edge < -px) { ASSERT_EQ(got, kGreen) << id.a << "," << id.b; ++checked[1]; continue; }
          if (green_edge < px) continue;
          // The ray from the camera through the pixel centre, at Z = -9000: height Y.
          const double Y = ty + (ys - ty) * (D + 9000) / D, X = tx + (xs - tx) * (D + 9000) / D;
          const double margin = px * (D + 9000) / D;  // a pixel's footprint there
          if (Y > margin && Y < 4000 - margin && std::fabs(X) < 4000 - margin) { ASSERT_EQ(got, kYellow); ++checked[2]; }
          if (Y < -margin) { ASSERT_EQ(got, kBlue) << id.a << "," << id.b << " " << x << "," << y; ++checked[3]; }
        }
    }
  EXPECT_GE(checked[0], 4u);  // the red speck: 2 x 1 whole pixels in the centre view, 2 paths
  for (int k = 1; k < 4; ++k) EXPECT_GT(checked[k], 20u);
  for (int v = 0; v < d.view_count(); ++v)
    EXPECT_EQ(hard::at(p.warped.views, {v % 5, v / 5}, 8, 4), kGreen) << "mdibr view " << v;
  EXPECT_GT(p.warped.holes->holes, 0u);
}

TEST(Depth, SurfacesCloserThanTheFloatStepOfQTieByColourInEveryPath) {
  // Two planes 1 m apart 10 km away (Z = -10001 and -10002): q differs by 4e-8, under the
  // float step there (1.2e-7), and both round to the same float q. Expected: the tie goes to the smaller colour value (red < blue as
  // packed RGBA) in every pixel of every view, whichever plane comes first in the cloud.
  const Display d = test::small_display(16, 9, 3, 3);
  for (bool red_first : {true, false}) {
    PointCloud r = hard::flat(-3000, 3000, -3000, 3000, -10001, 150, 150, kRed);
    PointCloud b = hard::flat(-3000, 3000, -3000, 3000, -10002, 150, 150, kBlue);
    PointCloud c = red_first ? r : b;
    test::append(c, red_first ? b : r);
    const hard::Paths p = hard::render_paths(c, d, {.lod = false});
    ASSERT_EQ(p.q_min, p.q_max);
    ASSERT_LT(kRed, kBlue);
    for (Rgba8 px : p.all.views.color) ASSERT_EQ(px, kRed);
  }
}

TEST(Depth, WarpShiftsBeyondTheIntRangeNeverWrap) {
  // A parallel array over a 0.1 mm panel (320,000 subsamples per metre at S = 2) and a red
  // point 100 km deep (q = 1e5 m) with a 5 cm splat that covers the corner view (0, 0), where
  // it shows through the right half (the left half is a grey patch on the panel). From any
  // other camera it is 14.6 km aside: MVR shows it nowhere else. Warping it to the next view
  // moves it 4.7e9 subsamples, beyond the int range (the next test hits those conversions
  // directly). Expected: the warped views other than (0, 0) show no red, and view (0, 0), a
  // reference, is the same as MVR's.
  Display d = test::small_display(16, 9, 5, 5, std::numeric_limits<double>::infinity());
  d.panel_width_m = 1e-4;
  const double W = d.zpp_width_m(), H = d.zpp_height_m(), q = 1e5;
  PointCloud c = hard::flat(-0.75 * W, 0.0, -0.75 * H, 0.75 * H, 0.0, 100, 100, pack_rgba(120, 120, 120));
  c.push(float(-d.slope_x(0) * q), float(-d.slope_y(0) * q), float(-q));
  c.color.push_back(kRed);
  c.radius.push_back(0.05f);
  const hard::Paths p = hard::render_paths(c, d, {.lod = false});
  hard::expect_sane(d, p, "deep parallel");
  EXPECT_EQ(hard::at(p.all.views, {0, 0}, 12, 4), kRed);
  const auto a = p.all.views.view({0, 0}), b = p.warped.views.view({0, 0});
  EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin()));
  for (int v = 1; v < d.view_count(); ++v)
    for (Rgba8 px : p.warped.views.view({v % 5, v / 5})) ASSERT_NE(px, kRed) << "view " << v % 5 << "," << v / 5;
}

TEST(Depth, WarpLinesBeyondTheIntRangeWriteNothing) {
  // The 1-D warp with a shift x q of +-4.66e9 subsamples: an isolated sample, and a joined pair
  // whose warped ends lie 1024 subsamples apart (so its span is not empty in float). Pixel
  // bounds converted to int unclamped would overflow (undefined behaviour, reported by the
  // sanitizer build's float-cast-overflow check; with wrapping arithmetic the pair's bounds
  // become the whole line). They are clamped to the line first. Expected: nothing written.
  const int n = 32;
  WarpScratch scratch;
  for (const float shift : {46592.0f, -46592.0f}) {
    std::vector<float> q(static_cast<std::size_t>(n), INFINITY);
    const std::vector<Rgba8> c(static_cast<std::size_t>(n), kRed);
    q[3] = 1e5f;                                      // isolated
    q[10] = 1e5f, q[11] = 1e5f + 1024.0f / 46592.0f;  // joined (join_dq 1)
    std::vector<float> out_q(static_cast<std::size_t>(n));
    std::vector<Rgba8> out_c(static_cast<std::size_t>(n));
    for (bool paper : {false, true}) {
      warp_lines({q.data(), c.data(), shift, paper}, WarpSource{}, 0.0f, n, 1.0f, scratch, out_q.data(), out_c.data());
      for (float v : out_q) ASSERT_EQ(v, INFINITY) << "shift " << shift << (paper ? " (paper)" : "");
    }
  }
}

}  // namespace
}  // namespace px
