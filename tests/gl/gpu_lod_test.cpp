// The per-frame level of detail built on the GPU (gl/gpu_lod.h) against the CPU's LodBuilder
// (LodMethod::Sort without level 0, the per-frame path) on the animated default scene and the
// dragon: the same levels, cells, chunk ranges and bounds; the points within float tolerance
// of the CPU's, and on llvmpipe (IEEE doubles) bit for bit. Points within float rounding of a
// cell boundary (where a driver whose doubles are not IEEE's could put a point in the next
// cell) are counted and must be few. Runs on whatever GL the machine has (llvmpipe here).
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>

#include "eval/metrics.h"
#include "gl/context.h"
#include "gl/gl_backend.h"
#include "gl/gpu_lod.h"
#include "io/ply.h"
#include "lod/lod_internal.h"
#include "lod/lod_view.h"
#include "render/frame_renderer.h"
#include "scene/color.h"
#include "scene/scene.h"
#include "gl_fixture.h"
#include "support/fixtures.h"

namespace px {
namespace {

using test::context;  // the program's one context (gl_fixture.h)

bool ieee_doubles() { return context()->info().renderer.find("llvmpipe") != std::string::npos; }

// The points some coordinate of which lies within one float step of an inner boundary of the
// finest cells (the grid of options, as the CPU builder makes it).
std::size_t near_boundaries(const PointCloud& c, const LodBuildOptions& options) {
  const lod_detail::Grid g = lod_detail::make_grid(c, options.finest_cell);
  const double cell = g.cell(), inv = 1.0 / cell;
  std::size_t count = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    bool near = false;
    for (int a = 0; a < 3; ++a) {
      const float v = (a == 0 ? c.x : a == 1 ? c.y : c.z)[i];
      const double k = (double(v) - g.min[a]) * inv;
      const double step = std::abs(double(std::nextafter(v, std::numeric_limits<float>::infinity())) - double(v));
      if (k >= 0.5 && std::abs(k - std::round(k)) * cell <= step) near = true;
    }
    count += near;
  }
  return count;
}

struct Compared {
  std::size_t points = 0, identical = 0, off = 0;  // off: beyond float tolerance
  std::size_t ranges_differ = 0;
};

// gpu against cpu, level by level.
Compared compare(const Lod& cpu, const Lod& gpu) {
  Compared r;
  EXPECT_EQ(gpu.depth, cpu.depth);
  EXPECT_EQ(gpu.method, LodMethod::Sort);
  EXPECT_EQ(gpu.levels.size(), cpu.levels.size());
  EXPECT_EQ(gpu.chunk_count(), cpu.chunk_count());
  if (gpu.levels.size() != cpu.levels.size() || gpu.chunk_count() != cpu.chunk_count()) return r;
  for (std::size_t k = 0; k < cpu.chunk_count(); ++k) {
    EXPECT_EQ(gpu.chunk_bounds[k].min, cpu.chunk_bounds[k].min) << "chunk " << k;
    EXPECT_EQ(gpu.chunk_bounds[k].max, cpu.chunk_bounds[k].max) << "chunk " << k;
  }
  for (std::size_t l = 0; l < cpu.levels.size(); ++l) {
    const LodLevel &a = cpu.levels[l], &b = gpu.levels[l];
    EXPECT_EQ(b.cell, a.cell) << "level " << l;
    EXPECT_EQ(b.points.origin, a.points.origin);
    EXPECT_EQ(b.chunk_begin.size(), a.chunk_begin.size());
    for (std::size_t k = 0; k < std::min(a.chunk_begin.size(), b.chunk_begin.size()); ++k)
      r.ranges_differ += a.chunk_begin[k] != b.chunk_begin[k];
    for (std::size_t k = 0; k < std::min(a.chunk_max_radius.size(), b.chunk_max_radius.size()); ++k)
      EXPECT_NEAR(b.chunk_max_radius[k], a.chunk_max_radius[k], 1e-6 * a.chunk_max_radius[k]) << "level " << l << " chunk " << k;
    EXPECT_EQ(b.size(), a.size()) << "level " << l;
    if (b.size() != a.size()) continue;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const PointCloud &p = a.points, &q = b.points;
      ++r.points;
      const bool same = std::bit_cast<std::uint32_t>(p.x[i]) == std::bit_cast<std::uint32_t>(q.x[i]) &&
                        std::bit_cast<std::uint32_t>(p.y[i]) == std::bit_cast<std::uint32_t>(q.y[i]) &&
                        std::bit_cast<std::uint32_t>(p.z[i]) == std::bit_cast<std::uint32_t>(q.z[i]) &&
                        std::bit_cast<std::uint32_t>(p.radius[i]) == std::bit_cast<std::uint32_t>(q.radius[i]) &&
                        p.color[i] == q.color[i];
      r.identical += same;
      if (same) continue;
      const float tol = 1e-5f * a.cell;
      const auto channel_off = [&](int s) { return std::abs(int((p.color[i] >> s) & 255u) - int((q.color[i] >> s) & 255u)) > 1; };
      r.off += std::abs(p.x[i] - q.x[i]) > tol || std::abs(p.y[i] - q.y[i]) > tol || std::abs(p.z[i] - q.z[i]) > tol ||
               std::abs(p.radius[i] - q.radius[i]) > 1e-6f * p.radius[i] || channel_off(0) || channel_off(8) || channel_off(16) ||
               (p.color[i] >> 24) != (q.color[i] >> 24);
    }
  }
  return r;
}

// cloud's per-frame levels on the GPU against the CPU's. near: the share of points that may lie
// within float rounding of a cell boundary (all of them where the cells near float resolution).
void expect_gpu_lod_matches(const PointCloud& cloud, const LodBuildOptions& options, const char* what, double near = 1e-3) {
  ASSERT_NE(context(), nullptr);
  auto made = GpuLodBuilder::make();
  ASSERT_TRUE(made.ok()) << made.status().message();
  GpuLodBuilder& gpu = *made.value();
  LodBuilder cpu;
  const Lod& want = cpu.build(cloud, options);
  for (int frame = 0; frame < 2; ++frame) {  // a second build reuses the first's buffers
    const std::uint64_t reads_before = gl_buffer_reads(), dispatches_before = gl_dispatches();
    const Status s = gpu.build(cloud, options);
    ASSERT_TRUE(s.ok()) << s.message();
    const std::uint64_t dispatches = gl_dispatches() - dispatches_before;
    // At the end the plan (the grid's depth and side with it), the chunks' bounds (2) and
    // tables (2): no count read back a depth, nor the grid (the first build reads its depth
    // before the sort, and a cloud whose levels outgrow the output reads the plan once more).
    if (frame == 1) {
      EXPECT_EQ(gl_buffer_reads() - reads_before, 5u) << what;
    }
    const Lod got = gpu.read_points();
    for (std::size_t l = 0; l < got.levels.size(); ++l) EXPECT_EQ(gpu.points_in_level(l), got.levels[l].size());
    // The dispatches of a build: the bounds and the grid from them, the codes; per
    // 4-bit sort pass its count, its histogram's scan (one workgroup) and its scatter; the
    // points' run heads and their runs' scan (3 dispatches, the one-workgroup one planning the
    // finest depth); per depth its cells and its level (with, but at the chunk depth, its
    // cells' run heads), and but for the chunk depth its runs' scan (planning the next).
    if (frame == 1) {
      const std::uint64_t passes = (3 * std::uint64_t(got.depth) + 3) / 4, depths = std::uint64_t(got.depth - kChunkDepth) + 1;
      EXPECT_EQ(dispatches, 2 + 1 + 3 * passes + 4 + 2 * depths + 3 * (depths - 1)) << what;
    }
    const std::size_t boundary = near_boundaries(cloud, options);
    const Compared c = compare(want, got);
    std::printf("%s: depth %d, %zu levels, %zu chunks; %zu level points, %zu bit-identical, %zu beyond float tolerance, "
                "%zu chunk ranges differ; %zu of %zu points within float rounding of a cell boundary\n",
                what, got.depth, got.levels.size(), got.chunk_count(), c.points, c.identical, c.off, c.ranges_differ, boundary,
                cloud.size());
    EXPECT_LE(double(boundary), near * double(cloud.size())) << what;
    // A point in the next cell changes a cell of every level; the CPU's chunks otherwise.
    EXPECT_LE(c.off, 8 * boundary) << what;
    EXPECT_LE(c.ranges_differ, boundary) << what;
    if (ieee_doubles()) {  // the CPU's arithmetic in the CPU's order: the same bits
      EXPECT_EQ(c.identical, c.points) << what;
      EXPECT_EQ(c.ranges_differ, 0u) << what;
    }
  }
}

// The animated default scene (1,008,000 points), a later frame, as the per-frame path builds it.
TEST(GpuLod, DefaultSceneEqualsTheCpusPerFrameLevels) {
  const PointCloud c = default_scene(0.5);
  LodBuildOptions o;
  o.keep_input = false;
  expect_gpu_lod_matches(c, o, "default scene");
}

// The same with a coarser grid and, much finer, the deepest octree (63-bit codes: the sort's
// passes over the codes' high word), whose cells are a few float steps wide.
TEST(GpuLod, CoarseAndDeepestGridsEqualTheCpus) {
  const PointCloud c = default_scene(0.25, 60000);
  const Bounds b = bounds(c);
  const float side = std::max({b.extent()[0], b.extent()[1], b.extent()[2]});
  LodBuildOptions o;
  o.keep_input = false;
  o.finest_cell = side / 64;
  expect_gpu_lod_matches(c, o, "default scene, finest cell side / 64");
  o.finest_cell = side / float(1 << 22);
  expect_gpu_lod_matches(c, o, "default scene, the deepest octree", 1.0);
}

// A build assumes the last build's depth (nothing read back before its sort); where the grid
// made on the GPU has another, it is made again with that one. Points scaled by 2 between
// builds (side / cell doubles exactly: the depth one more) and back: every build's levels the
// CPU's, the grid's depth first read back (the first build only), one build more a change of
// depth, none when it stays. Then the display's rule evaluated on the GPU (build_from_input
// with a FinestCellRule) gives make_grid's grid from the CPU's rule, bit for bit, and the
// CPU's levels.
TEST(GpuLod, ADepthChangeIsBuiltAgainAndEqualsTheCpus) {
  ASSERT_NE(context(), nullptr);
  auto made = GpuLodBuilder::make();
  ASSERT_TRUE(made.ok()) << made.status().message();
  GpuLodBuilder& gpu = *made.value();
  const PointCloud base = default_scene(0.25, 60000);
  const Bounds b0 = bounds(base);
  LodBuildOptions o;
  o.keep_input = false;
  o.finest_cell = std::max({b0.extent()[0], b0.extent()[1], b0.extent()[2]}) / 100;
  struct Step {
    float scale;
    std::uint64_t builds, misses, reads;  // this build's: builds made, made again for the depth, reads
  };
  // (the first: the grid's depth read, then the plan and the 4 tables; a miss: a plan more)
  const Step steps[] = {{1, 1, 0, 6}, {1, 1, 0, 5}, {2, 2, 1, 6}, {2, 1, 0, 5}, {1, 2, 1, 6}, {1, 1, 0, 5}};
  int depth = 0;  // at scale 1
  for (const Step& step : steps) {
    PointCloud c = base;
    for (std::size_t i = 0; i < c.size(); ++i) {
      c.x[i] *= step.scale;
      c.y[i] *= step.scale;
      c.z[i] *= step.scale;
    }
    const std::string what = "scaled by " + std::to_string(step.scale);
    LodBuilder cpu;
    const Lod& want = cpu.build(c, o);
    const std::uint64_t builds = gpu.builds(), misses = gpu.depth_misses(), reads = gl_buffer_reads();
    ASSERT_TRUE(gpu.build(c, o).ok());
    EXPECT_EQ(gpu.builds() - builds, step.builds) << what;
    EXPECT_EQ(gpu.depth_misses() - misses, step.misses) << what;
    EXPECT_EQ(gl_buffer_reads() - reads, step.reads) << what;
    const Lod got = gpu.read_points();
    if (depth == 0) depth = got.depth;
    EXPECT_EQ(got.depth, depth + (step.scale == 2 ? 1 : 0)) << what;
    const Compared r = compare(want, got);
    std::printf("%s: depth %d, %zu level points, %zu bit-identical\n", what.c_str(), got.depth, r.points, r.identical);
    EXPECT_EQ(r.off, 0u) << what;
    if (ieee_doubles()) {
      EXPECT_EQ(r.identical, r.points) << what;
      EXPECT_EQ(r.ranges_differ, 0u) << what;
    }
  }

  // The display's rule on the GPU, from the points already in its input.
  const Display d = test::small_display(40, 24, 6, 5);
  PointCloud c = base;
  fit_to_display(c, d, FitMode::Auto);
  auto& in = gpu.input(c.size());
  in[0].upload(c.x);
  in[1].upload(c.y);
  in[2].upload(c.z);
  in[3].upload(c.radius);
  in[4].upload(c.color);
  const FinestCellRule rule = finest_cell_rule(d, kLodTolerancePx);
  LodBuildOptions per_frame;
  per_frame.keep_input = false;
  ASSERT_TRUE(gpu.build_from_input(c, per_frame, &rule).ok());
  const Bounds b = bounds(c);
  LodBuildOptions o_cpu = per_frame;
  o_cpu.finest_cell = rule.cell(double(b.max[2]));
  EXPECT_EQ(o_cpu.finest_cell, finest_useful_cell(c, d, kLodTolerancePx));  // (the rule is finest_useful_cell's)
  const lod_detail::Grid g = lod_detail::make_grid(b, o_cpu.finest_cell);
  EXPECT_EQ(gpu.grid_finest_cell(), double(o_cpu.finest_cell));  // (the rule's arithmetic, its float included)
  EXPECT_EQ(gpu.grid_side(), g.side);
  for (int a = 0; a < 3; ++a) EXPECT_EQ(gpu.grid_min()[std::size_t(a)], g.min[a]) << "axis " << a;
  EXPECT_EQ(gpu.shape().depth, g.depth);
  LodBuilder cpu;
  const Compared r = compare(cpu.build(c, o_cpu), gpu.read_points());
  std::printf("display's rule on the GPU: depth %d, %zu level points, %zu bit-identical\n", g.depth, r.points, r.identical);
  EXPECT_EQ(r.off, 0u);
  if (ieee_doubles()) {
    EXPECT_EQ(r.identical, r.points);
  }
}

TEST(GpuLod, DragonEqualsTheCpusPerFrameLevels) {
  const std::string file = std::string(PX_DATA_DIR) + "/dragon_vrip.ply";
  ASSERT_TRUE(std::filesystem::exists(file)) << file << " missing: run tools/fetch-data.sh";
  StatusOr<PointCloud> r = read_ply(file);
  ASSERT_TRUE(r.ok()) << r.status().message();
  PointCloud c = std::move(r).value();
  complete_attributes(c);
  LodBuildOptions o;
  o.keep_input = false;
  expect_gpu_lod_matches(c, o, "dragon");
}

// What the GPU builder leaves to the host is one line saying why, and builds nothing.
TEST(GpuLod, InputItCannotBuildIsOneLineSayingWhy) {
  ASSERT_NE(context(), nullptr);
  auto made = GpuLodBuilder::make();
  ASSERT_TRUE(made.ok()) << made.status().message();
  PointCloud c = default_scene(0.0, 2000);
  PointCloud no_radius = c;
  no_radius.radius.clear();
  PointCloud palette = c;
  palette.categorical_color = true;
  for (const auto& [cloud, says] : {std::pair{&no_radius, "no radii"}, std::pair{&palette, "palette of classes"}}) {
    const Status s = made.value()->build(*cloud);
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.message().find(says), std::string::npos) << s.message();
    EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
  }
}

// The animated default scene's frames through the GL backend with its levels built on the GPU
// (PARALLAX_GL_GPU_LOD=1) against the CPU backend, by MVR and by MDIBR (its references' levels
// and the next frame's hole filling from the last; its plan's background plane and guard band
// reduced on the GPU from the levels' chunk boxes): the same level of detail (its shape, the
// points left on the GPU), every view at SSIM >= 0.999, and on llvmpipe bit for bit.
class GpuLodFrames : public testing::TestWithParam<Method> {};

TEST_P(GpuLodFrames, AnimatedSceneOnTheGlBackendMatchesTheCpu) {
  ASSERT_NE(context(), nullptr);
  Display d = test::small_display(40, 24, 6, 5);
  const RenderSettings s = test::per_frame_lod_settings(GetParam());
  auto backend = test::make_gpu_lod_backend(d, s);
  ASSERT_TRUE(backend.ok()) << backend.status().message();
  const FrameBackend* gl = backend.value().get();
  FrameRenderer cpu(d, s, true), gpu(d, s, true, std::move(backend).value());
  DefaultScene scene;
  for (double t : {0.25, 0.5}) {
    PointCloud c = scene.at(t);
    fit_to_display(c, d, FitMode::Auto);
    const FrameReport& rc = cpu.render(c);
    const LodShape want = shape_of(*rc.lod);
    const std::size_t splatted = rc.points_splatted;
    const FrameReport& rg = gpu.render(c);
    ASSERT_NE(rg.lod, nullptr);
    EXPECT_EQ(rg.lod->levels[0].points.size(), 0u);  // built on the GPU, its points there
    const LodShape got = shape_of(*rg.lod);
    EXPECT_EQ(got.depth, want.depth);
    EXPECT_EQ(got.chunks, want.chunks);
    EXPECT_EQ(got.levels, want.levels);
    EXPECT_EQ(rg.points_splatted, splatted);
    // MDIBR's background plane and guard band from the levels' chunk boxes on the GPU, the host plan's.
    if (warps(s.method))
      test::expect_plan_values_are_the_hosts(*gl, *rg.lod, d, s, {}, "levels on the GPU at " + std::to_string(t));
    const auto [worst, identical, views] = test::compare_views(cpu, gpu, d);
    std::printf("%s, animated scene at %.2f s, levels on the GPU: %zu views, worst SSIM %.6f, %zu bit-identical\n",
                method_name(s.method), t, views, worst, identical);
    EXPECT_GE(worst, 0.999);
    if (ieee_doubles()) {
      EXPECT_EQ(identical, views);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, GpuLodFrames, testing::Values(Method::Mvr, Method::Mdibr));

}  // namespace
}  // namespace px
