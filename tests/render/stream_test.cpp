// A stream of warped frames as bench and render run it: views written straight under
// their lenses give the EIA that interleaving the stored views gives, and once the
// workspace, the frame and the previous frame have their memory, frames allocate nothing.
#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "interleave/interleave.h"
#include "render/mdibr.h"
#include "scene/scene.h"
#include "support/fixtures.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// Every C++ allocation in this test program is counted. (GCC, inlining these into the
// sanitized build's callers, takes the free() of memory from this operator new for a
// mismatch: tests/CMakeLists.txt turns that warning off for this program.)
void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace px {
namespace {

// The default scene on a small display, prepared for the warping methods.
struct Scene {
  Display d = test::small_display(24, 14, 9, 7);
  SplatPoints pts;
  Scene() {
    PointCloud c = default_scene(0.4);
    fit_to_display(c, d, FitMode::Auto);
    pts = prepare_splat_points(c, d, WarpSettings{}.ref_scale);
  }
};

TEST(WarpStream, DirectEiaEqualsInterleavedViews) {
  const Scene scene;
  const Display& d = scene.d;
  const AllPoints all(scene.pts);
  for (Method m : {Method::Mdibr, Method::MdibrNoHoles, Method::Dibr, Method::MdibrPaper}) {
    StageTimer t;
    WarpWorkspace ws;
    WarpedFrame f;
    PreviousFrame prev, next;
    for (int frame = 0; frame < 2; ++frame) {
      render_warped_frame(all, d, m, WarpSettings{}, prev, &next, t, true, ws, f);
      EXPECT_EQ(f.eia.data, interleave(d, f.views, WarpSettings{}.background).data) << method_name(m) << " frame " << frame;
      std::swap(prev, next);
    }
    // Without the views kept, the same EIA.
    WarpedFrame g;
    PreviousFrame unused;
    WarpWorkspace ws2;
    render_warped_frame(all, d, m, WarpSettings{}, PreviousFrame{}, &unused, t, false, ws2, g);
    WarpedFrame h = render_warped_frame(all, d, m, WarpSettings{}, PreviousFrame{}, nullptr, t);
    EXPECT_TRUE(g.views.color.empty());
    EXPECT_EQ(g.eia.data, h.eia.data) << method_name(m);
  }
}

TEST(WarpStream, SteadyFramesAllocateNothing) {
  const Scene scene;
  const Display& d = scene.d;
  const AllPoints all(scene.pts);
  StageTimer t;
  WarpWorkspace ws;
  WarpedFrame f;
  PreviousFrame prev, next;
  auto frame = [&] {
    render_warped_frame(all, d, Method::Mdibr, WarpSettings{}, prev, &next, t, false, ws, f);
    std::swap(prev, next);
  };
  // Each thread's scratch and both previous-frame buffers get their memory in the first
  // frames (TBB may run a frame's blocks on one thread, so a few).
  for (int i = 0; i < 4; ++i) frame();
  const long before = g_allocations.load();
  for (int i = 0; i < 3; ++i) frame();
  EXPECT_EQ(g_allocations.load() - before, 0);
  // The counter sees allocations (the check above can fail).
  WarpedFrame fresh = render_warped_frame(all, d, Method::Mdibr, WarpSettings{}, prev, nullptr, t);
  EXPECT_GT(g_allocations.load() - before, 0);
}

}  // namespace
}  // namespace px
