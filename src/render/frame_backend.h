// A second implementation of the frame's stages behind FrameRenderer (the GPU: src/gl,
// docs/gpu.md). The frame renderer keeps everything else (the level of detail, each view's
// selection of points, the report); a backend splats, resolves and interleaves on its own
// device and keeps the EIA there, read back only when asked. This header needs no GL: the
// CPU backend is FrameRenderer itself and never creates one.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <span>

#include "core/image.h"
#include "core/stage_timer.h"
#include "display/display.h"
#include "interleave/interleave.h"
#include "render/mvr.h"
#include "render/render_settings.h"
#include "splat/view_points.h"

namespace px {

class FrameBackend {
 public:
  virtual ~FrameBackend() = default;
  virtual const char* name() const = 0;  // as --backend names it: "gl"
  virtual bool supports(Method m) const = 0;

  // MVR of `views` (render_mvr_views' contract: points prepared with settings.supersample).
  // to_eia: each view is written under its lenses into the backend's EIA (panel-sized; the
  // pixels under no whole lens are the background). sink (may be null): each view's colours
  // read back (L_x * L_y, row-major), on the calling thread. Stages timed into stages;
  // progress (may be empty) after each batch of views. Returns the points splatted, summed
  // over the views.
  virtual std::size_t render_mvr(const ViewPoints& points, const Display& d, const RenderSettings& settings,
                                 std::span<const ViewId> views, bool to_eia, const ColorSink* sink,
                                 StageTimer& stages, const Progress& progress) = 0;
  // The EIA of the last render_mvr with to_eia, read back into eia (panel-sized).
  virtual void read_eia(Image<Rgba8>& eia) = 0;
};

// Makes a backend for a frame renderer of settings.method (null: the CPU). For consumers
// that make several renderers (evaluate()); it is asked only for methods it was checked for.
using BackendFactory = std::function<std::unique_ptr<FrameBackend>(const RenderSettings&)>;

}  // namespace px
