// Each view's level and chunks chosen on the GPU (PARALLAX_GL_GPU_SELECT=1 with
// PARALLAX_GL_GPU_LOD=1: shaders/lod_select.comp, docs/gpu.md) against the host's choice
// (LodViewPoints::select_ranges) over the same levels: the same level and ranges for every
// camera (MVR's views, MDIBR's four references, PRR's one), frame after frame, of the animated
// default scene and of a generated cloud the size of the dragon turned a little each frame (and
// under a camera pose); the frames against the CPU backend's, bit for bit on llvmpipe; no
// read-back of counts or tables in a frame; and the points splatted, read back only when asked
// for, the host choice's.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "eval/metrics.h"
#include "gl/gl_backend.h"
#include "gl/gpu_lod.h"
#include "gl/resources.h"
#include "lod/lod_view.h"
#include "render/frame_renderer.h"
#include "scene/scene.h"
#include "gl_fixture.h"
#include "support/fixtures.h"

namespace px {
namespace {

using test::context;

bool ieee() { return context()->info().renderer.find("llvmpipe") != std::string::npos; }

// A cloud of the dragon's size (437,645 points): a bumpy shell with radii and colours, turned
// by `deg` about the vertical axis.
PointCloud turned_shell(double deg) {
  PointCloud c;
  const std::size_t n = 437645;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double a = deg * M_PI / 180.0, ca = std::cos(a), sa = std::sin(a);
  for (std::size_t i = 0; i < n; ++i) {
    const double th = 2.0 * M_PI * u(rng), z = 2.0 * u(rng) - 1.0, r = std::sqrt(1.0 - z * z);
    const double bump = 1.0 + 0.15 * std::sin(5.0 * th) * std::cos(4.0 * z);
    const double x = 0.08 * bump * r * std::cos(th), y = 0.05 * bump * z, zz = 0.06 * bump * r * std::sin(th);
    c.x.push_back(float(ca * x + sa * zz));
    c.y.push_back(float(y));
    c.z.push_back(float(-sa * x + ca * zz));
    c.radius.push_back(float(0.0006 * (0.5 + u(rng))));
    c.color.push_back(pack_rgba(std::uint8_t(40 + 200 * u(rng)), std::uint8_t(255 * (0.5 + 0.5 * z)), std::uint8_t(128)));
  }
  return c;
}

struct Check {
  std::size_t cameras = 0, compared = 0, levels_differ = 0, ranges_differ = 0;
  std::size_t ranges = 0, culled = 0, coarser = 0;  // the host's: ranges, cameras some chunk of which is culled, above level 0
};

// The GPU's choice for the last frame against select_ranges over want (the CPU's levels of
// the same points: the GPU builder's bit for bit on llvmpipe, tests/gl/gpu_lod_test.cpp).
Check compare_selection(const FrameBackend& backend, const Lod& want, const Display& d, int supersample,
                        const LodSelection& selection, const PointPose& pose) {
  Check r;
  const GlGpuSelection got = gl_gpu_selection(backend);
  EXPECT_FALSE(got.cameras.empty()) << "the frame's selection was not made on the GPU";
  const LodViewPoints host(want, d, supersample, selection, pose);
  for (std::size_t i = 0; i < got.cameras.size(); ++i) {
    const GlGpuSelection::Camera& c = got.cameras[i];
    ViewSelection sel;
    host.select_ranges(c.sx, c.sy, got.margin, sel);
    ++r.cameras;
    r.levels_differ += sel.level != c.level || sel.points() != c.points;
    if (i < got.batch_first || i >= got.batch_first + got.batch_size) continue;
    ++r.compared;
    std::vector<std::pair<std::size_t, std::size_t>> ranges;
    for (const auto& [b, e] : sel.ranges)
      if (e > b) ranges.emplace_back(b, e);
    r.ranges_differ += ranges != c.ranges;
    r.ranges += ranges.size();
    r.culled += sel.points() < want.levels[std::size_t(sel.level)].size() || sel.points() == 0;
    r.coarser += sel.level > 0;
  }
  return r;
}

struct Case {
  Method method;
  WarpQuality quality;
  std::size_t budget;  // LodSelection::budget: coarser levels while a view's points exceed it
};

class GpuSelectFrames : public testing::TestWithParam<Case> {};

// Frames of the animated default scene and of the turned shell (the last under a camera pose
// too) on the GL backend choosing on the GPU against the CPU backend: the same choice as the
// host's, camera for camera, and the same views.
TEST_P(GpuSelectFrames, ChoiceAndViewsEqualTheHostsAndTheCpus) {
  ASSERT_NE(context(), nullptr);
  const Display d = test::small_display(40, 24, 6, 5);
  RenderSettings s = test::per_frame_lod_settings(GetParam().method);
  s.quality = GetParam().quality;
  s.lod.view.budget = GetParam().budget;
  auto backend = test::make_gpu_lod_backend(d, s, true);
  ASSERT_TRUE(backend.ok()) << backend.status().message();
  const FrameBackend& gl = *backend.value();
  FrameRenderer cpu(d, s, true), gpu(d, s, true, std::move(backend).value());
  DefaultScene scene;
  PointPose turned;
  const double a = 0.3;
  turned.r = {std::cos(a), 0.0, std::sin(a), 0.0, 1.0, 0.0, -std::sin(a), 0.0, std::cos(a)};
  struct Frame {
    const char* what;
    PointCloud cloud;
    PointPose pose;
    float zoom;  // x and y scaled by it after the fit: beyond the views, chunks culled
  };
  std::vector<Frame> frames;
  for (double t : {0.25, 0.5}) frames.push_back({"default scene", scene.at(t), {}, 1.0f});
  frames.push_back({"default scene x 3", scene.at(0.75), {}, 3.0f});
  for (double deg : {0.0, 0.2}) frames.push_back({"turned shell", turned_shell(deg), {}, 1.0f});
  frames.push_back({"turned shell x 2.5", turned_shell(7.0), {}, 2.5f});
  frames.push_back({"turned shell x 2.5 under a pose", turned_shell(14.0), turned, 2.5f});
  for (Frame& f : frames) {
    fit_to_display(f.cloud, d, FitMode::Auto);
    for (std::size_t i = 0; i < f.cloud.size(); ++i) {
      f.cloud.x[i] *= f.zoom;
      f.cloud.y[i] *= f.zoom;
    }
    const FrameReport& rc = cpu.render(f.cloud, true, nullptr, f.pose);
    const FrameReport& rg = gpu.render(f.cloud, true, nullptr, f.pose);
    ASSERT_NE(rc.lod, nullptr);
    ASSERT_NE(rg.lod, nullptr);
    EXPECT_TRUE(rg.lod->levels[0].chunk_max_radius.empty()) << "the chunk tables were read back";
    const Check c = compare_selection(gl, *rc.lod, d, s.supersample, s.lod.view, f.pose);
    const auto [worst, identical, views] = test::compare_views(cpu, gpu, d);
    std::printf("%s %s, budget %zu, %s: %zu cameras (%zu with ranges compared: %zu ranges, %zu culled, %zu above level 0), "
                "%zu levels and %zu ranges differ from the host's; %zu views, worst SSIM %.6f, %zu bit-identical\n",
                method_name(s.method), quality_name(s.quality), s.lod.view.budget, f.what, c.cameras, c.compared, c.ranges, c.culled, c.coarser,
                c.levels_differ, c.ranges_differ, views, worst, identical);
    EXPECT_GT(c.compared, 0u);
    if (f.zoom > 1.0f) {
      EXPECT_GT(c.culled, 0u) << f.what;  // (the case is the culling's)
    }
    if (s.lod.view.budget > 0) {
      EXPECT_GT(c.coarser, 0u) << f.what;  // (the case is the budget's)
    }
    EXPECT_GE(worst, 0.999) << f.what;
    if (ieee()) {
      EXPECT_EQ(c.levels_differ, 0u) << f.what;
      EXPECT_EQ(c.ranges_differ, 0u) << f.what;
      EXPECT_EQ(identical, views) << f.what;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, GpuSelectFrames,
                         testing::Values(Case{Method::Mvr, WarpQuality::High, 0}, Case{Method::Mvr, WarpQuality::High, 40000},
                                         Case{Method::Mdibr, WarpQuality::High, 0}, Case{Method::Mdibr, WarpQuality::Fast, 0},
                                         Case{Method::Prr, WarpQuality::High, 0}),
                         [](const testing::TestParamInfo<Case>& i) {
                           return std::string(method_name(i.param.method)) + "_" + quality_name(i.param.quality) +
                                  (i.param.budget ? "_budget" : "");
                         });

// A frame of MVR choosing on the GPU reads back what the builder needs on the host and nothing
// else: the plan (the levels' counts, with the grid's depth and side and the depth range
// under the frame's pose after them: the grid and the chunks' bounds stay on the GPU), where
// the host's choice reads the chunks' bounds and the kept levels' chunk tables (4 more). The
// first frame reads the grid's depth too (its builder has no last depth to assume) and, where
// the GPU chooses, the depth range. No count of the choice or the splat comes back.
TEST(GpuSelect, AFrameReadsBackNoCountOrTable) {
  ASSERT_NE(context(), nullptr);
  const Display d = test::small_display(40, 24, 6, 5);
  const RenderSettings s = test::per_frame_lod_settings(Method::Mvr);
  DefaultScene scene;
  for (const bool select : {false, true}) {
    auto backend = test::make_gpu_lod_backend(d, s, select);
    ASSERT_TRUE(backend.ok()) << backend.status().message();
    const FrameBackend& gl = *backend.value();
    FrameRenderer gpu(d, s, false, std::move(backend).value());
    std::uint64_t reads = 0, first = 0;
    for (double t : {0.25, 0.5, 0.75}) {
      PointCloud c = scene.at(t);
      fit_to_display(c, d, FitMode::Auto);
      const std::uint64_t before = gl_buffer_reads();
      gpu.render(c);
      reads = gl_buffer_reads() - before;
      if (t == 0.25) first = reads;
    }
    std::printf("MVR frame, the choice on the %s: %llu read-backs (the first frame %llu)\n", select ? "GPU" : "host",
                (unsigned long long)reads, (unsigned long long)first);
    EXPECT_EQ(reads, select ? 1u : 5u);
    // (the grid's depth, its builder having no last depth to assume; and where the GPU
    // chooses, the depth range under a pose not asked for before, read when asked: 8 bytes)
    EXPECT_EQ(first, reads + (select ? 2u : 1u));
    EXPECT_EQ(gl_read_backs(gl).calls, 0u);
  }
}

// The depth range of a level of detail whose chunks' bounds stay on the GPU (the GPU's choice:
// Lod::device_depth_range, reduced there) is the host's over the CPU builder's chunk bounds
// (LodViewPoints, which sizes the frame: the guard band, the choice's margin, PRR's grid), bit
// for bit on llvmpipe, with no pose and under one; asked again under the same pose after the
// next build it was read with the plan (1 read a build), under another pose it is read back
// once (8 bytes).
TEST(GpuSelect, DepthRangeOnTheGpuIsTheHostsAndReadWithThePlan) {
  ASSERT_NE(context(), nullptr);
  const Display d = test::small_display(40, 24, 6, 5);
  const PointCloud c = turned_shell(10.0);
  LodBuildOptions o;
  o.keep_input = false;
  o.finest_cell = finest_useful_cell(c, d, kLodTolerancePx);
  const Lod cpu = build_lod(c, o);
  auto made = GpuLodBuilder::make();
  ASSERT_TRUE(made.ok()) << made.status().message();
  GpuLodBuilder& gpu = *made.value();
  gpu.set_tables_on_host(false);
  PointPose turned;
  const double a = 0.2, ca = std::cos(a), sa = std::sin(a);
  turned.r = {ca, 0, sa, 0, 1, 0, -sa, 0, ca};
  turned.t = {0.01, -0.005, 0.02};
  const LodSelection view;
  for (const PointPose& pose : {PointPose{}, turned}) {
    const std::string what = pose.identity() ? "no pose" : "turned";
    const auto want = LodViewPoints(cpu, d, 1, view, pose).depth_range();
    for (int build = 0; build < 2; ++build) {
      ASSERT_TRUE(gpu.build(c, o).ok());
      const Lod& shape = gpu.shape();
      EXPECT_TRUE(shape.chunk_bounds.empty()) << what;
      EXPECT_EQ(shape.device_chunks, cpu.chunk_count()) << what;
      EXPECT_EQ(shape_of(shape).chunks, cpu.chunk_count()) << what;
      const std::uint64_t before = gl_buffer_reads();
      const LodViewPoints points(shape, d, 1, view, pose);
      EXPECT_FALSE(points.has_tables()) << what;
      const auto got = points.depth_range();
      // (the first build: a pose not asked for before, read now; the second: read with its plan)
      EXPECT_EQ(gl_buffer_reads() - before, build == 0 ? 1u : 0u) << what << ", build " << build;
      std::printf("%s, build %d: depth range %.9g .. %.9g on the GPU, %.9g .. %.9g on the host\n", what.c_str(), build,
                  double(got.first), double(got.second), double(want.first), double(want.second));
      if (ieee()) {
        EXPECT_EQ(std::bit_cast<std::uint32_t>(got.first), std::bit_cast<std::uint32_t>(want.first)) << what;
        EXPECT_EQ(std::bit_cast<std::uint32_t>(got.second), std::bit_cast<std::uint32_t>(want.second)) << what;
      } else {
        EXPECT_NEAR(got.first, want.first, 4e-7 * std::fabs(want.first) + 1e-12) << what;
        EXPECT_NEAR(got.second, want.second, 4e-7 * std::fabs(want.second) + 1e-12) << what;
      }
    }
  }
}

// The points splatted where the GPU chooses: summed there over the cameras and left there, so
// a frame reads nothing back until its report's points_splatted is asked for, then 8 bytes,
// once. By MVR (30 views) and MDIBR (4 references), on 3 frames of the animated default scene:
// the GPU's own choice summed here (exact on any GPU) and, on llvmpipe, the host's choice's
// count for the same frame, the GL backend's (the same levels, chosen on the host) and the
// CPU's.
TEST(GpuSelect, PointsSplattedAreReadBackOnlyWhenAskedForAndAreTheHostChoicesCount) {
  ASSERT_NE(context(), nullptr);
  const Display d = test::small_display(40, 24, 6, 5);
  DefaultScene scene;
  for (const Method m : {Method::Mvr, Method::Mdibr}) {
    const RenderSettings s = test::per_frame_lod_settings(m);
    auto on_gpu = test::make_gpu_lod_backend(d, s, true), on_host = test::make_gpu_lod_backend(d, s, false);
    ASSERT_TRUE(on_gpu.ok()) << on_gpu.status().message();
    ASSERT_TRUE(on_host.ok()) << on_host.status().message();
    const FrameBackend& gl = *on_gpu.value();
    FrameRenderer cpu(d, s), host(d, s, false, std::move(on_host).value()), gpu(d, s, false, std::move(on_gpu).value());
    for (double t : {0.25, 0.5, 0.75}) {
      PointCloud c = scene.at(t);
      fit_to_display(c, d, FitMode::Auto);
      const std::size_t want = cpu.render(c).points_splatted, host_choice = host.render(c).points_splatted;
      const GlReadBacks before = gl_read_backs(gl);
      const FrameReport& r = gpu.render(c);
      const GlReadBacks rendered = gl_read_backs(gl);
      EXPECT_EQ(rendered, before) << method_name(m) << " " << t << ": the frame read something back unasked";
      ASSERT_TRUE(r.points_splatted.has_value());
      EXPECT_EQ(gl_read_backs(gl), rendered) << method_name(m) << " " << t << ": has_value() read the count";
      std::size_t chosen = 0;  // (gl_gpu_selection's reads are not counted)
      for (const GlGpuSelection::Camera& cam : gl_gpu_selection(gl).cameras) chosen += cam.points;
      const std::size_t got = r.points_splatted;
      const GlReadBacks asked = gl_read_backs(gl);
      EXPECT_EQ(asked, (GlReadBacks{rendered.calls + 1, rendered.bytes + 8})) << method_name(m) << " " << t;
      EXPECT_EQ(r.points_splatted.value(), got);
      EXPECT_EQ(gl_read_backs(gl), asked) << method_name(m) << " " << t << ": the count was read twice";
      std::printf(
          "%s, default scene at %.2f: %zu points splatted, chosen on the GPU (%zu summed here), %zu by the host's "
          "choice (GL), %zu (CPU)\n",
          method_name(m), t, got, chosen, host_choice, want);
      EXPECT_GT(got, 0u);
      EXPECT_EQ(got, chosen) << method_name(m) << " " << t;
      if (ieee()) {
        EXPECT_EQ(got, host_choice) << method_name(m) << " " << t;
        EXPECT_EQ(got, want) << method_name(m) << " " << t;
      } else {  // (a GPU's arithmetic may choose a chunk or a level apart)
        EXPECT_NEAR(double(got), double(host_choice), 0.02 * double(host_choice)) << method_name(m) << " " << t;
      }
    }
  }
}

}  // namespace
}  // namespace px
