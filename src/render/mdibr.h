// The warping methods' frame stages on the CPU (MDIBR and its baselines: method.h): the
// reference views splatted with colour and depth, two separable 1-D warping passes to every
// view of the grid, hole filling, the box filter (docs/mdibr.md sec. 1), as the frame's
// WarpPlan (warp_plan.h) has them. FrameRenderer (frame_renderer.h) runs them for a stream
// of frames; this is the stage itself, for one list of views.
//
// Per frame:  the references (S x S subsamples per view pixel; Corner order, or one at the
//   grid's centre for dibr) ->
//   per view column a:  horizontal pass  TL + TR -> V_u(a),  BL + BR -> V_d(a)
//   per view (a, b):    vertical pass    V_u(a) + V_d(a) -> V(a, b); fill holes;
//                       box-filter S x S -> the view (anti-aliased like MVR)
// Columns run in parallel; only two intermediate images per column are ever held.
// At fast quality (render_settings.h) the passes run at the view's own resolution instead,
// with exact area weights from the references (warp/area_warp.h), and there is no box
// filter: the intermediate images hold S samples per pixel along the columns only, in two
// layers.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "core/stage_timer.h"
#include "display/display.h"
#include "holes/holes.h"
#include "render/render_settings.h"
#include "render/warp_plan.h"
#include "splat/splat.h"
#include "splat/view_points.h"

namespace px {

// What a warped frame leaves for the next one: every view's depth at view resolution
// (view v at [v.index(nx) * L_x * L_y]): the farthest surface under each pixel, +inf
// where it shows only background, NaN where it was a hole before filling; and the frame's
// references, where hole filling looks for what an object that has moved hid.
struct PreviousFrame {
  std::vector<float> depth;
  std::vector<ReferenceView> refs;
  bool empty() const { return depth.empty(); }
};

// Receives each finished view (L_x * L_y colour and depth as in PreviousFrame). Called
// from worker threads, for different views concurrently.
using ViewSink = std::function<void(ViewId, std::span<const Rgba8> color, std::span<const float> depth)>;

// What a stream of warped frames keeps from one frame to the next, so that frames after the
// first allocate nothing: per-thread warp, hole-filling and filter scratch, the reference
// splat targets. One per stream; not for two frames at once.
class WarpWorkspace {
 public:
  WarpWorkspace();
  ~WarpWorkspace();
  WarpWorkspace(WarpWorkspace&&) noexcept;
  WarpWorkspace& operator=(WarpWorkspace&&) noexcept;
  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

// Renders the given views (all views when `views` is empty) by settings.method, a warping
// method (not Mvr), as plan (plan_warp(points, d, settings)) has it: at high quality or by
// the area warp, two paths over the one walk. points: prepared with settings.supersample
// (AllPoints, or LodViewPoints). prev: the previous frame's depths and references, or empty on a first
// frame; refs_out (if not null) receives this frame's references (splatted into its
// buffers, which it may keep from an earlier frame). Stage times (wall clock, split by the
// threads' time per stage) go to timer as "references", "warp_horizontal", "warp_vertical",
// "fill_holes", "resolve" (the box filter and the sink). Views are finished in blocks of
// adjacent columns, row after row within a block. workspace: scratch kept between calls
// (null: a temporary one).
WarpStats render_warped_views(const ViewPoints& points, const Display& d, const RenderSettings& settings, const WarpPlan& plan,
                              std::span<const ViewId> views, const PreviousFrame& prev, const ViewSink& sink,
                              StageTimer& timer, std::vector<ReferenceView>* refs_out = nullptr,
                              WarpWorkspace* workspace = nullptr);

}  // namespace px
