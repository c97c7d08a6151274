// The frame renderer as its consumers use it: views of a sample equal the whole frame's, the
// level of detail under MDIBR (what `render --method mdibr` runs), streams of frames.
#include "render/frame_renderer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "render/mdibr.h"
#include "splat/view_points.h"
#include "scene/scene.h"
#include "support/fixtures.h"

namespace px {
namespace {

PointCloud small_scene(double time = 0.0, std::size_t points = 60000) {
  return default_scene(time, points);
}

RenderSettings settings(Method m, bool lod) {
  RenderSettings s;
  s.method = m;
  s.lod.enabled = lod;
  return s;
}

double mean_ssim(const ViewSet& a, const ViewSet& b) {
  double sum = 0;
  for (int v = 0; v < a.nx * a.ny; ++v) {
    const ViewId id = ViewId::at(std::size_t(v), a.nx);
    sum += ssim(luma(a.view(id)), luma(b.view(id)), a.view_w, a.view_h);
  }
  return sum / double(a.nx * a.ny);
}

TEST(FrameRenderer, ViewsRenderedAloneEqualTheWholeFramesViews) {
  // What eval renders (a sample of the grid, as a first frame) is what a frame shows there.
  const Display d = test::small_display(24, 14, 7, 5);
  PointCloud c = small_scene();
  fit_to_display(c, d, FitMode::Auto);
  const std::vector<ViewId> sample = {{0, 0}, {6, 4}, {3, 2}, {5, 0}, {1, 3}};
  for (Method m : kMethods) {
    FrameRenderer whole(d, settings(m, true), true), alone(d, settings(m, true));
    whole.render(c);
    std::size_t seen = 0;
    alone.render_views(c, sample, [&](ViewId v, std::span<const Rgba8> px) {
      const auto w = whole.views().view(v);
      EXPECT_TRUE(std::equal(px.begin(), px.end(), w.begin())) << method_name(m) << " view " << v.a << "," << v.b;
      ++seen;
    });
    EXPECT_EQ(seen, sample.size());
    EXPECT_TRUE(alone.eia().data.empty()) << "render_views builds no EIA";
    EXPECT_EQ(alone.report().holes.has_value(), warps(m));
  }
}

TEST(FrameRenderer, MdibrOverTheLevelOfDetailKeepsCloseToTheGroundTruthWithFewerPoints) {
  // `parallax render --method mdibr` warps references splatted from the level of detail.
  const Display d = test::small_display(48, 27, 6, 6);
  PointCloud c = default_scene(0.0);
  fit_to_display(c, d, FitMode::Auto);
  FrameRenderer truth(d, settings(Method::Mvr, false), true), lod(d, settings(Method::Mdibr, true), true),
      all(d, settings(Method::Mdibr, false), true);
  truth.render(c);
  const FrameReport& rl = lod.render(c);
  ASSERT_NE(rl.lod, nullptr);
  EXPECT_GT(rl.stages.ms("lod"), 0.0);
  const FrameReport& ra = all.render(c);
  EXPECT_EQ(ra.lod, nullptr);
  EXPECT_LT(lod.report().points_splatted * 2, all.report().points_splatted);
  const double with_lod = mean_ssim(truth.views(), lod.views()), without = mean_ssim(truth.views(), all.views());
  EXPECT_GT(with_lod, 0.95);
  EXPECT_GT(with_lod, without - 0.01);
}

TEST(FrameRenderer, FastQualityWinsBackWithCoverageWhatWarpingAtViewResolutionLoses) {
  // Fast: references 4 x finer, both passes at the views' own resolution with area weights.
  // Point-sampled at view resolution (S = 1) the same warp loses most of the accuracy.
  const Display d = test::small_display(48, 27, 6, 6);
  PointCloud c = default_scene(0.0);
  fit_to_display(c, d, FitMode::Auto);
  RenderSettings fast = settings(Method::Mdibr, true), coarse = fast;
  fast.quality = WarpQuality::Fast;
  coarse.supersample = 1;
  FrameRenderer truth(d, settings(Method::Mvr, false), true), high(d, settings(Method::Mdibr, true), true), fr(d, fast, true),
      cr(d, coarse, true);
  truth.render(c);
  high.render(c);
  const FrameReport& r = fr.render(c);
  cr.render(c);
  EXPECT_GT(r.stages.ms("warp_vertical"), 0.0);
  const double s_high = mean_ssim(truth.views(), high.views()), s_fast = mean_ssim(truth.views(), fr.views()),
               s_coarse = mean_ssim(truth.views(), cr.views());
  std::printf("mean SSIM: high %.4f, fast %.4f, point-sampled at view resolution %.4f\n", s_high, s_fast, s_coarse);
  EXPECT_NE(fr.eia().data, high.eia().data);  // (the quality is not ignored)
  EXPECT_GT(s_fast, s_coarse + 0.2);
  EXPECT_GT(s_fast, s_high - 0.02);
  // At a reference's own position the fast warp is that reference, box-filtered: MVR's view.
  const ViewId corner = d.corner(Corner::TopLeft);
  EXPECT_GT(ssim(luma(truth.views().view(corner)), luma(fr.views().view(corner)), d.lenses_x(), d.lenses_y()), 0.99);
}

TEST(FrameRenderer, TheGuardBandCarriesWhatTheCornerViewsCrop) {
  // The default scene's backdrop reaches above the top views' frame, and the cubes hide its
  // top edge from the bottom views: without a margin the views between lose it to holes.
  const Display d = test::small_display(48, 27, 6, 6);
  PointCloud c = default_scene(0.0);
  fit_to_display(c, d, FitMode::Auto);
  FrameRenderer truth(d, settings(Method::Mvr, false), true);
  truth.render(c);
  for (const WarpQuality q : {WarpQuality::High, WarpQuality::Fast}) {
    RenderSettings on = settings(Method::Mdibr, true), off = on;
    on.quality = off.quality = q;
    off.guard_band = false;
    FrameRenderer with(d, on, true), without(d, off, true);
    const FrameReport& r_on = with.render(c);
    const FrameReport& r_off = without.render(c);
    const double s_on = mean_ssim(truth.views(), with.views()), s_off = mean_ssim(truth.views(), without.views());
    std::printf("%s: mean SSIM with the guard band %.4f, without %.4f; holes %zu, %zu\n", quality_name(q), s_on, s_off,
                r_on.holes->holes, r_off.holes->holes);
    EXPECT_GT(s_on, s_off + 0.0015);
    ASSERT_TRUE(r_on.holes && r_off.holes);
    EXPECT_LT(r_on.holes->holes * 2, r_off.holes->holes);
  }
  // As far as the farthest point moves across the grid, at most a quarter of the view.
  const SplatPoints pts = prepare_splat_points(c, d, 4);
  const Margin m = reference_margin(AllPoints(pts), d);
  EXPECT_GT(m.y, 0);
  EXPECT_LE(m.x, d.lenses_x() / 4);
  EXPECT_LE(m.y, d.lenses_y() / 4);
}

TEST(FrameRenderer, TheGuardBandIsAsWideAsTheFarthestPointMovesAcrossTheGrid) {
  // 40 x 30 lenses of 5 x 3 views, 0.1 m wide: 0.5 mm pixels, view pixels 2.5 mm wide
  // (400 a metre) and 1.5 mm tall (666.7 a metre); 40 degrees, D = 2 m. From the first view
  // of the grid to the last the camera slope moves by tan 20 deg x 8/5 = 0.58235 across and
  // tan 20 deg x 3/5 x 4/3 = 0.29118 down, a point at parallax depth q = -Z D / (D - Z) by
  // |q| times that in metres on the ZPP. The margin: that of the point farthest from the
  // ZPP, in whole view pixels (rounded up), at most a quarter view (10 x 7).
  const Display d = test::small_display(40, 30, 5, 3);
  struct Case {
    double near_z, far_z;
    int x, y;
  };
  const Case cases[] = {
      // q = -0.030457 (the near plane): 7.09 and 5.91 pixels.
      {0.03, -0.01, 8, 6},
      // q = 0.035363 (the far plane): 8.24 and 6.86 pixels.
      {0.03, -0.036, 9, 7},
      // q = 0.076923: 17.9 and 14.9 pixels, capped.
      {0.03, -0.08, 10, 7},
  };
  for (const Case& k : cases) {
    PointCloud c = test::plane(-0.01, 0.01, -0.008, 0.008, k.near_z, 20, 16);
    const PointCloud far = test::plane(-0.04, 0.04, -0.03, 0.03, k.far_z, 40, 30);
    for (std::size_t i = 0; i < far.size(); ++i) {
      c.push(far.x[i], far.y[i], far.z[i]);
      c.color.push_back(far.color[i]);
      c.radius.push_back(far.radius[i]);
    }
    const SplatPoints pts = prepare_splat_points(c, d, 4);
    const Margin m = reference_margin(AllPoints(pts), d);
    EXPECT_EQ(m.x, k.x) << "far plane at " << k.far_z;
    EXPECT_EQ(m.y, k.y) << "far plane at " << k.far_z;
    // The same from the projection: the farthest point's move between the corner views.
    const double z = std::fabs(k.far_z) * (2.0 - k.near_z) > std::fabs(k.near_z) * (2.0 - k.far_z) ? k.far_z : k.near_z;
    const Projection first = project(d, {0, 0}, 0, 0, z), last = project(d, {d.views_x() - 1, d.views_y() - 1}, 0, 0, z);
    EXPECT_EQ(m.x, std::min(int(std::ceil(std::fabs(last.u - first.u))), d.lenses_x() / 4)) << k.far_z;
    EXPECT_EQ(m.y, std::min(int(std::ceil(std::fabs(last.v - first.v))), d.lenses_y() / 4)) << k.far_z;
    // And the references carry it, S x finer, on each side of their view.
    FrameRenderer r(d, settings(Method::Mdibr, false));
    r.render(c);
    ASSERT_EQ(r.references().size(), 4u);
    for (const ReferenceView& ref : r.references()) {
      EXPECT_EQ(ref.margin.x, 4 * k.x) << k.far_z;
      EXPECT_EQ(ref.margin.y, 4 * k.y) << k.far_z;
      EXPECT_EQ(ref.image.length, 4 * (d.lenses_x() + 2 * k.x)) << k.far_z;
      EXPECT_EQ(ref.image.lines, 4 * (d.lenses_y() + 2 * k.y)) << k.far_z;
    }
  }
}

TEST(FrameRenderer, FramesOfAnAnimationDifferAndAStillCloudRepeats) {
  const Display d = test::small_display(24, 14, 5, 5);
  PointCloud f0 = small_scene(0.0), f1 = small_scene(1.0 / 30.0);
  const Placement p = compute_placement(f0, d, FitMode::Auto);
  apply_placement(f0, p);
  apply_placement(f1, p);
  for (Method m : {Method::Mvr, Method::Mdibr}) {
    FrameRenderer r(d, settings(m, true));
    r.render(f0);
    const std::vector<Rgba8> e0 = r.eia().data;
    r.render(f1);
    EXPECT_NE(r.eia().data, e0) << method_name(m);
    // The same points again, unchanged: the same frame (the warped one fills from a frame of
    // the same points, so its holes are filled alike).
    FrameRenderer still(d, settings(m, true));
    still.render(f0);
    still.render(f0, false);
    const FrameReport& again = still.render(f0, false);
    EXPECT_EQ(again.stages.ms("lod"), 0.0) << "nothing rebuilt";
    if (m == Method::Mvr) {
      EXPECT_EQ(still.eia().data, e0);
    }
  }
}

TEST(FrameRenderer, APoseIsTheCameraMovedAndAStillCloudKeepsItsLevelOfDetail) {
  const Display d = test::small_display(24, 14, 5, 5);
  PointCloud c = small_scene();
  fit_to_display(c, d, FitMode::Auto);
  // A quarter turn about the vertical axis, exact in float (x' = z, z' = -x), splats doubled.
  PointPose quarter;
  quarter.r = {0, 0, 1, 0, 1, 0, -1, 0, 0};
  quarter.splat_scale = 2;
  PointCloud turned = c;
  for (std::size_t i = 0; i < c.size(); ++i) {
    turned.x[i] = c.z[i];
    turned.z[i] = -c.x[i];
    turned.radius[i] = 2 * c.radius[i];
  }
  for (const Method m : {Method::Mvr, Method::Mdibr}) {
    // Every point: the turned camera's picture is the turned points', byte for byte, whether
    // posed from the first frame or after one unposed frame.
    FrameRenderer posed(d, settings(m, false)), moved(d, settings(m, false)), direct(d, settings(m, false));
    posed.render(c, true, nullptr, quarter);
    moved.render(c);
    moved.reset();  // (a first frame again, as direct's is)
    moved.render(c, false, nullptr, quarter);
    direct.render(turned);
    EXPECT_EQ(posed.eia().data, direct.eia().data) << method_name(m);
    EXPECT_EQ(moved.eia().data, direct.eia().data) << method_name(m);
  }
  // With the level of detail: one hierarchy for every pose, culled and chosen as the posed
  // points lie (close to what the turned points' own hierarchy shows).
  FrameRenderer still(d, settings(Method::Mdibr, true), true), own(d, settings(Method::Mdibr, true), true);
  const Lod* lod = still.render(c).lod;
  ASSERT_NE(lod, nullptr);
  const std::vector<Rgba8> unposed = still.eia().data;
  still.reset();
  const FrameReport& r = still.render(c, false, nullptr, quarter);
  EXPECT_EQ(r.lod, lod);
  EXPECT_EQ(r.stages.ms("lod"), 0.0) << "the hierarchy is not built again";
  EXPECT_NE(still.eia().data, unposed);
  own.render(turned);
  // (A quarter turn maps the octree's cubes onto the turned points' own: 1.0 measured; 0.9977
  // with the chunks culled and the levels chosen where the unposed points lie.)
  EXPECT_GT(mean_ssim(still.views(), own.views()), 0.9995);
  PointPose nearer = quarter;
  nearer.t = {0.0, 0.0, 0.004};
  EXPECT_EQ(still.render(c, false, nullptr, nearer).lod, lod);
  EXPECT_EQ(still.report().stages.ms("lod"), 0.0);
}

// A wall of panels: each panel renders its tile of the wall (tiles hold whole lenses), fitted
// and seen by the wall's cameras, so the tiles are the wall's EIA cut into parts.
TEST(FrameRenderer, TheTilesOfAWallAreItsEiaCutIntoParts) {
  for (const auto& [cols, rows] : {std::pair{2, 1}, std::pair{2, 2}}) {
    Display wall = test::small_display(24 * cols, 14 * rows, 5, 5);
    wall.panel_width_m = 0.1 * cols;
    PointCloud c = small_scene();
    const double wall_scale = fit_to_display(c, wall, FitMode::Auto).scale;
    FrameRenderer whole(wall, settings(Method::Mvr, false)), whole_mdibr(wall, settings(Method::Mdibr, false));
    whole.render(c);
    whole_mdibr.render(c);
    const Image<Rgba8>& truth = whole.eia();
    for (int r = 0; r < rows; ++r)
      for (int col = 0; col < cols; ++col) {
        Display tile = test::small_display(24, 14, 5, 5);
        tile.tile = {cols, rows, col, r};
        PointCloud t = small_scene();
        EXPECT_EQ(fit_to_display(t, tile, FitMode::Auto).scale, wall_scale) << "fitted to the wall";
        // The tile's pixels of the wall's EIAs (MVR's, MDIBR's).
        Image<Rgba8> part(tile.panel_px_x, tile.panel_px_y), mpart(tile.panel_px_x, tile.panel_px_y);
        for (int y = 0; y < part.height; ++y)
          for (int x = 0; x < part.width; ++x) {
            part.at(x, y) = truth.at(col * part.width + x, r * part.height + y);
            mpart.at(x, y) = whole_mdibr.eia().at(col * part.width + x, r * part.height + y);
          }
        FrameRenderer mvr(tile, settings(Method::Mvr, false)), mdibr(tile, settings(Method::Mdibr, false));
        mvr.render(t);
        mdibr.render(t);
        const std::string which = std::to_string(cols) + "x" + std::to_string(rows) + " tile " + std::to_string(col) + "," + std::to_string(r);
        std::size_t same = 0;
        for (std::size_t i = 0; i < part.data.size(); ++i) same += part.data[i] == mvr.eia().data[i];
        EXPECT_GE(double(same), 0.999 * double(part.data.size())) << which << ": MVR's pixels, but where float rounding differs";
        EXPECT_GE(ssim(luma(part.data), luma(mvr.eia().data), part.width, part.height), 0.999) << which;
        // MDIBR's tile (references for the tile's frustum) is the wall's MDIBR there, and scores
        // against the wall's MVR what the wall's own MDIBR scores (0.979-0.991 on this scene, whose
        // torus and cubes hide backdrop from all four corners: measured; the tiles 0.976-0.991).
        EXPECT_GE(ssim(luma(mpart.data), luma(mdibr.eia().data), part.width, part.height), 0.995) << which << ": MDIBR against the wall's";
        EXPECT_GE(ssim(luma(part.data), luma(mdibr.eia().data), part.width, part.height),
                  ssim(luma(part.data), luma(mpart.data), part.width, part.height) - 0.005)
            << which << ": MDIBR's tile against the wall's MVR";
      }
  }
}

// Bezels: with a gap of whole lenses between two panels, each panel is the wall's EIA, as a
// display spanning the gap would render it, less the gap's lens columns.
TEST(FrameRenderer, ABezelHidesWhatFallsBehindIt) {
  constexpr int kGapLenses = 3;
  Display wide = test::small_display(2 * 24 + kGapLenses, 14, 5, 5);
  wide.panel_width_m = 0.1 * (2 * 24 + kGapLenses) / 24.0;  // the tiles' pixel pitch
  PointCloud c = small_scene();
  const double wide_scale = fit_to_display(c, wide, FitMode::Auto).scale;
  FrameRenderer whole(wide, settings(Method::Mvr, false));
  whole.render(c);
  for (int col = 0; col < 2; ++col) {
    Display tile = test::small_display(24, 14, 5, 5);
    tile.tile = {2, 1, col, 0, kGapLenses * 5 * tile.pixel_pitch_m(), 0.0};
    PointCloud t = small_scene();
    EXPECT_NEAR(fit_to_display(t, tile, FitMode::Auto).scale, wide_scale, 1e-12 * wide_scale) << "fitted to the wall, gap included";
    FrameRenderer mvr(tile, settings(Method::Mvr, false));
    mvr.render(t);
    const int x0 = col * (24 + kGapLenses) * 5;  // the tile's first pixel column in the wide EIA
    std::size_t same = 0, count = 0;
    for (int y = 0; y < tile.panel_px_y; ++y)
      for (int x = 0; x < tile.panel_px_x; ++x, ++count) same += mvr.eia().at(x, y) == whole.eia().at(x0 + x, y);
    EXPECT_GE(double(same), 0.999 * double(count)) << "tile " << col << ": the wide display's pixels, but where float rounding differs";
  }
}

TEST(FrameRenderer, ResetMakesTheNextFrameAFirstFrame) {
  const Display d = test::small_display(24, 14, 5, 5);
  PointCloud f0 = small_scene(0.0), f1 = small_scene(0.5);
  const Placement p = compute_placement(f0, d, FitMode::Auto);
  apply_placement(f0, p);
  apply_placement(f1, p);
  FrameRenderer stream(d, settings(Method::Mdibr, true)), fresh(d, settings(Method::Mdibr, true));
  stream.render(f0);
  stream.render(f1);
  ASSERT_GT(stream.report().holes->from_previous, 0u);
  fresh.render(f1);
  EXPECT_NE(stream.eia().data, fresh.eia().data);
  stream.reset();
  stream.render(f1);
  EXPECT_EQ(stream.report().holes->from_previous, 0u);
  EXPECT_EQ(stream.eia().data, fresh.eia().data);
}

}  // namespace
}  // namespace px
