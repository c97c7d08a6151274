// A GL test program's one context (GlContext: one per process), made on first use; a failure
// to make it fails the test that asked, in GlContext::create's words.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "gl/context.h"
#include "gl/gl_backend.h"
#include "lod/lod_view.h"
#include "render/frame_renderer.h"
#include "render/render_settings.h"
#include "render/warp_plan.h"

namespace px::test {

inline std::shared_ptr<GlContext> context() {
  static StatusOr<std::shared_ptr<GlContext>> ctx = GlContext::create();
  if (!ctx.ok()) ADD_FAILURE() << ctx.status().message();
  return ctx.ok() ? ctx.value() : nullptr;
}

// The animated scene's settings for the GPU level-of-detail tests: method m, the per-frame
// level of detail (the sort builder), a background of its own.
inline RenderSettings per_frame_lod_settings(Method m) {
  RenderSettings s;
  s.method = m;
  s.lod.enabled = true;
  s.lod.per_frame = true;
  s.lod.method = LodMethod::Sort;
  s.background = pack_rgba(10, 20, 30);
  return s;
}

// A GL backend on the test context that builds moving points' levels on the GPU
// (PARALLAX_GL_GPU_LOD=1 while it is made) and, with select, chooses each view's level and
// chunks there too (PARALLAX_GL_GPU_SELECT=1).
inline StatusOr<std::unique_ptr<FrameBackend>> make_gpu_lod_backend(const Display& d, const RenderSettings& s, bool select = false) {
  setenv("PARALLAX_GL_GPU_LOD", "1", 1);
  if (select) setenv("PARALLAX_GL_GPU_SELECT", "1", 1);
  auto backend = make_gl_backend(context(), d, s.supersample, s.method);
  unsetenv("PARALLAX_GL_GPU_LOD");
  unsetenv("PARALLAX_GL_GPU_SELECT");
  return backend;
}

// The warp plan's point-dependent values a GL backend's last warped frame read
// (gl_warp_plan_values), reduced on the GPU from the chunk boxes of its level of detail lod,
// against the host's plan of lod under pose (plan_warp over LodViewPoints, as the frame
// renderer plans): on llvmpipe, whose doubles are IEEE's, bit for bit; elsewhere within a
// float step or two.
inline void expect_plan_values_are_the_hosts(const FrameBackend& gl, const Lod& lod, const Display& d, const RenderSettings& s,
                                             const PointPose& pose, const std::string& what) {
  const GlPlanValues got = gl_warp_plan_values(gl);
  const LodViewPoints points(lod, d, s.supersample, s.lod.view, pose);
  const WarpPlan plan = plan_warp(points, d, s);
  const auto [q_min, q_max] = points.depth_range();
  EXPECT_TRUE(got.on_gpu) << what;
  const float want[3] = {q_min, q_max, plan.g.q_background}, have[3] = {got.q_min, got.q_max, got.q_background};
  const bool exact = context()->info().renderer.find("llvmpipe") != std::string::npos;
  for (int k = 0; k < 3; ++k) {
    if (exact) {
      EXPECT_EQ(std::bit_cast<std::uint32_t>(have[k]), std::bit_cast<std::uint32_t>(want[k]))
          << what << ": value " << k << " (q_min, q_max, q_background) " << have[k] << " on the GPU, " << want[k]
          << " on the host";
    } else {
      EXPECT_NEAR(have[k], want[k], 4e-7 * std::fabs(want[k]) + 1e-12) << what << ": value " << k;
    }
  }
  EXPECT_EQ(got.guard.x, plan.guard.x) << what;
  EXPECT_EQ(got.guard.y, plan.guard.y) << what;
}

// Every view of the grid that a and b kept (FrameRenderer's keep_views), compared: the worst
// SSIM of their luma, how many are bit-identical, of how many.
struct ViewsCompared {
  double worst = 1.0;
  std::size_t identical = 0, views = 0;
};
inline ViewsCompared compare_views(const FrameRenderer& a, const FrameRenderer& b, const Display& d) {
  ViewsCompared c;
  for (int y = 0; y < d.views_y(); ++y)
    for (int x = 0; x < d.views_x(); ++x) {
      const auto p = a.views().view({x, y}), q = b.views().view({x, y});
      c.worst = std::min(c.worst, ssim(luma(p), luma(q), d.lenses_x(), d.lenses_y()));
      c.identical += std::equal(p.begin(), p.end(), q.begin());
      ++c.views;
    }
  return c;
}

}  // namespace px::test
