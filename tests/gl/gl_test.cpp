// The GL backend against the CPU reference (docs/gpu.md). Runs on whatever GL the machine
// has (Mesa llvmpipe here and in CI): a test that cannot get a context fails, it does not
// skip. Integer stages must equal the CPU's exactly; the splat every view at SSIM >= 0.999.
#include <gtest/gtest.h>

#include <link.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "eval/metrics.h"
#include "gl/context.h"
#include "gl/gl_backend.h"
#include "gl/program.h"
#include "gl/resources.h"
#include "gl/shaders.h"
#include "interleave/interleave.h"
#include "io/ply.h"
#include "lod/lod_view.h"
#include "render/frame_points.h"
#include "render/frame_renderer.h"
#include "render/prr.h"
#include "scene/scene.h"
#include "gl_fixture.h"
#include "support/fixtures.h"

namespace px {
namespace {

using test::context;  // the program's one context (gl_fixture.h)

TEST(GlContext, Headless45WithItsRendererAndAtomics) {
  const auto ctx = context();
  ASSERT_NE(ctx, nullptr);
  const GlInfo& i = ctx->info();
  EXPECT_GE(i.major * 10 + i.minor, 45);
  EXPECT_FALSE(i.renderer.empty());
  EXPECT_TRUE(i.platform == "device" || i.platform == "surfaceless") << i.platform;
  std::printf("GL: %s\n", ctx->describe().c_str());
}

TEST(GlContext, BelowFourFiveIsOneLineSayingSo) {
  // Mesa caps the version it gives at MESA_GL_VERSION_OVERRIDE, read per context: a driver
  // with only 3.3. In a child process, so the one context of this program is not disturbed;
  // re-executed rather than forked (llvmpipe's threads would not survive a fork).
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        setenv("MESA_GL_VERSION_OVERRIDE", "3.3", 1);
        const auto c = GlContext::create();
        if (c.ok()) std::exit(0);
        std::fprintf(stderr, "%s\n", c.status().message().c_str());
        std::exit(3);
      },
      testing::ExitedWithCode(3), "GL backend: .*OpenGL 4.5 .*needed");
}

// PARALLAX_GL_INT64_FORCE=1 takes the 64-bit splat whatever the driver lists: where it has
// neither extension (llvmpipe) its shaders fail in one line naming the shader and the variant,
// which is what gpu-bench.sh falls back from; where it has them, the backend is made.
TEST(GlContext, ForcedInt64PathCompilesOrSaysWhichShader) {
  const auto ctx = context();
  ASSERT_NE(ctx, nullptr);
  const bool has_int64 = ctx->info().atomic_int64;
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        setenv("PARALLAX_GL_INT64_FORCE", "1", 1);
        const auto c = GlContext::create();
        if (!c.ok() || !c.value()->info().atomic_int64) std::exit(4);
        const auto b = make_gl_backend(c.value(), test::small_display(8, 6, 2, 2), 2);
        if (b.ok()) std::exit(has_int64 ? 3 : 5);
        std::fprintf(stderr, "%s\n", b.status().message().c_str());
        std::exit(has_int64 ? 5 : 3);
      },
      testing::ExitedWithCode(3),
      has_int64 ? "" : "^GL backend: shader does not compile \\(with GL_ARB_gpu_shader_int64, GL_NV_shader_atomic_int64, KEY64\\): "
                       "shaders/splat.comp:[0-9]+:[0-9]+: .*GL_NV_shader_atomic_int64[^\n]*\n$");
}

TEST(GlContext, UnknownPlatformIsNamed) {
  setenv("PARALLAX_GL_PLATFORM", "wayland", 1);
  const auto c = GlContext::create();
  unsetenv("PARALLAX_GL_PLATFORM");
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.status().message(), "PARALLAX_GL_PLATFORM=wayland: expected device or surfaceless");
}

// The DRI drivers (Mesa's *_dri.so) that loaded stay loaded once their context is gone:
// eglTerminate would unload them, and with them the only pointer to what Mesa keeps for the
// process's life (its CPU topology on AMD Zen processors), which LeakSanitizer then reports as
// a leak from an unnamed module (context.cpp, keep_dri_drivers_loaded). Checked on every
// machine, Zen or not, in a child process with a context of its own.
TEST(GlContext, MesasDriverStaysLoadedAfterItsContextIsGone) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        const auto drivers = [] {
          std::vector<std::string> names;
          dl_iterate_phdr(
              [](dl_phdr_info* info, std::size_t, void* out) {
                const std::string name = info->dlpi_name ? info->dlpi_name : "";
                if (name.ends_with("_dri.so")) static_cast<std::vector<std::string>*>(out)->push_back(name);
                return 0;
              },
              &names);
          return names;
        };
        std::vector<std::string> loaded;
        bool llvmpipe = false;
        {
          auto c = GlContext::create();
          if (!c.ok()) std::exit(4);
          llvmpipe = c.value()->info().renderer.starts_with("llvmpipe");
          loaded = drivers();
        }
        const std::vector<std::string> after = drivers();
        std::fprintf(stderr, "drivers: %zu loaded, %zu after the context\n", loaded.size(), after.size());
        // llvmpipe comes in swrast_dri.so; NVIDIA's EGL loads no DRI driver, nothing to keep.
        if (llvmpipe && loaded.empty()) std::exit(6);
        std::exit(after == loaded ? 3 : 5);
      },
      testing::ExitedWithCode(3), "drivers: [0-9]+ loaded, [0-9]+ after the context");
}

TEST(GlProgram, CompileErrorNamesTheShaderFileAndLine) {
  ASSERT_NE(context(), nullptr);
  // Line 5 of the file uses an undeclared name; three lines are inserted after #version.
  const std::string src = "#version 450\nlayout(local_size_x = 1) in;\n\nvoid main() {\n  float x = no_such_thing;\n}\n";
  const auto p = compile_compute("broken.comp", src, {"A", "B", "C"});
  ASSERT_FALSE(p.ok());
  const std::string& m = p.status().message();
  EXPECT_NE(m.find("shaders/broken.comp:5:"), std::string::npos) << m;
  EXPECT_NE(m.find("no_such_thing"), std::string::npos) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  EXPECT_TRUE(compile_compute("ok.comp", "#version 450\nlayout(local_size_x = 1) in;\nvoid main() {}\n", {"A"}).ok());
}

TEST(GlProgram, DeclaredUniformsAreNamedWhateverTheirLayoutOrSize) {
  const std::string src =
      "#version 450\n// uniform float in_a_comment;\n/* uniform int nor_here; */\n"
      "layout(location = 3) uniform uint u_a;\nuniform double u_r[9], u_t[3] = double[3](0, 1, 2), u_s;\n"
      "#ifdef OFF\nuniform vec2 u_off;\n#endif\nlayout(std140, binding = 0) uniform Block { float member; };\n"
      "float uniformity; shared float not_uniform;\nvoid main() {}\n";
  EXPECT_EQ(declared_uniforms(src), (std::vector<std::string>{"u_a", "u_r", "u_t", "u_s", "u_off"}));
}

// A uniform the driver's compiler dropped (here: declared, never read; NVIDIA's compiler drops
// more than Mesa's) is set to nothing; one the source never declares is a bug and aborts.
TEST(GlProgram, ADroppedUniformIsSetToNothingAndAnUndeclaredOneAborts) {
  ASSERT_NE(context(), nullptr);
  const std::string src =
      "#version 450\nlayout(local_size_x = 1) in;\nlayout(std430, binding = 0) buffer B { uint v[]; };\n"
      "uniform uint u_used;\nuniform uint u_unused;\nuniform double u_pair[2];\n"
      "void main() { v[0] = u_used; }\n";
  auto p = compile_compute("uniforms.comp", src);
  ASSERT_TRUE(p.ok()) << p.status().message();
  GlProgram program = std::move(p).value();  // (the declared names move with it)
  EXPECT_GE(program.uniform("u_used"), 0);
  EXPECT_EQ(program.uniform("u_unused"), -1);
  program.set("u_unused", 7u);
  program.set("u_pair", std::span<const double>(std::vector<double>{1, 2}));
  program.set("u_used", 3u);
  EXPECT_DEATH(program.set("u_typo", 1u), "u_typo");
}

TEST(GlProgram, DriverLogLinesMapToTheFile) {
  // Mesa's and NVIDIA's formats; two inserted lines taken off (line 1 is #version itself).
  EXPECT_EQ(map_shader_log("s.comp", "0:12(5): error: `x' undeclared\n", 2), "shaders/s.comp:10:5: error: `x' undeclared");
  EXPECT_EQ(map_shader_log("s.comp", "0(7) : error C1008: undefined variable \"x\"\n", 2),
            "shaders/s.comp:5: error C1008: undefined variable \"x\"");
  EXPECT_EQ(map_shader_log("s.comp", "0:1(10): error: bad version\n", 2), "shaders/s.comp:1:10: error: bad version");
}

// The variants every driver with OpenGL 4.5 compiles: all but the 64-bit splat's (below).
// tests/gl/glslang_test.sh (ctest gl.shaders_validate_offline) checks all 24 offline.
TEST(GlProgram, EveryBuiltInShaderCompilesInEvery32BitVariant) {
  const auto ctx = context();
  ASSERT_NE(ctx, nullptr);
  for (const char* name : {"splat.comp", "resolve.comp", "interleave.comp", "reference.comp", "warp.comp", "holes.comp", "warp_resolve.comp",
                           "area_downsample.comp", "area_split.comp", "area_warp.comp", "area_resolve.comp", "prepare.comp",
                           "prr_bin.comp", "prr_voxels.comp", "prr_retrace.comp", "prr_clear.comp"})
    ASSERT_NE(compute_shader_source(name), nullptr) << name;
  EXPECT_EQ(compute_shader_source("nothing.comp"), nullptr);
  for (const auto& [name, defines] : std::vector<std::pair<std::string, std::vector<std::string>>>{
           {"splat.comp", {"DEPTH_PASS"}}, {"splat.comp", {"COLOR_PASS"}}, {"resolve.comp", {}}, {"interleave.comp", {}},
           {"reference.comp", {}}, {"warp.comp", {}}, {"holes.comp", {}}, {"holes.comp", {"NO_HOLES"}}, {"warp_resolve.comp", {}},
           {"area_downsample.comp", {}}, {"area_split.comp", {}}, {"area_warp.comp", {}}, {"area_resolve.comp", {}},
           {"prepare.comp", {}}, {"prr_bin.comp", {"DEPTH_PASS"}}, {"prr_bin.comp", {"COLOR_PASS"}}, {"prr_bin.comp", {"AVERAGE"}},
           {"prr_voxels.comp", {}}, {"prr_voxels.comp", {"AVERAGE"}}, {"prr_retrace.comp", {}}, {"prr_clear.comp", {}}}) {
    const auto p = compile_builtin(name, defines);
    EXPECT_TRUE(p.ok()) << name << ": " << p.status().message();
  }
}

// The 64-bit splat's variants (KEY64), on a driver with 64-bit atomics only (llvmpipe has none).
TEST(GlProgram, The64BitVariantsCompileWhereTheDriverHasInt64Atomics) {
  const auto ctx = context();
  ASSERT_NE(ctx, nullptr);
  if (!ctx->info().atomic_int64)
    GTEST_SKIP() << ctx->info().renderer << " has no 64-bit atomics (GL_NV_shader_atomic_int64 + GL_ARB_gpu_shader_int64); "
                 << "gl.shaders_validate_offline checks these variants";
  for (const auto& [name, defines] : std::vector<std::pair<std::string, std::vector<std::string>>>{
           {"splat.comp", {"GL_ARB_gpu_shader_int64", "GL_NV_shader_atomic_int64", "KEY64"}},
           {"resolve.comp", {"GL_ARB_gpu_shader_int64", "KEY64"}},
           {"reference.comp", {"GL_ARB_gpu_shader_int64", "KEY64"}}}) {
    const auto p = compile_builtin(name, defines);
    EXPECT_TRUE(p.ok()) << name << ": " << p.status().message();
  }
}

TEST(GlBackend, ADisplayBeyondTheDriversBuffersIsOneLineSayingSo) {
  ASSERT_NE(context(), nullptr);
  // 3000 x 3000 one-pixel lenses at S = 16: one view's target is 48,000 x 48,000 subsamples
  // (8.6 GiB at 4 bytes), beyond any driver's largest storage block.
  const Display d = test::small_display(3000, 3000, 1, 1);
  const auto b = make_gl_backend(context(), d, 16);
  ASSERT_FALSE(b.ok());
  const std::string& m = b.status().message();
  EXPECT_NE(m.find("GL backend: one view's supersampled target (48000 x 48000 subsamples"), std::string::npos) << m;
  EXPECT_NE(m.find("exceeds the driver's largest storage block"), std::string::npos) << m;
  EXPECT_TRUE(make_gl_backend(context(), d, 1).ok());  // 3000 x 3000 x 4 bytes: 34 MiB
}

// Every view random colours: the interleave is a permutation, so any misplaced pixel shows.
ViewSet random_views(const Display& d, unsigned seed) {
  ViewSet v(d);
  std::mt19937 rng(seed);
  for (Rgba8& c : v.color) c = Rgba8(rng());
  return v;
}

TEST(GlInterleave, EqualsTheCpuExactly) {
  const auto ctx = context();
  ASSERT_NE(ctx, nullptr);
  // Whole lenses, then a panel with a margin under no whole lens (right and below), then the
  // paper display itself (80 x 80 views of 48 x 27).
  Display margin = test::small_display(7, 5, 4, 3);
  margin.panel_px_x += 3;
  margin.panel_px_y += 2;
  for (const Display& d : {test::small_display(6, 4, 3, 3), margin, paper_display()}) {
    const ViewSet v = random_views(d, 7);
    const Rgba8 bg = pack_rgba(9, 8, 7);
    const StatusOr<Image<Rgba8>> gpu = gl_interleave(ctx, d, v, bg);
    ASSERT_TRUE(gpu.ok()) << gpu.status().message();
    const Image<Rgba8> cpu = interleave(d, v, bg);
    ASSERT_EQ(gpu.value().width, cpu.width);
    ASSERT_EQ(gpu.value().height, cpu.height);
    std::size_t differ = 0;
    for (std::size_t i = 0; i < cpu.data.size(); ++i) differ += cpu.data[i] != gpu.value().data[i];
    EXPECT_EQ(differ, 0u) << d.panel_px_x << " x " << d.panel_px_y;
  }
}

// The CPU's and the GL backend's frames of one stream: every view's SSIM, the worst, the
// views that are bit-identical, and the EIAs interleaved from them.
struct Comparison {
  double worst = 1.0;
  std::size_t identical = 0, views = 0;
  bool eia_equal_where_views_are = true;
  // The warping methods: every frame's hole counts the same on both backends; the holes
  // filled from the previous frame, summed over the frames.
  bool holes_equal = true;
  std::size_t from_previous = 0;
  std::size_t depths_differ = 0;  // view pixels whose depth for the next frame differs
  bool eia_equal = true;          // the GPU's EIA is the CPU's, every frame (asked of PRR's on llvmpipe)
};

// One frame both renderers rendered, compared into out: splatted and holes are the CPU's
// report's (taken before the GPU rendered), rg the GPU's.
void compare_rendered(FrameRenderer& cpu, FrameRenderer& gpu, std::size_t splatted, const std::optional<HoleStats>& holes,
                      const FrameReport& rg, const Display& d, const RenderSettings& s, Comparison& out) {
  EXPECT_EQ(rg.prr ? rg.prr->points : rg.points_splatted, splatted);  // (PRR's counts read from the GPU on demand)
  EXPECT_EQ(rg.points_splatted.value(), splatted) << "the report's own count, PRR's too (read from the GPU on demand)";
  if (s.method == Method::Prr) {
    EXPECT_TRUE(rg.prr && cpu.report().prr && rg.prr->voxels == cpu.report().prr->voxels);
  }
  EXPECT_GT(rg.stages.ms(s.method == Method::Prr ? "prr_retrace" : warps(s.method) ? "warp_vertical" : "splat"), 0.0);
  EXPECT_EQ(rg.holes.has_value(), holes.has_value());
  if (holes && rg.holes) {
    const HoleStats& a = *holes;
    const HoleStats& b = *rg.holes;
    const bool equal = a.holes == b.holes && a.from_previous == b.from_previous && a.from_side == b.from_side &&
                       a.background == b.background && a.copied == b.copied;
    if (!equal)
      std::printf("holes cpu %zu/%zu/%zu/%zu/%zu gl %zu/%zu/%zu/%zu/%zu\n", a.holes, a.from_previous, a.from_side, a.background,
                  a.copied, b.holes, b.from_previous, b.from_side, b.background, b.copied);
    out.holes_equal = out.holes_equal && equal;
    out.from_previous += b.from_previous;
  }
  for (int b = 0; b < d.views_y(); ++b)
    for (int a = 0; a < d.views_x(); ++a) {
      const auto x = cpu.views().view({a, b}), y = gpu.views().view({a, b});
      const double v = ssim(luma(x), luma(y), d.lenses_x(), d.lenses_y());
      out.worst = std::min(out.worst, v);
      out.identical += std::equal(x.begin(), x.end(), y.begin());
      ++out.views;
    }
  if (warps(s.method)) {
    // Every view's depth, which the next frame's hole filling reads.
    const std::span<const float> a = cpu.view_depths(), b = gpu.view_depths();
    EXPECT_EQ(a.size(), b.size());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i)
      differ += std::bit_cast<std::uint32_t>(a[i]) != std::bit_cast<std::uint32_t>(b[i]) && !(std::isnan(a[i]) && std::isnan(b[i]));
    out.depths_differ += differ;
  }
  // The GPU's EIA is the CPU's interleave of the GPU's own views: its interleave and
  // margin exact whatever the splat's last bits.
  const Image<Rgba8> expect = interleave(d, gpu.views(), s.background);
  out.eia_equal_where_views_are = out.eia_equal_where_views_are && expect.data == gpu.eia().data;
  out.eia_equal = out.eia_equal && cpu.eia().data == gpu.eia().data;
}

Comparison compare_frames(const std::vector<PointCloud>& frames, const Display& d, const RenderSettings& s) {
  Comparison out;
  auto backend = make_gl_backend(context(), d, s.supersample, s.method);
  EXPECT_TRUE(backend.ok()) << backend.status().message();
  if (!backend.ok()) return out;
  FrameRenderer cpu(d, s, true), gpu(d, s, true, std::move(backend).value());
  for (const PointCloud& c : frames) {
    const FrameReport& rc = cpu.render(c);
    const std::size_t splatted = rc.points_splatted;
    const std::optional<HoleStats> holes = rc.holes;
    compare_rendered(cpu, gpu, splatted, holes, gpu.render(c), d, s, out);
  }
  return out;
}

// One still cloud seen under each pose in turn (the camera moving; a frame after the first
// does not change the points), on both backends; uploads: the GL backend's bytes of point
// data uploaded by each frame (gl_point_bytes_uploaded).
Comparison compare_posed(const PointCloud& c, const std::vector<PointPose>& poses, const Display& d, const RenderSettings& s,
                         std::vector<std::uint64_t>& uploads) {
  Comparison out;
  auto backend = make_gl_backend(context(), d, s.supersample, s.method);
  EXPECT_TRUE(backend.ok()) << backend.status().message();
  if (!backend.ok()) return out;
  const FrameBackend* gl = backend.value().get();
  FrameRenderer cpu(d, s, true), gpu(d, s, true, std::move(backend).value());
  std::uint64_t before = 0;
  for (std::size_t f = 0; f < poses.size(); ++f) {
    const FrameReport& rc = cpu.render(c, f == 0, nullptr, poses[f]);
    const std::size_t splatted = rc.points_splatted;
    const std::optional<HoleStats> holes = rc.holes;
    compare_rendered(cpu, gpu, splatted, holes, gpu.render(c, f == 0, nullptr, poses[f]), d, s, out);
    uploads.push_back(gl_point_bytes_uploaded(*gl) - before);
    before = gl_point_bytes_uploaded(*gl);
  }
  return out;
}

RenderSettings mvr_settings(bool lod) {
  RenderSettings s;
  s.method = Method::Mvr;
  s.lod.enabled = lod;
  s.background = pack_rgba(10, 20, 30);
  return s;
}

void expect_close(const Comparison& c, const char* what) {
  EXPECT_GE(c.worst, 0.999) << what;
  EXPECT_TRUE(c.eia_equal_where_views_are) << what;
  EXPECT_TRUE(c.holes_equal) << what;
  // llvmpipe's float arithmetic is IEEE single precision without fused multiply-adds where
  // the shader says `precise`, as the CPU's: every view bit for bit. (A GPU's division may
  // differ in the last bit, so elsewhere only the SSIM bound holds.)
  if (context()->info().renderer.rfind("llvmpipe", 0) == 0) {
    EXPECT_EQ(c.identical, c.views) << what;
    EXPECT_EQ(c.depths_differ, 0u) << what;  // (the warping methods': what the next frame fills holes from)
  }
  std::printf("%s: %zu views, worst SSIM %.6f, %zu bit-identical, %zu depths differ\n", what, c.views, c.worst, c.identical,
              c.depths_differ);
}

Display small_paper_like() {
  // 40 x 24 lenses of 6 x 5 pixels: 30 views of 40 x 24 pixels, a margin right and below.
  Display d = test::small_display(40, 24, 6, 5);
  d.panel_px_x += 4;
  d.panel_px_y += 3;
  return d;
}

// Two frames of the animated default scene (a first and a later one of one stream).
std::vector<PointCloud> default_frames(const Display& d, std::size_t points) {
  std::vector<PointCloud> frames;
  for (double t : {0.0, 0.5}) {
    PointCloud c = default_scene(t, points);
    fit_to_display(c, d, FitMode::Auto);
    frames.push_back(std::move(c));
  }
  return frames;
}

// A checker plane behind the ZPP; with_front: and in front of it a smaller plane that hides
// part of it differently in every view.
PointCloud planes(bool with_front) {
  PointCloud c = test::plane(-0.04, 0.04, -0.025, 0.025, -0.03, 120, 80);
  if (with_front) test::append(c, test::plane(-0.015, 0.02, -0.01, 0.012, 0.02, 50, 30, false));
  return c;
}

void load_dragon(const Display& d, PointCloud& out) {
  const std::string file = std::string(PX_DATA_DIR) + "/dragon_vrip.ply";
  ASSERT_TRUE(std::filesystem::exists(file)) << file << " missing: run tools/fetch-data.sh";
  StatusOr<PointCloud> r = read_ply(file);
  ASSERT_TRUE(r.ok()) << r.status().message();
  out = std::move(r).value();
  complete_attributes(out);
  fit_to_display(out, d, FitMode::Auto);
}

// eval's path (render_views: a sample of views, each handed to a sink, as a first frame).
void expect_sink_matches(const RenderSettings& s, const std::vector<ViewId>& views) {
  const Display d = small_paper_like();
  PointCloud c = default_scene(0.0, 20000);
  fit_to_display(c, d, FitMode::Auto);
  auto backend = make_gl_backend(context(), d, s.supersample, s.method);
  ASSERT_TRUE(backend.ok()) << backend.status().message();
  FrameRenderer cpu(d, s), gpu(d, s, false, std::move(backend).value());
  std::vector<std::vector<Rgba8>> got(views.size()), want(views.size());
  const auto index = [&](ViewId v) { return std::size_t(std::find(views.begin(), views.end(), v) - views.begin()); };
  cpu.render_views(c, views, [&](ViewId v, std::span<const Rgba8> col) { want[index(v)].assign(col.begin(), col.end()); });
  gpu.render_views(c, views, [&](ViewId v, std::span<const Rgba8> col) { got[index(v)].assign(col.begin(), col.end()); });
  for (std::size_t i = 0; i < views.size(); ++i) {
    ASSERT_EQ(got[i].size(), want[i].size()) << i;
    EXPECT_GE(ssim(luma(want[i]), luma(got[i]), d.lenses_x(), d.lenses_y()), 0.999) << i;
  }
}

TEST(GlMvr, DefaultSceneFirstAndLaterFramesMatchTheCpu) {
  ASSERT_NE(context(), nullptr);
  const Display d = small_paper_like();
  const std::vector<PointCloud> frames = default_frames(d, 30000);
  expect_close(compare_frames(frames, d, mvr_settings(false)), "default scene, every point");
  expect_close(compare_frames(frames, d, mvr_settings(true)), "default scene, level of detail");
}

TEST(GlMvr, PlaneAndOcclusionMatchTheCpu) {
  ASSERT_NE(context(), nullptr);
  const Display d = small_paper_like();
  expect_close(compare_frames({planes(false)}, d, mvr_settings(false)), "plane");
  expect_close(compare_frames({planes(true)}, d, mvr_settings(false)), "occlusion");
}

TEST(GlMvr, DragonMatchesTheCpu) {
  ASSERT_NE(context(), nullptr);
  const Display d = small_paper_like();
  PointCloud c;
  ASSERT_NO_FATAL_FAILURE(load_dragon(d, c));
  expect_close(compare_frames({c}, d, mvr_settings(true)), "dragon, level of detail");
}

// The camera turning about a still cloud (bench --turn-camera, the window's orbit: splat.h
// PointPose): the level of detail is built once and uploaded once, its levels prepared on the
// GPU under each pose (prepare.comp), so a frame after the first uploads no point at all, and
// every view is still the CPU's bit for bit (which prepares the levels on the host).
std::vector<PointPose> turning_poses() {
  std::vector<PointPose> poses(4);
  for (std::size_t f = 1; f < poses.size(); ++f) {
    const double a = 4.0 * double(f) * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
    poses[f].r = {c, 0, s, 0, 1, 0, -s, 0, c};
  }
  poses[3].t = {0.002, -0.001, 0.004};  // and moved, nearer the viewer, with larger splats
  poses[3].splat_scale = 1.25;
  return poses;
}

TEST(GlStill, ATurnedCloudsLevelOfDetailIsUploadedOnceAndMatchesTheCpu) {
  ASSERT_NE(context(), nullptr);
  const Display d = small_paper_like();
  PointCloud c;
  ASSERT_NO_FATAL_FAILURE(load_dragon(d, c));
  for (const Method m : {Method::Mvr, Method::Mdibr}) {
    RenderSettings s = mvr_settings(true);
    s.method = m;
    std::vector<std::uint64_t> uploads;
    const Comparison cmp = compare_posed(c, turning_poses(), d, s, uploads);
    expect_close(cmp, m == Method::Mvr ? "dragon turned, mvr" : "dragon turned, mdibr");
    ASSERT_EQ(uploads.size(), 4u);
    // The first frame: every level's x, y, z, radius and colour (20 bytes a point).
    EXPECT_GE(uploads[0], 20u * c.size());
    for (std::size_t f = 1; f < uploads.size(); ++f) EXPECT_EQ(uploads[f], 0u) << "frame " << f;
  }
}

// Without a level of detail the points are prepared on the host (the pose changes them), so
// they are uploaded when the pose is new, and not again for the same still cloud and pose.
TEST(GlStill, EveryPointIsUploadedOnlyWhenThePoseIsNew) {
  ASSERT_NE(context(), nullptr);
  const Display d = small_paper_like();
  std::vector<PointPose> poses = turning_poses();
  poses.insert(poses.begin() + 1, poses[0]);  // the first pose twice
  std::vector<std::uint64_t> uploads;
  const PointCloud c = planes(true);
  expect_close(compare_posed(c, poses, d, mvr_settings(false), uploads), "occlusion turned, every point");
  ASSERT_EQ(uploads.size(), 5u);
  EXPECT_EQ(uploads[0], 32u * c.size());  // all 8 arrays of every point (none culled)
  EXPECT_EQ(uploads[1], 0u);
  for (std::size_t f = 2; f < uploads.size(); ++f) EXPECT_GT(uploads[f], 0u) << "frame " << f;
}

// Points that change every frame (the animated scene: per-frame levels, only those the display
// shows): each frame's level of detail is new, and only the levels its views chose are
// uploaded, as display-space points (20 bytes a point), prepared on the GPU.
TEST(GlStill, MovingPointsUploadOnlyTheLevelsTheViewsChose) {
  ASSERT_NE(context(), nullptr);
  const Display d = small_paper_like();
  RenderSettings s = mvr_settings(true);
  s.lod.per_frame = true;
  s.lod.method = LodMethod::Sort;
  auto backend = make_gl_backend(context(), d, s.supersample, s.method);
  ASSERT_TRUE(backend.ok()) << backend.status().message();
  const FrameBackend* gl = backend.value().get();
  FrameRenderer cpu(d, s, true), gpu(d, s, true, std::move(backend).value());
  Comparison cmp;
  std::uint64_t before = 0;
  for (const PointCloud& c : default_frames(d, 30000)) {
    const FrameReport& rc = cpu.render(c);
    const std::size_t splatted = rc.points_splatted;
    const FrameReport& rg = gpu.render(c);
    compare_rendered(cpu, gpu, splatted, std::nullopt, rg, d, s, cmp);
    ASSERT_NE(rg.lod, nullptr);
    // The levels some view chose (LodViewPoints::choose, as select_ranges chooses).
    const LodViewPoints view(*rg.lod, d, s.supersample, s.lod.view);
    std::vector<char> chosen(rg.lod->levels.size(), 0);
    for (int b = 0; b < d.views_y(); ++b)
      for (int a = 0; a < d.views_x(); ++a) {
        const LodViewPoints::Choice ch = view.choose(d.slope_x(a), d.slope_y(b));
        if (ch.points > 0) chosen[std::size_t(ch.level)] = 1;
      }
    std::uint64_t expect = 0, all = 0;
    for (std::size_t l = 0; l < chosen.size(); ++l) {
      all += 20 * rg.lod->levels[l].points.size();
      if (chosen[l]) expect += 20 * rg.lod->levels[l].points.size();
    }
    const std::uint64_t got = gl_point_bytes_uploaded(*gl) - before;
    before = gl_point_bytes_uploaded(*gl);
    EXPECT_EQ(got, expect);
    std::printf("moving points: %zu levels, %llu bytes uploaded of %llu\n", chosen.size(), (unsigned long long)got,
                (unsigned long long)all);
  }
  expect_close(cmp, "default scene, per-frame levels");
}

// A stream's frames (new points every frame, as a sequence's or serve's): their points are
// written once, into the backend's persistent mapped upload ring (GlUploadRing), and copied on
// the GPU from there; a steady frame (one no larger than a frame before: here the stream goes
// back and forth between two frames of the animated scene, each frame new points) makes no GL
// buffer storage. Three paths: the host's per-frame levels (the levels the views chose, 20
// bytes a point), every point prepared on the host (no level of detail, 32 bytes a point) and
// the GPU's level of detail (PARALLAX_GL_GPU_LOD=1: every point, 20 bytes). The pictures are
// the CPU's.
TEST(GlStream, AFramesPointsAreWrittenOnceIntoTheMappedRingAndASteadyFrameAllocatesNothing) {
  ASSERT_NE(context(), nullptr);
  const Display d = small_paper_like();
  std::vector<PointCloud> frames;
  for (double t : {0.25, 0.5}) {
    PointCloud c = default_scene(t, 30000);
    fit_to_display(c, d, FitMode::Auto);
    frames.push_back(std::move(c));
  }
  RenderSettings levels = mvr_settings(true);
  levels.lod.per_frame = true;
  levels.lod.method = LodMethod::Sort;
  struct Path {
    const char* what;
    RenderSettings s;
    bool gpu_lod;
  };
  for (const Path& path : {Path{"host levels", levels, false}, Path{"every point", mvr_settings(false), false},
                           Path{"GPU levels", levels, true}}) {
    const RenderSettings& s = path.s;
    auto backend = path.gpu_lod ? test::make_gpu_lod_backend(d, s) : make_gl_backend(context(), d, s.supersample, s.method);
    ASSERT_TRUE(backend.ok()) << backend.status().message();
    const FrameBackend* gl = backend.value().get();
    FrameRenderer cpu(d, s, true), gpu(d, s, true, std::move(backend).value());
    Comparison cmp;
    constexpr std::size_t kFrames = 6;
    for (std::size_t f = 0; f < kFrames; ++f) {
      const PointCloud& c = frames[f % 2];
      const FrameReport& rc = cpu.render(c);
      const std::size_t splatted = rc.points_splatted;
      const std::uint64_t made = gl_buffers_made(), mapped = gl_mapped_bytes_written(), points = gl_point_bytes_uploaded(*gl);
      const FrameReport& rg = gpu.render(c);
      compare_rendered(cpu, gpu, splatted, std::nullopt, rg, d, s, cmp);
      const std::uint64_t through_ring = gl_mapped_bytes_written() - mapped, uploaded = gl_point_bytes_uploaded(*gl) - points;
      EXPECT_GT(uploaded, 0u) << path.what << ", frame " << f;  // (new points every frame)
      EXPECT_EQ(through_ring, uploaded) << path.what << ", frame " << f;  // every point byte through the ring, nothing else
      if (path.gpu_lod) {
        EXPECT_EQ(uploaded, 20u * c.size()) << path.what << ", frame " << f;
      }
      if (f >= 2) {
        EXPECT_EQ(gl_buffers_made(), made) << path.what << ", frame " << f << ": GL buffer storage made";
      }
      if (f == kFrames - 1)
        std::printf("stream, %s: %llu point bytes a frame through the ring, %llu buffers made by the last frame\n", path.what,
                    (unsigned long long)through_ring, (unsigned long long)(gl_buffers_made() - made));
    }
    expect_close(cmp, path.what);
  }
}

TEST(GlMvr, EvaluationSinkGetsEveryAskedView) {
  ASSERT_NE(context(), nullptr);
  expect_sink_matches(mvr_settings(false), {{0, 0}, {5, 3}, {29, 29}});
}

// The stages the GPU runs are timed on its clock (timestamp queries, no glFinish between
// them): each one there, none longer than the frame, and together most of it (on llvmpipe the
// GPU's work is the frame's), in milliseconds.
TEST(GlBackend, StagesAreTimedOnTheGpusClock) {
  ASSERT_NE(context(), nullptr);
  const Display d = small_paper_like();
  PointCloud c = default_scene(0.0, 20000);
  fit_to_display(c, d, FitMode::Auto);
  for (const auto& [m, q] : {std::pair{Method::Mvr, WarpQuality::High}, {Method::Mdibr, WarpQuality::High}, {Method::Mdibr, WarpQuality::Fast}}) {
    RenderSettings s = mvr_settings(false);
    s.method = m;
    s.quality = q;
    auto backend = make_gl_backend(context(), d, s.supersample, m);
    ASSERT_TRUE(backend.ok()) << backend.status().message();
    FrameRenderer gpu(d, s, false, std::move(backend).value());
    for (int frame = 0; frame < 2; ++frame) {
      const FrameReport& r = gpu.render(c);
      const std::vector<std::string> names = warps(m) ? std::vector<std::string>{"references", "warp_horizontal", "warp_vertical",
                                                                                 "fill_holes", "resolve"}
                                                      : std::vector<std::string>{"splat"};
      double sum = 0;
      for (const std::string& n : names) {
        EXPECT_GT(r.stages.ms(n), 0.0) << n;
        sum += r.stages.ms(n);
      }
      EXPECT_LE(sum, r.ms + 1.0) << method_name(m) << ": the GPU's stages " << sum << " ms, the frame " << r.ms << " ms";
      // On llvmpipe the GPU's work is the frame's: measured 0.96 to 0.998 of it (each method,
      // both frames, on a loaded machine; 0.90 at the least seen elsewhere), so at least 0.8
      // (a clock at half speed gives 0.5). On a GPU the CPU's part of a frame of a few
      // milliseconds weighs more, unmeasured: a quarter.
      const double least = context()->info().renderer.rfind("llvmpipe", 0) == 0 ? 0.8 : 0.25;
      EXPECT_GE(sum, least * r.ms) << method_name(m) << ": the GPU's stages " << sum << " ms, the frame " << r.ms << " ms";
    }
  }
}

RenderSettings warp_settings(Method m, bool lod, WarpQuality q = WarpQuality::High) {
  RenderSettings s = mvr_settings(lod);
  s.method = m;
  s.quality = q;
  s.guard_band = true;  // (the default: the references carry their margin on both backends)
  return s;
}

// MDIBR (the four corner references, both warping passes, hole filling, the box filter; at
// fast quality the area warp) on both backends at quality q. The second frame of the
// animation fills holes from the first, kept on the GPU: some must come from there.
void expect_default_scene_matches(WarpQuality q) {
  const Display d = small_paper_like();
  const std::vector<PointCloud> frames = default_frames(d, 30000);
  const std::string name = std::string("mdibr ") + quality_name(q);
  const Comparison every = compare_frames(frames, d, warp_settings(Method::Mdibr, false, q));
  expect_close(every, (name + ", default scene, every point").c_str());
  EXPECT_GT(every.from_previous, 0u);
  const Comparison lod = compare_frames(frames, d, warp_settings(Method::Mdibr, true, q));
  expect_close(lod, (name + ", default scene, level of detail").c_str());
  EXPECT_GT(lod.from_previous, 0u);
}

void expect_planes_match(WarpQuality q) {
  const Display d = small_paper_like();
  const std::string name = std::string("mdibr ") + quality_name(q);
  expect_close(compare_frames({planes(false)}, d, warp_settings(Method::Mdibr, false, q)), (name + ", plane").c_str());
  // The front plane disoccludes a different part of the back one in every view: holes the
  // passes open, filled by the first-frame rule, then from the previous frame.
  const PointCloud both = planes(true);
  expect_close(compare_frames({both, both}, d, warp_settings(Method::Mdibr, false, q)), (name + ", occlusion (two frames)").c_str());
}

void expect_dragon_matches(WarpQuality q) {
  const Display d = small_paper_like();
  PointCloud c;
  ASSERT_NO_FATAL_FAILURE(load_dragon(d, c));
  expect_close(compare_frames({c}, d, warp_settings(Method::Mdibr, true, q)),
               (std::string("mdibr ") + quality_name(q) + ", dragon, level of detail").c_str());
}

// The other warping methods share the stages: without hole filling, one reference (dibr),
// the paper's truncated warp.
TEST(GlMdibr, OtherWarpingMethodsMatchTheCpu) {
  ASSERT_NE(context(), nullptr);
  const Display d = small_paper_like();
  const std::vector<PointCloud> frames = default_frames(d, 20000);
  for (const Method m : {Method::MdibrNoHoles, Method::Dibr, Method::MdibrPaper})
    expect_close(compare_frames(frames, d, warp_settings(m, false)), method_name(m));
}

TEST(GlMdibr, EvaluationSinkGetsEveryAskedView) {
  ASSERT_NE(context(), nullptr);
  expect_sink_matches(warp_settings(Method::Mdibr, false), {{0, 0}, {5, 3}, {2, 4}});
}

// Both qualities, high and fast (the area warp: references R x finer, both passes at the
// view's resolution with area weights, the coverage rule, hole filling from downsampled
// references), through the same comparisons.
class GlMdibrQuality : public testing::TestWithParam<WarpQuality> {};

TEST_P(GlMdibrQuality, DefaultSceneFirstAndLaterFramesMatchTheCpu) {
  ASSERT_NE(context(), nullptr);
  ASSERT_EQ(uses_area_warp(warp_settings(Method::Mdibr, false, GetParam())), GetParam() == WarpQuality::Fast);
  expect_default_scene_matches(GetParam());
}

TEST_P(GlMdibrQuality, PlaneAndOcclusionMatchTheCpu) {
  ASSERT_NE(context(), nullptr);
  expect_planes_match(GetParam());
}

TEST_P(GlMdibrQuality, DragonMatchesTheCpu) {
  ASSERT_NE(context(), nullptr);
  expect_dragon_matches(GetParam());
}

INSTANTIATE_TEST_SUITE_P(, GlMdibrQuality, testing::Values(WarpQuality::High, WarpQuality::Fast),
                         [](const testing::TestParamInfo<WarpQuality>& i) { return std::string(quality_name(i.param)); });

// A steady frame (the same still cloud, display, settings and views) by MDIBR at either
// quality: the warp tables (both passes' jobs, every view's slopes and id, the plan's values)
// were written once, by the first frame, and stay on the GPU; the hole counts stay there too
// until the report's are read (one read-back of 20 bytes then, none a frame otherwise: the
// frame reads nothing back), and they are the CPU's, as the EIA is.
TEST_P(GlMdibrQuality, ASteadyFrameUploadsNoWarpTablesAndReadsBackNothing) {
  ASSERT_NE(context(), nullptr);
  const Display d = small_paper_like();
  const PointCloud c = default_frames(d, 20000)[1];
  const RenderSettings s = warp_settings(Method::Mdibr, false, GetParam());
  auto backend = make_gl_backend(context(), d, s.supersample, s.method);
  ASSERT_TRUE(backend.ok()) << backend.status().message();
  const FrameBackend* gl = backend.value().get();
  FrameRenderer cpu(d, s), gpu(d, s, false, std::move(backend).value());
  std::uint64_t first_tables = 0;
  for (int f = 0; f < 3; ++f) {
    const FrameReport& rc = cpu.render(c, f == 0);
    ASSERT_TRUE(rc.holes);
    const HoleStats want = *rc.holes;
    const std::uint64_t tables_before = gl_table_bytes_uploaded(*gl), written_before = gl_bytes_written();
    const GlReadBacks reads_before = gl_read_backs(*gl);
    const FrameReport& rg = gpu.render(c, f == 0);
    const std::uint64_t tables = gl_table_bytes_uploaded(*gl) - tables_before, written = gl_bytes_written() - written_before;
    const GlReadBacks reads = gl_read_backs(*gl);
    std::printf("mdibr %s, frame %d: %llu bytes of warp tables, %llu written in all, %llu read-backs\n", quality_name(s.quality),
                f, static_cast<unsigned long long>(tables), static_cast<unsigned long long>(written),
                static_cast<unsigned long long>(reads.calls - reads_before.calls));
    if (f == 0) {
      EXPECT_GT(tables, 0u);
      first_tables = tables;
    } else {
      EXPECT_EQ(tables, 0u) << "frame " << f;
      EXPECT_LT(written, first_tables) << "frame " << f;  // (what a steady frame writes is less than its tables)
    }
    EXPECT_EQ(reads.calls, reads_before.calls) << "frame " << f << ": the frame read something back";
    ASSERT_TRUE(rg.holes.has_value());
    EXPECT_EQ(gl_read_backs(*gl), reads) << "frame " << f << ": has_value() read the counts";
    const HoleStats got = *rg.holes;
    const GlReadBacks asked = gl_read_backs(*gl);
    EXPECT_EQ(asked.calls, reads.calls + 1) << "frame " << f;
    EXPECT_EQ(asked.bytes, reads.bytes + 20) << "frame " << f;
    EXPECT_EQ(rg.holes->holes, got.holes);  // (read once)
    EXPECT_EQ(gl_read_backs(*gl), asked) << "frame " << f << ": the counts were read twice";
    EXPECT_GT(got.holes, 0u) << "frame " << f;
    EXPECT_EQ(got.holes, want.holes) << "frame " << f;
    EXPECT_EQ(got.from_previous, want.from_previous) << "frame " << f;
    EXPECT_EQ(got.from_side, want.from_side) << "frame " << f;
    EXPECT_EQ(got.background, want.background) << "frame " << f;
    EXPECT_EQ(got.copied, want.copied) << "frame " << f;
    if (context()->info().renderer.rfind("llvmpipe", 0) == 0) {
      EXPECT_TRUE(gpu.eia().data == cpu.eia().data) << "frame " << f;
    }
  }
}

// A still cloud's level of detail kept on the GPU under a turning camera, by MDIBR: each
// frame's background plane and guard band reduced on the GPU from its chunk boxes (uploaded
// once with its levels) under the frame's pose, the host plan's bit for bit on llvmpipe; no
// warp table written after the first frame; every view the CPU's (compare_posed).
TEST(GlStill, ATurnedCloudsPlanValuesAreReducedOnTheGpu) {
  ASSERT_NE(context(), nullptr);
  const Display d = small_paper_like();
  PointCloud c = default_scene(0.0, 20000);
  fit_to_display(c, d, FitMode::Auto);
  const RenderSettings s = warp_settings(Method::Mdibr, true);
  const std::vector<PointPose> poses = turning_poses();
  auto backend = make_gl_backend(context(), d, s.supersample, s.method);
  ASSERT_TRUE(backend.ok()) << backend.status().message();
  const FrameBackend* gl = backend.value().get();
  FrameRenderer cpu(d, s, true), gpu(d, s, true, std::move(backend).value());
  Comparison out;
  for (std::size_t f = 0; f < poses.size(); ++f) {
    const FrameReport& rc = cpu.render(c, f == 0, nullptr, poses[f]);
    const std::size_t splatted = rc.points_splatted;
    const std::optional<HoleStats> holes = rc.holes;
    const std::uint64_t tables_before = gl_table_bytes_uploaded(*gl), points_before = gl_point_bytes_uploaded(*gl);
    const FrameReport& rg = gpu.render(c, f == 0, nullptr, poses[f]);
    const std::uint64_t tables = gl_table_bytes_uploaded(*gl) - tables_before;
    const std::uint64_t points = gl_point_bytes_uploaded(*gl) - points_before;
    ASSERT_NE(rg.lod, nullptr);
    test::expect_plan_values_are_the_hosts(*gl, *rg.lod, d, s, poses[f], "pose " + std::to_string(f));
    if (f > 0) {
      EXPECT_EQ(tables, 0u) << "frame " << f;
      EXPECT_EQ(points, 0u) << "frame " << f;  // (the chunk boxes with the levels, once)
    }
    compare_rendered(cpu, gpu, splatted, holes, rg, d, s, out);
  }
  expect_close(out, "default scene turned, mdibr, the plan's values on the GPU");
}

// Without hole filling, and dibr's one reference (no guard band, no bottom pair).
// (mdibr-paper point-samples: it never uses the area warp.)
TEST(GlMdibrFast, OtherWarpingMethodsMatchTheCpu) {
  ASSERT_NE(context(), nullptr);
  const Display d = small_paper_like();
  const std::vector<PointCloud> frames = default_frames(d, 20000);
  for (const Method m : {Method::MdibrNoHoles, Method::Dibr}) {
    ASSERT_TRUE(uses_area_warp(warp_settings(m, false, WarpQuality::Fast))) << method_name(m);
    expect_close(compare_frames(frames, d, warp_settings(m, false, WarpQuality::Fast)), method_name(m));
  }
  EXPECT_FALSE(uses_area_warp(warp_settings(Method::MdibrPaper, false, WarpQuality::Fast)));
}

TEST(GlMdibrFast, EvaluationSinkGetsEveryAskedView) {
  ASSERT_NE(context(), nullptr);
  expect_sink_matches(warp_settings(Method::Mdibr, false, WarpQuality::Fast), {{0, 0}, {5, 3}, {2, 4}});
}

// The guard band off (the references at their corner views' frame alone) and another
// supersample: the fine references' sizes and margins change with both.
TEST(GlMdibrFast, GuardBandOffAndSupersampleTwoMatchTheCpu) {
  ASSERT_NE(context(), nullptr);
  const Display d = small_paper_like();
  const std::vector<PointCloud> frames = default_frames(d, 20000);
  RenderSettings s = warp_settings(Method::Mdibr, false, WarpQuality::Fast);
  s.guard_band = false;
  expect_close(compare_frames(frames, d, s), "mdibr fast, guard band off");
  s.guard_band = true;
  s.supersample = 2;
  expect_close(compare_frames(frames, d, s), "mdibr fast, supersample 2");
}

}  // namespace
}  // namespace px

namespace px {
namespace {

// PRR (render/prr.h) on the GL backend (gl/gl_prr.h): the voxels binned on the GPU in the
// CPU's double arithmetic, the CPU's table, 32-bit keys: on llvmpipe every view and the EIA
// are the CPU's bit for bit, and the points binned its count.
RenderSettings prr_settings(bool lod, int supersample = 1) {
  RenderSettings s = mvr_settings(lod);
  s.method = Method::Prr;
  s.supersample = supersample;
  return s;
}

void expect_prr_exact(const Comparison& c, const char* what) {
  expect_close(c, what);
  if (context()->info().renderer.rfind("llvmpipe", 0) == 0) {
    EXPECT_TRUE(c.eia_equal) << what;
  }
}

TEST(GlPrr, DefaultSceneFirstAndLaterFramesMatchTheCpu) {
  ASSERT_NE(context(), nullptr);
  const Display d = small_paper_like();
  const std::vector<PointCloud> frames = default_frames(d, 30000);
  expect_prr_exact(compare_frames(frames, d, prr_settings(false)), "prr, default scene, every point");
  expect_prr_exact(compare_frames(frames, d, prr_settings(true)), "prr, default scene, level of detail");
}

TEST(GlPrr, PlaneAndOcclusionMatchTheCpu) {
  ASSERT_NE(context(), nullptr);
  const Display d = small_paper_like();
  expect_prr_exact(compare_frames({planes(false)}, d, prr_settings(false)), "prr, plane");
  expect_prr_exact(compare_frames({planes(true)}, d, prr_settings(false)), "prr, occlusion");
}

TEST(GlPrr, DragonMatchesTheCpu) {
  ASSERT_NE(context(), nullptr);
  const Display d = small_paper_like();
  PointCloud c;
  ASSERT_NO_FATAL_FAILURE(load_dragon(d, c));
  expect_prr_exact(compare_frames({c}, d, prr_settings(true)), "prr, dragon, level of detail");
}

// A still cloud turned and moved: its level of detail uploaded once, its levels prepared on
// the GPU under each pose, every frame's voxels the CPU's (whose table grows with the depth
// range as the CPU's does: the same workspace rule on both).
TEST(GlPrr, ATurnedStillCloudIsUploadedOnceAndMatchesTheCpu) {
  ASSERT_NE(context(), nullptr);
  const Display d = small_paper_like();
  PointCloud c;
  ASSERT_NO_FATAL_FAILURE(load_dragon(d, c));
  std::vector<std::uint64_t> uploads;
  expect_prr_exact(compare_posed(c, turning_poses(), d, prr_settings(true), uploads), "prr, dragon turned");
  ASSERT_EQ(uploads.size(), 4u);
  EXPECT_GE(uploads[0], 20u * c.size());
  for (std::size_t f = 1; f < uploads.size(); ++f) EXPECT_EQ(uploads[f], 0u) << "frame " << f;
  // Without a level of detail (every point prepared on the host, uploaded when the pose is new).
  expect_prr_exact(compare_posed(planes(true), turning_poses(), d, prr_settings(false), uploads), "prr, occlusion turned");
}

// S x S subsamples a view pixel: the subsampled display's voxels and the box filter, at S = 1
// to 4 (the CPU's filter has its own code for 1, 2, 3, 4 and the rest: S = 5 too).
TEST(GlPrr, SmallDisplayAtSeveralSupersamplesMatchesTheCpu) {
  ASSERT_NE(context(), nullptr);
  const Display d = test::small_display(24, 16, 5, 4);
  PointCloud c = default_scene(0.25, 20000);
  fit_to_display(c, d, FitMode::Auto);
  for (const int S : {1, 2, 3, 4, 5}) {
    const std::string what = "prr, small display, S = " + std::to_string(S);
    expect_prr_exact(compare_frames({c, c}, d, prr_settings(false, S)), what.c_str());
  }
}

// eval's path: a sample of views handed to a sink, each the CPU's bit for bit on llvmpipe.
TEST(GlPrr, EvaluationSinkGetsEveryAskedViewExactly) {
  ASSERT_NE(context(), nullptr);
  const Display d = small_paper_like();
  PointCloud c = default_scene(0.0, 20000);
  fit_to_display(c, d, FitMode::Auto);
  const RenderSettings s = prr_settings(false, 2);
  const std::vector<ViewId> views = {{0, 0}, {5, 3}, {2, 4}};
  auto backend = make_gl_backend(context(), d, s.supersample, s.method);
  ASSERT_TRUE(backend.ok()) << backend.status().message();
  FrameRenderer cpu(d, s), gpu(d, s, false, std::move(backend).value());
  std::vector<std::vector<Rgba8>> got(views.size()), want(views.size());
  const auto index = [&](ViewId v) { return std::size_t(std::find(views.begin(), views.end(), v) - views.begin()); };
  const std::size_t binned = cpu.render_views(c, views, [&](ViewId v, std::span<const Rgba8> col) { want[index(v)].assign(col.begin(), col.end()); }).points_splatted;
  const FrameReport& rg = gpu.render_views(c, views, [&](ViewId v, std::span<const Rgba8> col) { got[index(v)].assign(col.begin(), col.end()); });
  ASSERT_TRUE(rg.prr);  // (on the GPU until asked for)
  EXPECT_EQ(rg.prr->points, binned);
  const bool llvmpipe = context()->info().renderer.rfind("llvmpipe", 0) == 0;
  for (std::size_t i = 0; i < views.size(); ++i) {
    ASSERT_EQ(got[i].size(), want[i].size()) << i;
    if (llvmpipe) {
      EXPECT_TRUE(got[i] == want[i]) << i;
    }
    EXPECT_GE(ssim(luma(want[i]), luma(got[i]), d.lenses_x(), d.lenses_y()), 0.999) << i;
  }
}

// The voxels' other colour rule (PrrOptions::color Average: the integer mean of their
// points'), through the backend directly, against render_prr_views.
TEST(GlPrr, AverageColourMatchesTheCpu) {
  ASSERT_NE(context(), nullptr);
  const Display d = small_paper_like();
  PointCloud c = default_scene(0.0, 30000);
  fit_to_display(c, d, FitMode::Auto);
  for (const int S : {1, 2}) {
    const RenderSettings s = prr_settings(false, S);
    const PrrOptions options{.color = PrrColor::Average};
    StageTimer timer;
    const FramePoints points(c, d, S, s.lod, timer);
    const std::vector<ViewId> views = all_views(d);
    ViewSet want(d), got(d);
    PrrWorkspace cpu_ws, gpu_ws;
    const PrrStats st = render_prr_views(points.points(), d, s, options, views,
                                         [&](ViewId v, std::span<const Rgba8> col) { std::copy(col.begin(), col.end(), want.view(v).begin()); },
                                         timer, cpu_ws);
    auto backend = make_gl_backend(context(), d, S, Method::Prr);
    ASSERT_TRUE(backend.ok()) << backend.status().message();
    const ColorSink sink = [&](ViewId v, std::span<const Rgba8> col) { std::copy(col.begin(), col.end(), got.view(v).begin()); };
    const Progress none;
    const FrameJob job{.points = points.points(), .d = d, .settings = s, .views = views, .sink = &sink, .stages = timer, .progress = none, .pose = {}};
    EXPECT_EQ(backend.value()->render_prr(job, options, gpu_ws), std::nullopt);  // (the counts left on the GPU)
    const PrrStats counted = backend.value()->read_prr_counts();
    EXPECT_EQ(counted.points, st.points);
    EXPECT_EQ(counted.voxels, st.voxels);
    std::size_t identical = 0;
    double worst = 1;
    for (const ViewId v : views) {
      identical += std::equal(want.view(v).begin(), want.view(v).end(), got.view(v).begin());
      worst = std::min(worst, ssim(luma(want.view(v)), luma(got.view(v)), d.lenses_x(), d.lenses_y()));
    }
    EXPECT_GE(worst, 0.999) << "S = " << S;
    if (context()->info().renderer.rfind("llvmpipe", 0) == 0) {
      EXPECT_EQ(identical, views.size()) << "S = " << S;
    }
    std::printf("prr average, S = %d: %zu views, %zu bit-identical, worst SSIM %.6f\n", S, views.size(), identical, worst);
  }
}

}  // namespace
}  // namespace px
