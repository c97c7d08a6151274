// MDIBR's frame stages: the reference views splatted with colour and depth, two separable
// 1-D warping passes to every view of the grid, hole filling, the box filter
// (docs/mdibr.md sec. 1). FrameRenderer (frame_renderer.h) runs them for a stream of frames;
// this is the stage itself, for one list of views.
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

struct WarpStats {
  HoleStats holes;
  std::size_t points_splatted = 0;  // over the references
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

// Whether settings warp by the area warp (fast quality at a reference scale above 1, any
// warping method but mdibr-paper, which point-samples), on either backend.
bool uses_area_warp(const RenderSettings& settings);

// The numbers a warping method's frame is warped with at S x the view size (high quality; the
// area warp: S = 1), one source for the CPU stages and the GL backend (src/gl), so both warp alike.
struct WarpGeometry {
  int W = 0, H = 0;        // the references and targets, subpixels: L_x S x L_y S
  float kx = 0, ky = 0;    // subpixels per metre on the ZPP
  float join = 0;          // neighbouring samples within this depth are one surface (metres)
  float q_background = 0;  // the background plane: just behind the farthest point
};
WarpGeometry warp_geometry(const ViewPoints& points, const Display& d, int S);

// View pixels each reference carries beyond its view's frame on each side (its guard band):
// as far as the farthest (or nearest) point moves between the first and the last view of
// the grid, at most a quarter of the view each way. Without it, what a top reference's frame
// crops (the top of a backdrop) reaches the views below only from the bottom references, and
// is lost where something hides it there.
Margin reference_margin(const ViewPoints& points, const Display& d);

// A pass's sources for a target at slope s (s_x for the horizontal pass, s_y for the
// vertical): source a at slope s_a, b (when has_b) at s_b; k subpixels per metre, flipped
// (-k: rows grow downwards while s_y falls) for the vertical pass. weight_b: b's share
// where both see one surface, 0 without b or where a and b coincide.
struct PassSources {
  float shift_a = 0, shift_b = 0, weight_b = 0;
};
PassSources pass_sources(double s, double s_a, bool has_b, double s_b, float k, bool vertical);

// Renders the given views (all views when `views` is empty) by settings.method, a warping
// method (not Mvr). points: prepared with settings.supersample (AllPoints, or
// LodViewPoints). prev: the previous frame's depths and references, or empty on a first
// frame; refs_out (if not null) receives this frame's references (splatted into its
// buffers, which it may keep from an earlier frame). Stage times (wall clock, split by the
// threads' time per stage) go to timer as "references", "warp_horizontal", "warp_vertical",
// "fill_holes", "resolve" (the box filter and the sink). Views are finished in blocks of
// adjacent columns, row after row within a block. workspace: scratch kept between calls
// (null: a temporary one).
WarpStats render_warped_views(const ViewPoints& points, const Display& d, const RenderSettings& settings,
                              std::span<const ViewId> views, const PreviousFrame& prev, const ViewSink& sink,
                              StageTimer& timer, std::vector<ReferenceView>* refs_out = nullptr,
                              WarpWorkspace* workspace = nullptr);

}  // namespace px
