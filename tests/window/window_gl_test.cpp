// The window and the GL backend together, as `parallax view --backend gl` composes them: the
// window's context made through EGL, each backend's context sharing its objects, and the EIA
// drawn from the buffer the backend wrote (Window::show_buffer). Run under Xvfb (Mesa's
// llvmpipe: tests/CMakeLists.txt); the GL backend's MVR gives the CPU's pixels there exactly.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "gl/gl_backend.h"
#include "gl/resources.h"
#include "gl/share_group.h"
#include "interleave/interleave.h"
#include "support/fixtures.h"
#include "window/live_renderer.h"
#include "window/window.h"

namespace px {
namespace {

// 24 x 14 lenses of 5 x 5 pixels: a 120 x 70 EIA, the window its size (drawn at scale 1).
Display small() { return test::small_display(24, 14, 5, 5); }

struct Shared {
  std::unique_ptr<Window> window;
  std::shared_ptr<GlShareGroup> group;
};

Shared open_shared(const Display& d) {
  WindowOptions o;
  o.width = d.panel_px_x;
  o.height = d.panel_px_y;
  o.share_gl = true;
  StatusOr<std::unique_ptr<Window>> w = Window::open(o);
  if (!w.ok()) {
    ADD_FAILURE() << w.status().message();
    return {};
  }
  Shared s{std::move(w).value(), nullptr};
  if (!s.window->egl_context()) {
    ADD_FAILURE() << "no EGL window: " << s.window->egl_unavailable();
    return s;
  }
  s.group = std::make_shared<GlShareGroup>(s.window->egl_display(), s.window->egl_context());
  return s;
}

// view's factory: a context of the group on the renderer's thread, the backend's EIA in the group's buffers.
BackendFactory gl_factory(const Display& d, std::shared_ptr<GlShareGroup> group) {
  return [d, group](const RenderSettings& s) -> StatusOr<std::unique_ptr<FrameBackend>> {
    PX_ASSIGN_OR_RETURN(std::shared_ptr<GlContext> ctx, group->make_context());
    return make_gl_backend(std::move(ctx), d, s.supersample, s.method, group);
  };
}

// The EIAs of frames 1..n of the default scene (20,000 points) on the CPU, as the live renderer renders them.
std::vector<std::vector<Rgba8>> cpu_eias(const Display& d, const RenderSettings& s, std::size_t n) {
  auto source = open_frame_source("", 20000).value();
  FramePlacer placer(*source, d, FitMode::Auto);
  FrameRenderer r(d, s);
  std::vector<std::vector<Rgba8>> out;
  for (std::size_t f = 0; f < n; ++f) {
    PlacedFrame* p = placer.frame(f).value();
    r.render(*p->cloud, p->changed);
    out.push_back(r.eia().data);
  }
  return out;
}

// Shows every frame the renderer finishes as view does, until it has finished and the last
// is shown; each shown frame's window pixels against want[serial - 1]. Returns the last frame.
LiveFrame show_all(Window& w, LiveRenderer& live, const std::vector<std::vector<Rgba8>>& want, bool on_device,
                   std::size_t& shown) {
  LiveFrame frame;
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120)) {
    w.poll(0);
    const bool done = live.finished();  // (before newest: a frame finished after it is still taken)
    if (live.newest(frame)) {
      EXPECT_EQ(frame.device_eia != nullptr, on_device) << "frame " << frame.serial;
      EXPECT_EQ(frame.eia.data.empty(), on_device) << "frame " << frame.serial;
      if (frame.device_eia) w.show_buffer(frame.device_eia->buffer, frame.device_eia->width, frame.device_eia->height);
      else w.show(frame.eia, true);
      EXPECT_TRUE(w.read_pixels().data == want.at(frame.serial - 1)) << "frame " << frame.serial;  // (not EXPECT_EQ: every pixel)
      w.swap();
      ++shown;
    } else if (done) {
      break;
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  EXPECT_TRUE(live.error().ok()) << live.error().message();
  return frame;
}

TEST(WindowGl, TheEiaIsDrawnFromTheBackendsBufferWithNothingReadBack) {
  const Display d = small();
  Shared s = open_shared(d);
  ASSERT_TRUE(s.group);
  RenderSettings mvr;
  constexpr std::size_t kFrames = 6;
  const std::vector<std::vector<Rgba8>> want = cpu_eias(d, mvr, kFrames);
  LiveFrame last;
  std::size_t shown = 0;
  {
    auto source = open_frame_source("", 20000).value();
    LiveRenderer live(*source, d, FitMode::Auto, mvr, kFrames, gl_factory(d, s.group), /*host_eia=*/false);
    last = show_all(*s.window, live, want, true, shown);
  }  // (the renderer's thread and its backend have gone)
  ASSERT_EQ(last.serial, kFrames);
  EXPECT_GE(shown, 1u);
  EXPECT_EQ(s.group->read_backs(), GlReadBacks{}) << s.group->read_backs().calls << " read-backs, " << s.group->read_backs().bytes << " bytes";
  // The newest frame's buffer, the window's and the one the backend renders into: no more.
  EXPECT_LE(s.group->eia_buffers(), 3u);
  // The last frame outlives its backend: drawn again from its buffer, the same pixels.
  ASSERT_TRUE(last.device_eia);
  s.window->show_buffer(last.device_eia->buffer, last.device_eia->width, last.device_eia->height);
  EXPECT_TRUE(s.window->read_pixels().data == want.back());
  last = LiveFrame{};  // (no handle outlives the group)
}

// PRR (--method prr) likewise: every frame's EIA, the CPU's pixels, drawn from the backend's
// buffer, nothing read back (the voxel list sized from the host's bound, the dispatches from
// the count on the GPU; the report's counts stay there, the window asks for none).
TEST(WindowGl, PrrsEiaIsDrawnFromTheBackendsBufferWithNothingReadBack) {
  const Display d = small();
  Shared s = open_shared(d);
  ASSERT_TRUE(s.group);
  RenderSettings prr;
  prr.method = Method::Prr;
  prr.supersample = 2;
  constexpr std::size_t kFrames = 4;
  const std::vector<std::vector<Rgba8>> want = cpu_eias(d, prr, kFrames);
  std::size_t shown = 0;
  {
    auto source = open_frame_source("", 20000).value();
    LiveRenderer live(*source, d, FitMode::Auto, prr, kFrames, gl_factory(d, s.group), /*host_eia=*/false);
    EXPECT_EQ(show_all(*s.window, live, want, true, shown).serial, kFrames);
  }
  EXPECT_GE(shown, 1u);
  EXPECT_EQ(s.group->read_backs(), GlReadBacks{}) << s.group->read_backs().calls << " read-backs, " << s.group->read_backs().bytes << " bytes";
}

// The view mode draws one view out of the buffer: the window shows what show() shows of the
// view extract_view() takes out of the CPU's EIA, and still nothing is read back.
TEST(WindowGl, OneViewIsDrawnFromTheBackendsBufferWithNothingReadBack) {
  const Display d = small();
  Shared s = open_shared(d);
  ASSERT_TRUE(s.group);
  RenderSettings mvr;
  constexpr std::size_t kFrames = 3;
  const std::vector<std::vector<Rgba8>> want = cpu_eias(d, mvr, kFrames);
  std::size_t shown = 0;
  {
    auto source = open_frame_source("", 20000).value();
    LiveRenderer live(*source, d, FitMode::Auto, mvr, kFrames, gl_factory(d, s.group), /*host_eia=*/false);
    LiveFrame frame;
    const auto t0 = std::chrono::steady_clock::now();
    while (frame.serial < kFrames && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120)) {
      s.window->poll(0);
      if (!live.newest(frame)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
        continue;
      }
      ASSERT_TRUE(frame.device_eia);
      for (const ViewId v : {ViewId{0, 0}, ViewId{3, 1}, ViewId{d.views_x() - 1, d.views_y() - 1}}) {
        Image<Rgba8> eia(d.panel_px_x, d.panel_px_y), one(d.lenses_x(), d.lenses_y());
        eia.data = want.at(frame.serial - 1);
        extract_view(d, eia, v, one.data);
        s.window->show(one, true);
        const Image<Rgba8> expected = s.window->read_pixels();
        const EiaView ev{d.lenses_x(), d.lenses_y(), d.lens_px_x, d.lens_px_y, v.a, v.b};
        s.window->show_buffer(frame.device_eia->buffer, frame.device_eia->width, frame.device_eia->height, &ev);
        EXPECT_TRUE(s.window->read_pixels().data == expected.data) << "frame " << frame.serial << ", view " << v.a << "," << v.b;
      }
      ++shown;
    }
    EXPECT_EQ(frame.serial, kFrames);
  }
  EXPECT_GE(shown, 1u);
  EXPECT_EQ(s.group->read_backs(), GlReadBacks{});
}

// view with PARALLAX_GL_GPU_LOD=1 (docs/gpu.md "The default scene's motion on the GPU"): the
// animated default scene moved on the GPU and its levels built there, the EIA drawn from the
// backend's buffer. Every frame shown is the CPU's EIA (per-frame levels, the host's motion)
// pixel for pixel on llvmpipe, and a steady frame (from the third on: the first is placed on
// the host, the second uploads the scene's parts once) writes no point into a GL buffer and
// reads nothing back of the picture. Counted process-wide, between a run of 2 frames and one of
// 6: what frames 3 to 6 add.
TEST(WindowGl, TheDefaultSceneMovedOnTheGpuUploadsNoPointAndReadsNothingBackASteadyFrame) {
  const Display d = small();
  Shared s = open_shared(d);
  ASSERT_TRUE(s.group);
  RenderSettings lod;
  lod.lod.enabled = true;
  lod.lod.per_frame = true;
  lod.lod.method = LodMethod::Sort;
  constexpr std::size_t kPoints = 20000, kShort = 2, kLong = 6;
  const std::vector<std::vector<Rgba8>> want = cpu_eias(d, lod, kLong);
  // The backend made as view makes it, with the GPU's level of detail (and so its motion) on.
  const BackendFactory plain = gl_factory(d, s.group);
  std::atomic<int> moving{0};  // backends that move the scene on the GPU
  const BackendFactory gpu = [&](const RenderSettings& rs) -> StatusOr<std::unique_ptr<FrameBackend>> {
    setenv("PARALLAX_GL_GPU_LOD", "1", 1);
    StatusOr<std::unique_ptr<FrameBackend>> b = plain(rs);
    unsetenv("PARALLAX_GL_GPU_LOD");
    if (b.ok() && b.value()->moves_scene_on_device()) ++moving;
    return b;
  };
  struct Counts {
    std::uint64_t written, mapped, reads;
  };
  const auto run = [&](std::size_t frames) {
    const Counts before{gl_bytes_written(), gl_mapped_bytes_written(), gl_buffer_reads()};
    auto source = open_frame_source("", kPoints).value();
    std::size_t shown = 0;
    {
      LiveRenderer live(*source, d, FitMode::Auto, lod, frames, gpu, /*host_eia=*/false);
      EXPECT_EQ(show_all(*s.window, live, want, true, shown).serial, frames);
    }
    EXPECT_GE(shown, 1u);
    return Counts{gl_bytes_written() - before.written, gl_mapped_bytes_written() - before.mapped, gl_buffer_reads() - before.reads};
  };
  const Counts short_run = run(kShort), long_run = run(kLong);
  ASSERT_EQ(moving.load(), 2);
  const double steady = double(kLong - kShort);
  const double written = double(long_run.written - short_run.written) / steady;
  const double mapped = double(long_run.mapped - short_run.mapped) / steady;
  const double reads = double(long_run.reads - short_run.reads) / steady;
  std::printf("view, default scene moved on the GPU: a steady frame writes %.0f bytes into GL buffers (%.0f of points through "
              "the upload ring), %.1f buffer reads (the level of detail's shape), the picture none\n",
              written, mapped, reads);
  EXPECT_EQ(mapped, 0.0);  // no point uploaded: with the host's motion, 20 bytes a point (400,000 a frame)
  EXPECT_LT(written, 1.0 * kPoints);  // the torus's turn, the tables: nothing a point
  EXPECT_EQ(s.group->read_backs(), GlReadBacks{});  // nothing of the picture read back, on any frame
}

// A mode that shows the simulated viewer needs the EIA's pixels: each frame's is
// read back, once (what the counter counts), and the window shows it from the host.
TEST(WindowGl, PixelsOnTheHostAreReadBackOnceAFrame) {
  const Display d = small();
  Shared s = open_shared(d);
  ASSERT_TRUE(s.group);
  RenderSettings mvr;
  constexpr std::size_t kFrames = 4;
  const std::vector<std::vector<Rgba8>> want = cpu_eias(d, mvr, kFrames);
  std::size_t shown = 0;
  {
    auto source = open_frame_source("", 20000).value();
    LiveRenderer live(*source, d, FitMode::Auto, mvr, kFrames, gl_factory(d, s.group), /*host_eia=*/true);
    EXPECT_EQ(show_all(*s.window, live, want, false, shown).serial, kFrames);
  }
  const std::uint64_t eia_bytes = std::uint64_t(d.panel_px_x) * d.panel_px_y * 4;
  EXPECT_EQ(s.group->read_backs(), (GlReadBacks{kFrames, kFrames * eia_bytes}));
}

}  // namespace
}  // namespace px
