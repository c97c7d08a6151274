// MDIBR: the four corner reference views splatted with colour and depth, two separable
// 1-D warping passes to every view of the grid, hole filling, and the baselines that the
// evaluation compares it with (shared/design/mdibr.md sec. 3-5).
//
// Per frame:  4 references (S x S subsamples per view pixel) ->
//   per view column a:  horizontal pass  UL + UR -> V_u(a),  DL + DR -> V_d(a)
//   per view (a, b):    vertical pass    V_u(a) + V_d(a) -> V(a, b); fill holes;
//                       box-filter S x S -> the view (anti-aliased like MVR)
// Columns run in parallel; only two intermediate images per column are ever held.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/stage_timer.h"
#include "display/display.h"
#include "holes/holes.h"
#include "interleave/interleave.h"
#include "splat/splat.h"
#include "splat/view_points.h"

namespace px {

enum class Method {
  Mvr,           // every view splatted directly (the ground truth)
  Mdibr,         // four corner references, two-pass warp, hole filling
  MdibrNoHoles,  // the same without hole filling (holes show the background)
  Dibr,          // one reference at the grid's centre (slope 0, 0), warp and hole filling
  MdibrPaper,    // MDIBR as the paper warps: floor()-truncated shifts, no surface joining
};
const char* method_name(Method m);
bool parse_method(const std::string& s, Method& out);

struct WarpSettings {
  int ref_scale = 4;                      // S: references and warps at S x the view size
  Rgba8 background = pack_rgba(0, 0, 0);
};

// What a warped frame leaves for the next one: every view's depth at view resolution
// (view (a, b) at [(b * nx + a) * L_x * L_y]): the farthest surface under each pixel, +inf
// where it shows only background, NaN where it was a hole before filling; and the frame's
// references, where hole filling looks for what an object that has moved hid.
struct PreviousFrame {
  std::vector<float> depth;
  std::vector<ReferenceView> refs;
  bool empty() const { return depth.empty(); }
};

struct WarpStats {
  HoleStats holes;
  double ms_references = 0, ms_horizontal = 0, ms_vertical = 0, ms_fill = 0, ms_resolve = 0;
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

// Renders the given views (all views when `views` is empty) by a warping method (not Mvr).
// points: prepared with settings.ref_scale (AllPoints, or LodViewPoints). prev: the previous frame's
// depths and references, or empty on a first frame; refs_out (if not null) receives this
// frame's references (splatted into its buffers, which it may keep from an earlier frame).
// Stage times (wall clock, split by the threads' time per stage) go to timer as
// "references", "warp_horizontal", "warp_vertical", "fill_holes", "resolve" (the box
// filter and the sink).
// Views are finished in blocks of adjacent columns, row after row within a block.
// workspace: scratch kept between calls (null: a temporary one).
WarpStats render_warped_views(const ViewPoints& points, const Display& d, Method method, const WarpSettings& settings,
                              std::span<const ViewId> views, const PreviousFrame& prev, const ViewSink& sink,
                              StageTimer& timer, std::vector<ReferenceView>* refs_out = nullptr,
                              WarpWorkspace* workspace = nullptr);

// A whole warped frame: the EIA (and the ViewSet when kept); next receives this frame's
// depths and references.
struct WarpedFrame {
  ViewSet views;  // empty unless kept
  Image<Rgba8> eia;
  WarpStats stats;  // stats.points_splatted: over the references
};
// Every finished view is written straight under its lenses (the stage "interleave" is
// only the margin outside whole lenses), so without keep_views no view is stored beyond
// the one each thread is filtering. f and workspace are reused from frame to frame: in a
// steady stream (same display) nothing is allocated.
void render_warped_frame(const ViewPoints& points, const Display& d, Method method, const WarpSettings& settings,
                         const PreviousFrame& prev, PreviousFrame* next, StageTimer& timer, bool keep_views,
                         WarpWorkspace& workspace, WarpedFrame& f);
// The same with the views kept, into a new frame.
WarpedFrame render_warped_frame(const ViewPoints& points, const Display& d, Method method, const WarpSettings& settings,
                                const PreviousFrame& prev, PreviousFrame* next, StageTimer& timer);

}  // namespace px
