// MVR (multiple viewpoint rendering): every view of the grid splatted directly from the
// points, the ground truth every other method is scored by. FrameRenderer
// (frame_renderer.h) runs it for a stream of frames; this is the stage itself, for one list
// of views.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <span>

#include "core/point_cloud.h"
#include "display/display.h"
#include "render/render_settings.h"
#include "render/sinks.h"
#include "splat/splat.h"
#include "splat/view_points.h"

namespace px {

// What MVR keeps from one call to the next (per-thread splat targets and selections), so
// that a stream of frames allocates nothing once it has settled. One per stream; not for
// two calls at once.
class MvrWorkspace {
 public:
  MvrWorkspace();
  ~MvrWorkspace();
  MvrWorkspace(MvrWorkspace&&) noexcept;
  MvrWorkspace& operator=(MvrWorkspace&&) noexcept;
  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

// Splats the listed views (in parallel; deterministic: the same output whatever the thread
// count), each handed to sink as it is finished (views of one row are splatted in batches).
// points: prepared with settings.supersample (AllPoints, LodViewPoints). Returns the points
// splatted, summed over the views. workspace: scratch kept between calls (null: a temporary one).
std::size_t render_mvr_views(const ViewPoints& points, const Display& d, const RenderSettings& settings,
                             std::span<const ViewId> views, const ColorSink& sink, MvrWorkspace* workspace = nullptr,
                             const Progress& progress = {});

}  // namespace px
