// What it costs to get a GL frame's EIA onto the window, per frame, at the paper display's
// panel (docs/gpu.md "The window"). Needs an X server: run under xvfb-run. Both draw it the
// same way (the window at view's size for that panel, the EIA scaled into it, the draw
// finished); they differ in how the pixels get there:
//   ReadBackAndUpload: the path before the window shared the backend's objects: the EIA
//     read back from its buffer (FrameRenderer::eia()), copied into the LiveFrame and the
//     window's (two copies of the image), uploaded to the window's texture (Window::show);
//   FromBuffer: drawn from the buffer itself (Window::show_buffer: a buffer texture).
// Both on the window's thread and context here (the read-back ran on the renderer's).
#include <cstdio>
#include <cstdlib>
#include <memory>

#include <benchmark/benchmark.h>

#include "display/display.h"
#include "gl/resources.h"
#include "window/window.h"

namespace px {
namespace {

struct Setup {
  std::unique_ptr<Window> window;
  std::unique_ptr<GlBuffer> eia;
  int w = 0, h = 0;
};

Setup& setup() {
  static Setup s = [] {
    Setup out;
    const Display d = paper_display();
    out.w = d.panel_px_x;
    out.h = d.panel_px_y;
    WindowOptions o;
    o.width = out.w, o.height = out.h;
    while (o.width > 1600 || o.height > 1000) o.width /= 2, o.height /= 2;  // (as view sizes it)
    o.share_gl = true;
    StatusOr<std::unique_ptr<Window>> w = Window::open(o);
    if (!w.ok() || !w.value()->egl_context()) {
      std::fprintf(stderr, "window_bench: %s\n", w.ok() ? w.value()->egl_unavailable().c_str() : w.status().message().c_str());
      std::exit(1);
    }
    out.window = std::move(w).value();
    out.eia = std::make_unique<GlBuffer>();
    const std::size_t bytes = std::size_t(out.w) * out.h * 4;
    out.eia->reserve(bytes);
    out.eia->fill(pack_rgba(200, 100, 50), bytes);
    return out;
  }();
  return s;
}

void BM_ReadBackAndUpload(benchmark::State& state) {
  Setup& s = setup();
  Image<Rgba8> read(s.w, s.h), frame, shown;
  for (auto _ : state) {
    s.eia->read(read.data.data(), read.data.size() * 4);
    frame = read;   // LiveRenderer: frame.eia = renderer->eia()
    shown = frame;  // the window's copy: LiveRenderer::newest()
    s.window->show(shown, true);
    benchmark::DoNotOptimize(shown.data.data());
  }
  state.SetBytesProcessed(state.iterations() * std::int64_t(read.data.size()) * 4);
}

void BM_FromBuffer(benchmark::State& state) {
  Setup& s = setup();
  for (auto _ : state) s.window->show_buffer(s.eia->id(), s.w, s.h);
  state.SetBytesProcessed(state.iterations() * std::int64_t(s.w) * s.h * 4);
}

BENCHMARK(BM_ReadBackAndUpload)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FromBuffer)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace px

BENCHMARK_MAIN();
