// The animated default scene moved on the GPU (gl/gpu_motion.h) against the host's motion
// (FramePlacer's frames: DefaultScene::at, then the stream's placement): the same points, bit
// for bit where the driver's doubles are IEEE's (llvmpipe), else within a float step, counted;
// its frames through the GL backend (PARALLAX_GL_GPU_LOD=1, FramePlacer::move_on_device)
// against the CPU backend's; and a steady frame's upload: the transforms, no point. Runs on
// whatever GL the machine has (llvmpipe here).
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "eval/metrics.h"
#include "gl/context.h"
#include "gl/gl_backend.h"
#include "gl/gpu_lod.h"
#include "gl/gpu_motion.h"
#include "render/frame_renderer.h"
#include "scene/scene.h"
#include "source/frame_source.h"
#include "gl_fixture.h"
#include "support/fixtures.h"

namespace px {
namespace {

using test::context;  // the program's one context (gl_fixture.h)

bool ieee_doubles() { return context()->info().renderer.find("llvmpipe") != std::string::npos; }

// Floats apart from a to b (their order-preserving integers' distance).
std::int64_t float_steps(float a, float b) {
  const auto ordered = [](float v) {
    const std::int32_t i = std::bit_cast<std::int32_t>(v);
    return std::int64_t(i < 0 ? std::int32_t(0x80000000u) - i : i);
  };
  return std::abs(ordered(a) - ordered(b));
}

// The default scene's frames moved by the GPU into the level-of-detail builder's input against
// FramePlacer's on the host, for several frames (a quarter turn of the torus and more).
TEST(GpuMotion, MovedPointsEqualTheHostsFrames) {
  ASSERT_NE(context(), nullptr);
  const Display d = test::small_display(40, 24, 6, 5);
  auto source = open_frame_source("");
  ASSERT_TRUE(source.ok()) << source.status().message();
  FramePlacer host(*source.value(), d, FitMode::Auto);
  auto first = host.frame(0);
  ASSERT_TRUE(first.ok()) << first.status().message();
  const PointCloud placed = *first.value()->cloud;  // the frame the GPU's later frames stand on
  const DefaultScene* scene = source.value()->scene();
  ASSERT_NE(scene, nullptr);
  auto lod = GpuLodBuilder::make();
  ASSERT_TRUE(lod.ok()) << lod.status().message();
  auto motion = GpuSceneMotion::make();
  ASSERT_TRUE(motion.ok()) << motion.status().message();
  const std::size_t n = placed.size();
  std::vector<float> got[3];
  for (auto& g : got) g.resize(n);
  for (const std::size_t f : {1u, 7u, 40u, 333u, 2000u}) {
    auto want = host.frame(f);
    ASSERT_TRUE(want.ok()) << want.status().message();
    const PointCloud& c = *want.value()->cloud;
    const SceneMotion m{scene, source.value()->time_s(f), host.placement()};
    const Status s = motion.value()->move(m, placed, *lod.value());
    ASSERT_TRUE(s.ok()) << s.message();
    const std::array<GlBuffer, 5>& in = lod.value()->input(n);
    for (int a = 0; a < 3; ++a) in[std::size_t(a)].read(got[a].data(), n * 4);
    std::size_t identical = 0, one_step = 0, worse = 0;
    std::int64_t worst = 0;
    for (std::size_t i = 0; i < n; ++i) {
      std::int64_t steps = 0;
      for (int a = 0; a < 3; ++a) steps = std::max(steps, float_steps(got[a][i], (a == 0 ? c.x : a == 1 ? c.y : c.z)[i]));
      worst = std::max(worst, steps);
      identical += steps == 0;
      one_step += steps == 1;
      worse += steps > 1;
    }
    std::printf("frame %zu (t = %.3f s): %zu points, %zu bit-identical, %zu a float step apart, %zu more (at most %lld steps)\n", f,
                m.time, n, identical, one_step, worse, static_cast<long long>(worst));
    // (a non-IEEE double may round a sum once more: a float step at most)
    EXPECT_EQ(worse, 0u) << "frame " << f;
    if (ieee_doubles()) {
      EXPECT_EQ(identical, n) << "frame " << f;
    }
  }
  // The frame's transforms were the only upload after the first frame's parts.
  EXPECT_EQ(motion.value()->frame_bytes(), std::size_t(scene->parts().torus_u) * 16 + 10 * 8);
}

// A placed frame that is not the scene's is one line saying so, nothing moved.
TEST(GpuMotion, PlacedFrameOfAnotherSizeIsOneLine) {
  ASSERT_NE(context(), nullptr);
  const DefaultScene scene(5000);
  PointCloud other = default_scene(0.0, 6000);
  auto lod = GpuLodBuilder::make();
  auto motion = GpuSceneMotion::make();
  ASSERT_TRUE(lod.ok() && motion.ok());
  const Status s = motion.value()->move(SceneMotion{&scene, 0.5, {}}, other, *lod.value());
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("6000 points"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("5000"), std::string::npos) << s.message();
  EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
}

// The animated scene's frames through the GL backend moved on the GPU, their levels built there
// (FramePlacer::move_on_device, PARALLAX_GL_GPU_LOD=1), against the CPU backend's from the
// host's frames, by MVR and MDIBR: every view at SSIM >= 0.999, on llvmpipe bit for bit; the
// host moves nothing (no "scene", "fit" or "motion" stage after the first frame); MDIBR's
// plan's point-dependent values are reduced on the GPU (the host plan's); and a steady frame
// writes no point into GPU buffers, only its transforms and the frame's small tables (no warp
// table: gl_table_bytes_uploaded).
class GpuMotionFrames : public testing::TestWithParam<Method> {};

TEST_P(GpuMotionFrames, AnimatedSceneMovedOnTheGpuMatchesTheCpu) {
  ASSERT_NE(context(), nullptr);
  Display d = test::small_display(40, 24, 6, 5);
  const RenderSettings s = test::per_frame_lod_settings(GetParam());
  auto backend = test::make_gpu_lod_backend(d, s);
  ASSERT_TRUE(backend.ok()) << backend.status().message();
  const FrameBackend* gl = backend.value().get();
  FrameRenderer cpu(d, s, true), gpu(d, s, true, std::move(backend).value());
  ASSERT_TRUE(gpu.moves_scene_on_device());
  auto cpu_source = open_frame_source(""), gpu_source = open_frame_source("");
  ASSERT_TRUE(cpu_source.ok() && gpu_source.ok());
  FramePlacer cpu_frames(*cpu_source.value(), d, FitMode::Auto), gpu_frames(*gpu_source.value(), d, FitMode::Auto);
  gpu_frames.move_on_device(true);
  const std::size_t n = kDefaultScenePoints;
  for (const std::size_t f : {0u, 8u, 9u, 21u}) {
    auto want = cpu_frames.frame(f);
    auto got = gpu_frames.frame(f);
    ASSERT_TRUE(want.ok() && got.ok());
    const PlacedFrame& g = *got.value();
    EXPECT_EQ(g.motion.has_value(), f != 0) << "frame " << f;  // (the first is the host's: it places the stream)
    const FrameReport& rc = cpu.render(*want.value()->cloud, true, &want.value()->stages);
    const LodShape want_shape = shape_of(*rc.lod);
    const std::size_t splatted = rc.points_splatted;
    const std::uint64_t points_before = gl_point_bytes_uploaded(*gl), written_before = gl_bytes_written();
    const std::uint64_t motion_before = gl_motion_bytes_uploaded(*gl), tables_before = gl_table_bytes_uploaded(*gl);
    const FrameReport& rg = gpu.render(*g.cloud, g.changed, &g.stages, {}, g.motion ? &*g.motion : nullptr);
    const std::uint64_t points = gl_point_bytes_uploaded(*gl) - points_before, written = gl_bytes_written() - written_before;
    const std::uint64_t moved = gl_motion_bytes_uploaded(*gl) - motion_before;
    const std::uint64_t tables = gl_table_bytes_uploaded(*gl) - tables_before;
    ASSERT_NE(rg.lod, nullptr);
    EXPECT_EQ(rg.lod->levels[0].points.size(), 0u);  // built on the GPU, its points there
    const LodShape got_shape = shape_of(*rg.lod);
    EXPECT_EQ(got_shape.depth, want_shape.depth);
    EXPECT_EQ(got_shape.chunks, want_shape.chunks);
    EXPECT_EQ(got_shape.levels, want_shape.levels);
    EXPECT_EQ(rg.points_splatted, splatted);
    EXPECT_EQ(rg.points, n);
    if (warps(s.method))  // the plan's background plane and guard band from the levels' chunk boxes on the GPU
      test::expect_plan_values_are_the_hosts(*gl, *rg.lod, d, s, {}, "moved on the GPU, frame " + std::to_string(f));
    bool host_moved = false;
    for (const auto& [name, ms] : rg.stages.stages()) host_moved |= name == "scene" || name == "fit" || name == "motion";
    EXPECT_EQ(host_moved, f == 0) << "frame " << f;
    const auto [worst, identical, views] = test::compare_views(cpu, gpu, d);
    std::printf("%s, frame %zu: %zu views, worst SSIM %.6f, %zu bit-identical; written into GPU buffers %llu bytes "
                "(points %llu, the motion's %llu)\n",
                method_name(s.method), f, views, worst, identical, static_cast<unsigned long long>(written),
                static_cast<unsigned long long>(points), static_cast<unsigned long long>(moved));
    EXPECT_GE(worst, 0.999);
    if (ieee_doubles()) {
      EXPECT_EQ(identical, views);
    }
    if (f >= 9) {  // a steady frame: no point written, the transforms and the frame's tables only
      EXPECT_EQ(points, 0u) << "frame " << f;
      EXPECT_EQ(moved, std::uint64_t(600 * 16 + 10 * 8)) << "frame " << f;  // the torus's 600 ring samples' (cos, sin)
      EXPECT_LT(written, std::uint64_t(64) << 10) << "frame " << f;  // (a frame's points: 20 MB)
      EXPECT_EQ(tables, 0u) << "frame " << f;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, GpuMotionFrames, testing::Values(Method::Mvr, Method::Mdibr));

// The dragon turning (bench's --turn 0.2: FramePlacer's turn, a rigid motion of a still cloud)
// turned on the GPU (FramePlacer::move_on_device, PARALLAX_GL_GPU_LOD=1: scene_motion.comp's
// TURN) and its levels built there, against the CPU backend's frames turned on the host: every
// view bit for bit on llvmpipe (SSIM >= 0.999 elsewhere); no frame turned on the host (no
// "motion" stage); the cloud's points written once (the first frame's 20 bytes a point), after
// that no point a frame.
TEST(GpuMotionTurn, TheDragonTurnedOnTheGpuMatchesTheHostsTurn) {
  ASSERT_NE(context(), nullptr);
  const std::string file = std::string(PX_DATA_DIR) + "/dragon_vrip.ply";
  ASSERT_TRUE(std::filesystem::exists(file)) << file << " missing: run tools/fetch-data.sh";
  Display d = test::small_display(40, 24, 6, 5);
  const RenderSettings s = test::per_frame_lod_settings(Method::Mvr);
  auto backend = test::make_gpu_lod_backend(d, s);
  ASSERT_TRUE(backend.ok()) << backend.status().message();
  const FrameBackend* gl = backend.value().get();
  FrameRenderer cpu(d, s, true), gpu(d, s, true, std::move(backend).value());
  ASSERT_TRUE(gpu.moves_scene_on_device());
  auto cpu_source = open_frame_source(file), gpu_source = open_frame_source(file);
  ASSERT_TRUE(cpu_source.ok() && gpu_source.ok());
  FramePlacer cpu_frames(*cpu_source.value(), d, FitMode::Auto, 0.2), gpu_frames(*gpu_source.value(), d, FitMode::Auto, 0.2);
  gpu_frames.move_on_device(true);
  std::size_t n = 0;
  for (const std::size_t f : {0u, 1u, 30u, 31u}) {
    auto want = cpu_frames.frame(f);
    auto got = gpu_frames.frame(f);
    ASSERT_TRUE(want.ok() && got.ok());
    const PlacedFrame& g = *got.value();
    ASSERT_TRUE(g.motion.has_value()) << "frame " << f;
    EXPECT_EQ(g.motion->scene, nullptr);
    n = g.cloud->size();
    const FrameReport& rc = cpu.render(*want.value()->cloud, true, &want.value()->stages);
    const std::size_t splatted = rc.points_splatted;
    const std::uint64_t points_before = gl_point_bytes_uploaded(*gl), motion_before = gl_motion_bytes_uploaded(*gl);
    const FrameReport& rg = gpu.render(*g.cloud, g.changed, &g.stages, {}, &*g.motion);
    const std::uint64_t points = gl_point_bytes_uploaded(*gl) - points_before, moved = gl_motion_bytes_uploaded(*gl) - motion_before;
    ASSERT_NE(rg.lod, nullptr);
    EXPECT_EQ(rg.lod->levels[0].points.size(), 0u);  // built on the GPU from the turned points there
    EXPECT_EQ(rg.points_splatted, splatted) << "frame " << f;
    bool host_turned = false;
    for (const auto& [name, ms] : rg.stages.stages()) host_turned |= name == "motion";
    EXPECT_FALSE(host_turned) << "frame " << f;
    const auto [worst, identical, views] = test::compare_views(cpu, gpu, d);
    std::printf("dragon turned %.1f degrees on the GPU: %zu views, worst SSIM %.6f, %zu bit-identical; points written %llu, "
                "the motion's %llu bytes\n",
                0.2 * double(f), views, worst, identical, static_cast<unsigned long long>(points),
                static_cast<unsigned long long>(moved));
    EXPECT_GE(worst, 0.999);
    if (ieee_doubles()) {
      EXPECT_EQ(identical, views) << "frame " << f;
    }
    EXPECT_EQ(points, 0u) << "frame " << f;  // (the host's turn: 20 bytes a point through the GPU builder's input)
    EXPECT_EQ(moved, f == 0 ? 20 * n + 8 : 8u) << "frame " << f;  // the points once, then the angle's cosine and sine
  }
}

}  // namespace
}  // namespace px
