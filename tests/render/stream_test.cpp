// A stream of frames as render, bench and a window run it, through the frame renderer:
// views written straight under their lenses give the EIA that interleaving the stored views
// gives, and once the renderer has its memory, frames of a still cloud allocate nothing.
#include <string>
#include <utility>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "interleave/interleave.h"
#include "lod/lod.h"
#include "lod/lod_view.h"
#include "render/frame_renderer.h"
#include "scene/scene.h"
#include "support/counting_new.h"
#include "support/fixtures.h"

namespace px {
namespace {

// The default scene on a small display.
struct Scene {
  Display d = test::small_display(24, 14, 9, 7);
  PointCloud cloud = default_scene(0.4);
  Scene() { fit_to_display(cloud, d, FitMode::Auto); }
};

RenderSettings settings(Method m, bool lod, WarpQuality quality = WarpQuality::High) {
  RenderSettings s;
  s.method = m;
  s.lod.enabled = lod;
  s.quality = quality;
  return s;
}

TEST(FrameStream, DirectEiaEqualsInterleavedViews) {
  const Scene scene;
  const Display& d = scene.d;
  for (WarpQuality quality : {WarpQuality::High, WarpQuality::Fast})
    for (Method m : kMethods) {
      if (quality == WarpQuality::Fast && !warps(m)) continue;
      const std::string name = std::string(method_name(m)) + " " + quality_name(quality);
      FrameRenderer kept(d, settings(m, true, quality), true), plain(d, settings(m, true, quality));
      for (int frame = 0; frame < 2; ++frame) {
        kept.render(scene.cloud, frame == 0);
        plain.render(scene.cloud, frame == 0);
        EXPECT_EQ(kept.eia().data, interleave(d, kept.views(), kept.settings().background).data) << name << " frame " << frame;
        // Without the views kept, the same EIA.
        EXPECT_TRUE(plain.views().color.empty());
        EXPECT_EQ(plain.eia().data, kept.eia().data) << name << " frame " << frame;
      }
    }
}

TEST(FrameStream, SteadyFramesOfAStillCloudAllocateNothing) {
  const Scene scene;
  for (const auto& [m, quality] : {std::pair{Method::Mdibr, WarpQuality::High}, std::pair{Method::Mdibr, WarpQuality::Fast},
                                   std::pair{Method::Mvr, WarpQuality::High}})
    for (bool lod : {false, true}) {
      FrameRenderer r(scene.d, settings(m, lod, quality));
      // Each thread's scratch and both previous-frame buffers get their memory in the first
      // frames (TBB may run a frame's blocks on one thread, so a few).
      for (int i = 0; i < 4; ++i) r.render(scene.cloud, i == 0);
      const long before = test::allocations();
      for (int i = 0; i < 3; ++i) r.render(scene.cloud, false);
      EXPECT_EQ(test::allocations() - before, 0) << method_name(m) << " " << quality_name(quality) << (lod ? " with the level of detail" : "");
    }
  // The counter sees allocations, plain and aligned (the checks above can fail).
  const long before = test::allocations();
  FrameRenderer fresh(scene.d, settings(Method::Mdibr, false));
  fresh.render(scene.cloud);
  EXPECT_GT(test::allocations() - before, 0);
  const long aligned = test::allocations();
  // (through volatile pointers: a new-expression whose result is only deleted may be elided)
  std::max_align_t* volatile plain = new std::max_align_t[2];
  delete[] plain;
  struct alignas(64) Line { char c[64]; };
  Line* volatile line = new Line;
  delete line;
  EXPECT_EQ(test::allocations() - aligned, 2);
}

TEST(FrameStream, PerFrameLevelsOfDetailAllocateNothingOnceWarm) {
  // An animated cloud's levels, rebuilt every frame by one builder (the sort by chunks, no
  // level 0, as bench and render build them): once it has met the frames' sizes, a build
  // allocates nothing. One thread, so that which thread builds which chunk (each thread's
  // scratch grows to the largest chunk it has met) is the same from frame to frame.
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  const Display d = paper_display();
  PointCloud a = default_scene(0.0, 60000), b = default_scene(0.5, 60000);
  fit_to_display(a, d, FitMode::Auto);
  fit_to_display(b, d, FitMode::Auto);
  LodBuildOptions o;
  o.keep_input = false;
  o.finest_cell = finest_useful_cell(a, d, kLodTolerancePx);
  LodBuilder builder;
  for (int i = 0; i < 2; ++i) {
    builder.build(a, o);
    builder.build(b, o);
  }
  const long before = test::allocations();
  std::size_t points = 0;
  for (int i = 0; i < 2; ++i) {
    points += builder.build(a, o).levels.front().size();
    points += builder.build(b, o).levels.front().size();
  }
  EXPECT_EQ(test::allocations() - before, 0);
  EXPECT_GT(points, 0u);
}

}  // namespace
}  // namespace px
