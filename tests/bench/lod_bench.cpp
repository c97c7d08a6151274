// Level-of-detail build speed: PCL's octree against the radix-sort builder on the same
// cloud (the whole hierarchy), and the per-frame path (only the levels the paper display
// can show) on the default million-point scene. items_per_second = input points.
#include <array>
#include <cmath>
#include <filesystem>
#include <optional>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "display/display.h"
#include "lod/lod.h"
#include "lod/lod_internal.h"
#include "io/ply.h"
#include "render/frame_points.h"
#include "scene/scene.h"

namespace px {
namespace {

const PointCloud& dragon() {
  static const PointCloud c = [] {
    const std::string path = std::string(PX_DATA_DIR) + "/dragon_vrip.ply";
    PointCloud p;
    if (!std::filesystem::exists(path)) return p;
    p = read_ply(path).value();
    complete_attributes(p);
    fit_to_display(p, paper_display(), FitMode::Auto);
    return p;
  }();
  return c;
}

const PointCloud& scene() {
  static const PointCloud c = [] {
    PointCloud p = default_scene(0.0);
    fit_to_display(p, paper_display(), FitMode::Auto);
    return p;
  }();
  return c;
}

void BM_LodBuild(benchmark::State& state, LodMethod method, bool use_dragon) {
  const PointCloud& c = use_dragon ? dragon() : scene();
  if (c.size() == 0) { state.SkipWithError("dragon missing: run tools/fetch-data.sh"); return; }
  LodBuildOptions o;
  o.method = method;
  std::size_t levels = 0;
  for (auto _ : state) {
    Lod lod = build_lod(c, o);
    levels = lod.levels.size();
    benchmark::DoNotOptimize(lod);
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(c.size()));
  state.counters["levels"] = double(levels);
}

// What an animated frame costs: the levels coarser than the default tolerance at the
// paper display, without the input level, by a builder that keeps its memory from frame to
// frame (as bench and render do).
void BM_LodPerFrame(benchmark::State& state, LodMethod method) {
  const PointCloud& c = scene();
  LodBuildOptions o;
  o.method = method;
  o.keep_input = false;
  o.finest_cell = finest_useful_cell(c, paper_display(), kLodTolerancePx);
  std::size_t finest = 0;
  LodBuilder builder;
  for (auto _ : state) {
    const Lod& lod = builder.build(c, o);
    finest = lod.levels.front().size();
    benchmark::DoNotOptimize(&lod);
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(c.size()));
  state.counters["finest_level_points"] = double(finest);
}

// The same on one thread (TBB limited to one): all the work of a frame's build, which the
// CPU time measures on a machine busy with other work, where the wall clock of two threads
// measures the other work too.
void BM_LodPerFrameOneThread(benchmark::State& state, LodMethod method) {
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  BM_LodPerFrame(state, method);
}

// What serve's display-aware level costs a frame (stream/serve.cpp display_level_view, for
// --display paper): the placed cloud's bounds, once, in parallel, then the finest useful
// level alone (finest_only), by a builder kept from frame to frame. On both threads and on
// one. counters: the level's points.
void BM_LodDisplayLevel(benchmark::State& state, bool one_thread) {
  std::optional<tbb::global_control> one;
  if (one_thread) one.emplace(tbb::global_control::max_allowed_parallelism, 1);
  const PointCloud& c = scene();
  const Display d = paper_display();
  std::size_t points = 0;
  LodBuilder builder;
  for (auto _ : state) {
    const Bounds b = bounds_in_parallel(c);
    LodBuildOptions o;
    o.bounds = &b;
    o.method = LodMethod::Sort;
    o.finest_cell = finest_useful_cell(double(b.max[2]), d, kLodTolerancePx);
    o.keep_input = false;
    o.finest_only = true;
    const Lod& lod = builder.build(c, o);
    points = lod.levels.front().size();
    benchmark::DoNotOptimize(&lod);
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(c.size()));
  state.counters["level_points"] = double(points);
}

// The host's own share of a frame's build on the GPU (gl/gpu_lod.h), besides uploading the
// points and reading back the chunk tables: the grid, from the cloud's bounds (make_grid with
// the display's finest useful cell, as the per-frame path asks). counters: the grid's depth.
void BM_LodPerFrameGrid(benchmark::State& state) {
  const PointCloud& c = scene();
  const float cell = finest_useful_cell(c, paper_display(), kLodTolerancePx);
  int depth = 0;
  for (auto _ : state) {
    const lod_detail::Grid g = lod_detail::make_grid(c, cell);
    depth = g.depth;
    benchmark::DoNotOptimize(g);
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(c.size()));
  state.counters["depth"] = double(depth);
}

// A still scan turned in the window, a degree a frame: the points' part of a frame (the level
// of detail, the centre view's selection and the preparation of the level it chose), with the
// turn as the camera's motion (PointPose: the hierarchy built once, before the loop) against
// the turned points as a new cloud each frame (their per-frame levels, as the window did
// before). items_per_second = the scan's points.
void BM_TurnedStill(benchmark::State& state, bool camera) {
  const PointCloud& c = dragon();
  if (c.size() == 0) { state.SkipWithError("dragon missing: run tools/fetch-data.sh"); return; }
  const Display d = paper_display();
  const LodSelection view{};
  StageTimer timer;
  LodBuilder builder;
  FramePoints still(c, d, 4, lod_policy(view, std::nullopt, false), timer, &builder);
  PointCloud turned = c;
  LodBuilder per_frame_builder;
  ViewSelection sel;
  double deg = 0;
  for (auto _ : state) {
    deg += 1.0;
    PointPose pose;
    const double co = std::cos(deg * M_PI / 180), si = std::sin(deg * M_PI / 180);
    pose.r = {co, 0, si, 0, 1, 0, -si, 0, co};
    if (camera) {
      still.set_pose(c, pose, timer);
      still.points().select(0, 0, {}, sel);
    } else {
      for (std::size_t i = 0; i < c.size(); ++i) {
        const std::array<double, 3> p = pose.apply(c.x[i], c.y[i], c.z[i]);
        turned.x[i] = float(p[0]), turned.y[i] = float(p[1]), turned.z[i] = float(p[2]);
      }
      FramePoints moved(turned, d, 4, lod_policy(view, std::nullopt, true), timer, &per_frame_builder);
      moved.points().select(0, 0, {}, sel);
    }
    benchmark::DoNotOptimize(sel.ranges.data());
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(c.size()));
  state.counters["level"] = double(sel.level);
}

BENCHMARK_CAPTURE(BM_TurnedStill, dragon_camera_pose, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_TurnedStill, dragon_points_moved, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LodBuild, dragon_octree, LodMethod::Octree, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LodBuild, dragon_sort, LodMethod::Sort, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LodBuild, scene_octree, LodMethod::Octree, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LodBuild, scene_sort, LodMethod::Sort, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LodPerFrame, scene_octree, LodMethod::Octree)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LodPerFrame, scene_sort, LodMethod::Sort)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LodPerFrame, scene_hash, LodMethod::Hash)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LodPerFrameOneThread, scene_sort, LodMethod::Sort)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LodDisplayLevel, scene_paper, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LodDisplayLevel, scene_paper_one_thread, true)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LodPerFrameGrid)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace px

BENCHMARK_MAIN();
