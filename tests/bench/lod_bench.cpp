// Level-of-detail build speed: PCL's octree against the radix-sort builder on the same
// cloud (the whole hierarchy), and the per-frame path (only the levels the paper display
// can show) on the default million-point scene. items_per_second = input points.
#include <filesystem>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "display/display.h"
#include "lod/lod.h"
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
  o.finest_cell = finest_useful_cell(c, paper_display(), LodSettings{}.tolerance_px);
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

BENCHMARK_CAPTURE(BM_LodBuild, dragon_octree, LodMethod::Octree, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LodBuild, dragon_sort, LodMethod::Sort, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LodBuild, scene_octree, LodMethod::Octree, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LodBuild, scene_sort, LodMethod::Sort, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LodPerFrame, scene_octree, LodMethod::Octree)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LodPerFrame, scene_sort, LodMethod::Sort)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LodPerFrame, scene_hash, LodMethod::Hash)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LodPerFrameOneThread, scene_sort, LodMethod::Sort)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace px

BENCHMARK_MAIN();
