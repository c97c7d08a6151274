// PRR (render/prr.h): the display's voxel grid from its optics, a plane at a known depth
// lighting the pixels its projection predicts, the table kept across frames, the views of a
// sample equal to the EIA's, the same EIA whatever the thread count, and the frame against
// the MVR ground truth.
#include "render/prr.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <random>

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include "core/cpu.h"
#include "eval/metrics.h"
#include "interleave/interleave.h"
#include "render/prr_internal.h"
#include "render/frame_renderer.h"
#include "scene/scene.h"
#include "support/fixtures.h"

namespace px {
namespace {

RenderSettings prr_settings(bool lod = false) {
  RenderSettings s;
  s.method = Method::Prr;
  s.lod.enabled = lod;
  return s;
}

TEST(Prr, VoxelDepthStepIsTwoGapsPerLensPitchOfTheDisplay) {
  // The paper display: pixel pitch p = 90 um, r_x = 80 views across 40 degrees, so the views'
  // slope step is 2 tan(20 deg) / 80 = 0.0091 and the lens gap g = p / 0.0091 = 9.89 mm. A
  // voxel one lens pitch wide (7.2 mm) is dq = 2 g r_x / (r_x - 1) = 20.03 mm deep: its depth
  // shifts by exactly one lens pitch between the central and the outermost view.
  const Display d = paper_display();
  const double step = 2.0 * std::tan(20.0 * M_PI / 180.0) / 80.0, g = d.pixel_pitch_m() / step;
  EXPECT_NEAR(g, 9.891e-3, 1e-6);
  const PrrGrid grid = prr_grid(d, 1.0, -0.05, 0.07);
  EXPECT_NEAR(grid.dq, 2.0 * g * 80.0 / 79.0, 1e-9);
  EXPECT_NEAR(grid.dq, 0.02003, 1e-5);
  // Slab centres on the lattice of dq from the ZPP (in the outermost views a slab then moves
  // its voxels by whole pixels), holding the range: centres -2 dq .. 3 dq, [-0.0501, 0.0701).
  EXPECT_NEAR(grid.q_origin, -2.5 * grid.dq, 1e-12);
  EXPECT_EQ(grid.nk, 6);
  // Laterally, the views' 48 x 27 frame widened by the farthest shift (0.08 m: 4 lens pitches
  // in the outermost views) and one voxel more.
  // (5 voxels, or 6 where the shift's rounding reaches past 4 lens pitches.)
  EXPECT_GE(grid.u_origin, -6.0);
  EXPECT_LE(grid.u_origin, -5.0);
  EXPECT_GE(grid.u_origin + grid.nu, 48 + 5);
  EXPECT_LE(grid.u_origin + grid.nu, 48 + 6);
  EXPECT_GE(grid.v_origin, -6.0);
  EXPECT_LE(grid.v_origin, -5.0);
  EXPECT_GE(grid.v_origin + grid.nv, 27 + 5);
  EXPECT_LE(grid.v_origin + grid.nv, 27 + 6);
  // Half the pitch: half the depth step.
  EXPECT_NEAR(prr_grid(d, 0.5, -0.05, 0.07).dq, grid.dq / 2, 1e-12);
  // A range deeper than kPrrMaxSlabs slabs: the step doubles until it fits.
  const PrrGrid deep = prr_grid(d, 1.0, -3.0, 3.0);
  EXPECT_LE(deep.nk, kPrrMaxSlabs);
  EXPECT_NEAR(deep.dq, 2 * grid.dq, 1e-12);
  // Views of 40 x the pixels (1920 x 1080, as a quilt's cameras): 241 slabs of 2227 x 1386
  // voxels would be 744 million; the step doubles until at most kPrrMaxVoxels (16 slabs).
  const Display big = with_view_size(d, 1920, 1080).value();
  const PrrGrid wide = prr_grid(big, 1.0, -0.05, 0.07);
  EXPECT_LE(double(wide.nk) * wide.nu * wide.nv, double(kPrrMaxVoxels));
  EXPECT_GT(double(wide.nk) * wide.nu * wide.nv, double(kPrrMaxVoxels) / 4);
  EXPECT_NEAR(wide.dq, 16 * grid.dq / 40, 1e-12);
}

TEST(Prr, PlaneAtAKnownDepthLightsThePixelsItsProjectionCovers) {
  // A uniform plane 4 cm in front of the ZPP: between the outermost views it moves by 8.3
  // view pixels. In every view, each pixel whose centre's ray meets the plane at least one
  // voxel (one pixel) inside its edge shows the plane's colour; each whose ray passes at
  // least one pixel outside shows the background. (The band between: the voxels' rounding.)
  const Display d = test::small_display(32, 18, 8, 8);
  const double Z = 0.04, X0 = -0.02, X1 = 0.015, Y0 = -0.01, Y1 = 0.012;
  PointCloud c = test::plane(X0, X1, Y0, Y1, Z, 280, 176, false);
  const Rgba8 color = c.color.front();
  FrameRenderer r(d, prr_settings(), true);
  r.render(c);
  std::size_t inside = 0, outside = 0;
  double u_first = 0, u_last = 0;  // the plane's left edge in the top row's outermost views
  for (const ViewId v : all_views(d)) {
    const Projection lo = project(d, v, X0, Y1, Z), hi = project(d, v, X1, Y0, Z);  // (v grows downwards)
    if (v.b == 0 && v.a == 0) u_first = lo.u;
    if (v.b == 0 && v.a == 7) u_last = lo.u;
    const auto view = r.views().view(v);
    for (int m = 0; m < d.lenses_y(); ++m)
      for (int l = 0; l < d.lenses_x(); ++l) {
        const double u = l + 0.5, w = m + 0.5;
        const bool in = u > lo.u + 1 && u < hi.u - 1 && w > lo.v + 1 && w < hi.v - 1;
        const bool out = u < lo.u - 1 || u > hi.u + 1 || w < lo.v - 1 || w > hi.v + 1;
        const Rgba8 got = view[std::size_t(m) * d.lenses_x() + l];
        if (in) {
          ++inside;
          EXPECT_EQ(got, color) << "view " << v.a << "," << v.b << " pixel " << l << "," << m;
        } else if (out) {
          ++outside;
          EXPECT_EQ(got, r.settings().background) << "view " << v.a << "," << v.b << " pixel " << l << "," << m;
        }
      }
  }
  EXPECT_GT(std::fabs(u_last - u_first), 8.0);  // the plane does move across the views (by 8.3 pixels)
  EXPECT_GT(inside, 64u * 30);
  EXPECT_GT(outside, 64u * 400);
}

// The retrace's work is counted in runs (PrrStats::runs: a stretch of one voxel row in one
// depth slab): a plane at one depth is one run a voxel row, whatever its size; the same plane
// tilted in depth crosses slabs along its rows, and each crossing starts a run.
TEST(Prr, ARunIsAVoxelRowsStretchInOneSlab) {
  const Display d = test::small_display(32, 18, 8, 8);
  PointCloud flat = test::plane(-0.02, 0.015, -0.01, 0.012, 0.0, 280, 176, false);
  PointCloud tilted = flat;
  for (std::size_t i = 0; i < tilted.size(); ++i) tilted.z[i] = 0.03f * (tilted.x[i] + 0.0025f) / 0.0175f;  // -3 to +3 cm
  FrameRenderer rf(d, prr_settings()), rt(d, prr_settings());
  const PrrStats f = rf.render(flat).prr.value(), t = rt.render(tilted).prr.value();
  ASSERT_GT(f.runs, 0u);
  EXPECT_EQ(f.voxels % f.runs, 0u) << f.voxels << " voxels in " << f.runs << " runs: rows of one length, one run each";
  EXPECT_GE(f.voxels / f.runs, 20u);  // a row spans the plane's 3.5 cm
  EXPECT_GE(t.runs, 3 * f.runs) << "the tilted plane crosses slabs along its rows";
  EXPECT_LE(t.runs, t.voxels);
}

TEST(Prr, TableIsBuiltOncePerDisplayAndDepthRange) {
  const Display d = test::small_display(32, 18, 8, 8);
  PointCloud near = test::plane(-0.02, 0.02, -0.01, 0.01, 0.01, 100, 60, true);
  PointCloud far = test::plane(-0.02, 0.02, -0.01, 0.01, -0.06, 100, 60, true);
  FrameRenderer r(d, prr_settings());
  r.render(near);
  r.render(near, false);
  // A frame whose points lie within the cached grid's depths keeps it.
  PointCloud shallower = test::plane(-0.02, 0.02, -0.01, 0.01, 0.0105, 100, 60, true);
  r.render(shallower);
  const double built_with_near = r.report().stages.ms("table");
  EXPECT_EQ(built_with_near, 0.0) << "no table stage once it is built";
  // Another depth range grows it, once.
  r.render(far);
  EXPECT_GT(r.report().stages.ms("table"), 0.0);
  r.render(near);
  EXPECT_EQ(r.report().stages.ms("table"), 0.0) << "the grown grid holds both";

  // The workspace itself: one build for a stream of frames within one grid.
  PrrWorkspace w;
  Image<Rgba8> eia(d.panel_px_x, d.panel_px_y);
  StageTimer t;
  const SplatPoints pts = prepare_splat_points(near, d, 4);
  const AllPoints all(pts);
  for (int i = 0; i < 3; ++i) render_prr_eia(all, d, prr_settings(), {}, eia, t, w);
  EXPECT_EQ(w.table_builds(), 1u);
  EXPECT_GT(w.grid().nk, 0);
}

TEST(Prr, ViewsOfASampleEqualTheEiasViews) {
  // render_prr_views writes a small sample view by view (its own kernel) and a large one
  // through the EIA; both show what the EIA shows through the lenses.
  const Display d = test::small_display(24, 14, 8, 8);
  PointCloud c = default_scene(0.0, 60000);
  fit_to_display(c, d, FitMode::Auto);
  FrameRenderer whole(d, prr_settings(true), true);
  whole.render(c);
  for (const std::vector<ViewId>& sample :
       {std::vector<ViewId>{{0, 0}, {7, 7}, {3, 5}, {6, 1}}, std::vector<ViewId>(all_views(d))}) {
    FrameRenderer alone(d, prr_settings(true));
    std::size_t seen = 0, lit = 0;
    std::mutex m;  // (the sink runs on worker threads)
    alone.render_views(c, sample, [&](ViewId v, std::span<const Rgba8> px) {
      const std::lock_guard<std::mutex> lock(m);
      const auto want = whole.views().view(v);
      EXPECT_TRUE(std::equal(px.begin(), px.end(), want.begin())) << "view " << v.a << "," << v.b << " of " << sample.size();
      lit += std::size_t(std::count_if(px.begin(), px.end(), [&](Rgba8 p) { return p != whole.settings().background; }));
      ++seen;
    });
    EXPECT_EQ(seen, sample.size());
    EXPECT_GT(lit, seen * 100) << "the views show the scene";
  }
}

TEST(Prr, TheRetraceEqualsTheViewByViewKernelAtEverySubsamplingAndPitch) {
  // The EIA's retrace (runs of voxels a view, prr_internal.h, and span by span where a slab's
  // columns have no one shift: every view at h = 1/2 or 2 subsamples) against the view-by-view
  // kernel (render_prr_views on a small sample), which lights every voxel's spans from the
  // table: the same pixels, at S = 1 to 5 (S = 5 the filter's general case).
  const Display d = test::small_display(24, 14, 8, 8);
  PointCloud c = default_scene(0.2, 40000);
  fit_to_display(c, d, FitMode::Auto);
  const std::vector<ViewId> sample{{0, 0}, {7, 7}, {0, 7}, {3, 5}, {6, 1}, {4, 4}};
  for (const int S : {1, 2, 3, 4, 5})
    for (const double h : {1.0, 0.5, 2.0}) {
      RenderSettings s = prr_settings();
      s.supersample = S;
      PrrOptions o;
      o.voxel_px = h;
      const SplatPoints pts = prepare_splat_points(c, d, S);
      const AllPoints all(pts);
      PrrWorkspace we, wv;
      StageTimer t;
      Image<Rgba8> eia(d.panel_px_x, d.panel_px_y);
      render_prr_eia(all, d, s, o, eia, t, we);
      std::vector<Rgba8> want(std::size_t(d.lenses_x()) * d.lenses_y());
      std::size_t seen = 0, lit = 0;
      std::mutex m;  // (the sink runs on worker threads)
      render_prr_views(all, d, s, o, sample, [&](ViewId v, std::span<const Rgba8> px) {
        const std::lock_guard<std::mutex> lock(m);
        extract_view(d, eia, v, want);
        EXPECT_TRUE(std::equal(px.begin(), px.end(), want.begin())) << "S = " << S << ", h = " << h << ", view " << v.a << "," << v.b;
        lit += std::size_t(std::count_if(px.begin(), px.end(), [&](Rgba8 p) { return p != s.background; }));
        ++seen;
      }, t, wv);
      EXPECT_EQ(seen, sample.size());
      EXPECT_GT(lit, seen * 50) << "S = " << S << ", h = " << h << ": the views show the scene";
    }
}

TEST(Prr, EveryKernelBuildWritesTheSameKeysAndPixels) {
  // prr_internal.h's kernels, every build this CPU runs (the baseline, x86-64-v4, x86-64-v3),
  // on the same random keys and runs: runs longer and shorter than a vector, reaching past
  // either end of the view's columns, slabs without one shift among them; and against a
  // key-by-key reference.
  struct Build {
    const char* name;
    decltype(&prr_isa::base::light_view) light_view;
    decltype(&prr_isa::base::filter_view) filter_view;
  };
  std::vector<Build> builds{{"baseline", prr_isa::base::light_view, prr_isa::base::filter_view}};
#if PX_PRR_HAVE_V4
  if (cpu_has_x86_64_v4()) builds.push_back({"x86-64-v4", prr_isa::v4::light_view, prr_isa::v4::filter_view});
#endif
#if PX_PRR_HAVE_V3
  if (cpu_has_x86_64_v3()) builds.push_back({"x86-64-v3", prr_isa::v3::light_view, prr_isa::v3::filter_view});
#endif
  if (builds.size() == 1) GTEST_SKIP() << "built without, or on a CPU without, the x86-64-v4 and x86-64-v3 kernels";
  std::mt19937 rng(27);
  const int fl = 83, rows = 12, nu = 70;
  const std::vector<std::int32_t> shift{-7, 3, prr_isa::kIrregular, 25};
  const int x_origin = 7, width = (x_origin + std::max(fl, nu + 25) + 16 + 15) / 16 * 16;  // (as prr.cpp sizes a row)
  std::vector<std::uint32_t> run_keys;
  std::vector<prr_isa::Run> runs;
  std::vector<prr_isa::BandRow> band;
  for (int r = 0; r < 40; ++r) {
    const std::uint32_t run0 = std::uint32_t(runs.size());
    for (int i = int(rng() % 10); runs.size() - run0 < 3 && i < nu; ) {
      const int len = std::min(nu - i, 1 + int(rng() % 40));
      runs.push_back({i, len, std::uint32_t(run_keys.size())});
      for (int t = 0; t < len; ++t) run_keys.push_back(rng() % 5 == 0 ? prr_isa::kEmpty : std::uint32_t(rng()));
      while (run_keys.size() % 16) run_keys.push_back(prr_isa::kEmpty);
      i += len + 1 + int(rng() % 20);
    }
    band.push_back({std::uint32_t(r % rows) * std::uint32_t(width) + x_origin, std::uint32_t(r % 4), run0, std::uint32_t(runs.size()), 0});
  }
  // What every voxel column of every run lights, one key at a time.
  std::vector<std::uint32_t> want(std::size_t(rows) * width, prr_isa::kEmpty);
  for (const prr_isa::BandRow& row : band) {
    if (shift[row.slab] == prr_isa::kIrregular) continue;
    for (std::uint32_t u = row.run0; u < row.run1; ++u)
      for (int t = 0; t < runs[u].n; ++t) {
        std::uint32_t& k = want[std::size_t(std::int64_t(row.row) + runs[u].i0 + t + shift[row.slab])];
        k = std::min(k, run_keys[runs[u].key + std::size_t(t)]);
      }
  }
  EXPECT_GT(std::count_if(want.begin(), want.end(), [](std::uint32_t k) { return k != prr_isa::kEmpty; }), fl * rows / 4);
  for (const Build& build : builds) {
    std::vector<std::uint32_t> keys(want.size(), prr_isa::kEmpty);
    build.light_view(keys.data(), band.data(), band.size(), shift.data(), runs.data(), run_keys.data());
    EXPECT_TRUE(keys == want) << build.name;
  }
  for (const int S : {1, 2, 3, 4, 6}) {
    const int lens_rows = rows / S, lenses = fl / S, rx = 5;
    std::vector<std::uint32_t> scratch(2 * std::size_t(fl));
    // One pixel by hand: lens 1 of lens row 0, S x S subsamples from column x_origin + S.
    unsigned r = 0, g = 0, b = 0;
    for (int sy = 0; sy < S; ++sy)
      for (int sx = 0; sx < S; ++sx) {
        const std::uint32_t k = want[std::size_t(sy) * width + x_origin + S + sx];
        const Rgba8 c = k == prr_isa::kEmpty ? 0xff405060u : k;
        r += red(c), g += green(c), b += blue(c);
      }
    const unsigned n = unsigned(S * S);
    const Rgba8 px = S == 1 ? (want[std::size_t(x_origin) + 1] == prr_isa::kEmpty ? 0xff405060u : want[std::size_t(x_origin) + 1] | 0xff000000u)
                            : pack_rgba(std::uint8_t((r + n / 2) / n), std::uint8_t((g + n / 2) / n), std::uint8_t((b + n / 2) / n));
    std::vector<Rgba8> first;
    for (const Build& build : builds) {
      std::vector<std::uint32_t> keys = want;
      std::vector<Rgba8> out(std::size_t(lens_rows) * 3 * lenses * rx, 0);
      build.filter_view(keys.data(), width, x_origin, fl, S, lens_rows, lenses, rx, 0xff405060u, scratch.data(), out.data() + 2,
                        3 * std::size_t(lenses) * rx);
      EXPECT_EQ(std::count(keys.begin(), keys.begin() + std::ptrdiff_t(lens_rows) * S * width, prr_isa::kEmpty), lens_rows * S * width)
          << build.name << ", S = " << S << ": the rows read are reset, whole";
      EXPECT_EQ(out[2 + rx], px) << build.name << ", S = " << S;
      if (first.empty()) first = out;
      EXPECT_TRUE(out == first) << build.name << " against the baseline, S = " << S;
    }
  }
}

TEST(Prr, DispatchFollowsParallaxIsa) {
  // The retrace takes x86-64-v4's kernels where the CPU runs them and PARALLAX_ISA allows them,
  // else x86-64-v3's likewise, else the baseline's (ctest runs this with each setting).
  const char* isa = std::getenv("PARALLAX_ISA");
  const bool baseline = isa && std::strcmp(isa, "baseline") == 0, v3_cap = isa && std::strcmp(isa, "x86-64-v3") == 0;
  const bool v4 = PX_PRR_HAVE_V4 && cpu_has_x86_64_v4() && !baseline && !v3_cap;
  EXPECT_EQ(prr_isa::have_v4(), v4) << "PARALLAX_ISA=" << (isa ? isa : "");
  EXPECT_EQ(prr_isa::have_v3(), PX_PRR_HAVE_V3 && cpu_has_x86_64_v3() && !baseline && !v4) << "PARALLAX_ISA=" << (isa ? isa : "");
}

TEST(Prr, TheSameEiaWhateverTheThreadCount) {
  const Display d = test::small_display(48, 27, 8, 8);
  PointCloud c = default_scene(0.3, 80000);
  fit_to_display(c, d, FitMode::Auto);
  // (More workers than this machine's cores, so that an arena of 5 does run 5 threads.)
  tbb::global_control workers(tbb::global_control::max_allowed_parallelism, 8);
  const auto eia_with = [&](int threads) {
    tbb::task_arena arena(threads);
    return arena.execute([&] {
      FrameRenderer r(d, prr_settings(true));
      r.render(c);
      return r.eia().data;
    });
  };
  const std::vector<Rgba8> one = eia_with(1);
  EXPECT_TRUE(one == eia_with(2));
  EXPECT_TRUE(one == eia_with(5));
}

TEST(Prr, AVoxelsNearestPointScoresAboveItsAverage) {
  // The voxel's colour rule, measured: its point nearest the viewers (the default) against
  // the mean of its points (a box prefilter, as the level of detail's cells), every point
  // binned, on the default scene's 6 x 6 views of 48 x 27, against MVR. The mean mixes a
  // slab's front surface with what lies behind it within the slab.
  const Display d = test::small_display(48, 27, 6, 6);
  PointCloud c = default_scene(0.0);
  fit_to_display(c, d, FitMode::Auto);
  RenderSettings truth;
  truth.lod.enabled = false;
  FrameRenderer mvr(d, truth, true);
  mvr.render(c);
  const SplatPoints pts = prepare_splat_points(c, d, 4);
  const AllPoints all(pts);
  const std::vector<ViewId> views = all_views(d);
  const auto score = [&](PrrColor rule) {
    PrrOptions o;
    o.color = rule;
    PrrWorkspace w;
    StageTimer t;
    std::vector<double> s(views.size());
    render_prr_views(all, d, prr_settings(), o, views, [&](ViewId v, std::span<const Rgba8> px) {
      s[v.index(d.views_x())] = ssim(luma(mvr.views().view(v)), luma(px), d.lenses_x(), d.lenses_y());
    }, t, w);
    double sum = 0;
    for (double x : s) sum += x;
    return sum / double(s.size());
  };
  const double average = score(PrrColor::Average), nearest = score(PrrColor::Nearest);
  std::printf("prr against mvr, voxel colour: average %.4f, nearest %.4f\n", average, nearest);
  EXPECT_GT(nearest, average + 0.003);
}

TEST(Prr, CloseToTheGroundTruthOnASmallDisplay) {
  // The default scene on 6 x 6 views of 48 x 27 (as FrameRenderer's tests score MDIBR):
  // PRR's views (S = 4, the level of detail) against MVR's anti-aliased ones.
  const Display d = test::small_display(48, 27, 6, 6);
  PointCloud c = default_scene(0.0);
  fit_to_display(c, d, FitMode::Auto);
  RenderSettings truth;
  truth.lod.enabled = false;
  FrameRenderer mvr(d, truth, true), prr(d, prr_settings(true), true);
  mvr.render(c);
  prr.render(c);
  double sum = 0, worst = 1;
  for (const ViewId v : all_views(d)) {
    const double s = ssim(luma(mvr.views().view(v)), luma(prr.views().view(v)), d.lenses_x(), d.lenses_y());
    sum += s;
    worst = std::min(worst, s);
  }
  const double mean = sum / d.view_count();
  std::printf("prr against mvr: mean SSIM %.4f, worst view %.4f\n", mean, worst);
  // Measured 0.9725 and 0.9648 (0.9658 and 0.9388 with the slabs' faces on the lattice;
  // fast MDIBR on this display: 0.9660, frame_renderer_test).
  EXPECT_GT(mean, 0.969);
  EXPECT_GT(worst, 0.955);
}

}  // namespace
}  // namespace px
