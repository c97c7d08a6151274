// The frame renderer: one object per stream of frames, for every consumer of frames (the
// commands, a window, a network client). It owns what a stream keeps from frame to frame
// (the display, the settings, the level-of-detail builder, the stages' workspaces, the
// previous frame that hole filling reads, the EIA and, when asked, the views) and renders
// one frame from a frame's points by the method the settings name (docs/architecture.md).
//
//   FrameSource (source/) -> display-space points -> FrameRenderer::render() -> EIA (+ views)
//
// Whatever the method, every finished view is written straight under its lenses (the EIA is
// written once, in place; the stage "interleave" is only the margin under no whole lens), and
// a steady stream (same display, a still cloud) allocates nothing after its first frames.
#pragma once

#include <chrono>
#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <type_traits>

#include "core/image.h"
#include "core/point_cloud.h"
#include "core/stage_timer.h"
#include "core/status.h"
#include "display/display.h"
#include "holes/holes.h"
#include "interleave/interleave.h"
#include "lod/lod.h"
#include "render/frame_backend.h"
#include "render/mvr.h"
#include "render/render_settings.h"
#include "warp/warp.h"

namespace px {

struct SceneMotion;  // scene/scene.h

// A count a frame made: the CPU's as it counted it, or a backend's left on its device and
// read back by Read the first time it is asked for (has_value() alone reads nothing), on the
// renderer's thread while it lives and before its next frame, so a frame nobody asks about
// reads nothing back. A copy holds what was read by then: one made before it was asked for
// holds none (LiveRenderer's frames for the window, which shows no count left on the GPU,
// read none back).
template <typename T, T (FrameBackend::*Read)()>
class FrameCount {
 public:
  FrameCount() = default;
  explicit FrameCount(const T& v) : value_(v) {}
  FrameCount(const FrameCount& o) : value_(o.value_) {}
  FrameCount& operator=(const FrameCount& o) { return set(o.value_); }
  FrameCount& operator=(const T& v) { return set(v); }
  void reset() { set(std::nullopt); }
  void on_device(FrameBackend* backend) {  // the backend's last render's, not read yet
    set(std::nullopt);
    device_ = backend;
  }
  bool has_value() const { return value_.has_value() || device_ != nullptr; }
  explicit operator bool() const { return has_value(); }
  const T& operator*() const { return get(); }
  const T* operator->() const { return &get(); }
  const T& value() const { return get(); }  // (std::optional's, without its throw: has_value() asserted)
  // A number reads as one; a struct as std::optional's (empty where none was counted).
  operator const T&() const
    requires std::is_arithmetic_v<T>
  {
    return get();
  }
  operator std::optional<T>() const
    requires(!std::is_arithmetic_v<T>)
  {
    return has_value() ? std::optional<T>(get()) : std::nullopt;
  }

 private:
  FrameCount& set(const std::optional<T>& v) {
    value_ = v;
    device_ = nullptr;
    return *this;
  }
  const T& get() const {
    PX_ASSERT(has_value());
    if (device_) {
      value_ = (device_->*Read)();
      device_ = nullptr;
    }
    return *value_;
  }
  mutable std::optional<T> value_;
  mutable FrameBackend* device_ = nullptr;
};

// A warped frame's hole counts (WarpStats::holes_on_device).
using FrameHoles = FrameCount<HoleStats, &FrameBackend::read_hole_counts>;
// The points splatted, summed over the views (MVR) or the references (warping), PRR's binned
// once (SplatCount::on_device, WarpStats::splatted_on_device, render_prr's nullopt).
using FrameSplatted = FrameCount<std::size_t, &FrameBackend::read_points_splatted>;
// PRR's counts: the points binned, the voxels occupied and (the CPU's) the runs retraced
// (render_prr's nullopt).
using FramePrr = FrameCount<PrrStats, &FrameBackend::read_prr_counts>;

// What one frame did, the same for every method: render, bench and eval write their JSON
// from it with the same keys.
struct FrameReport {
  std::size_t points = 0;           // in the frame's cloud
  FrameSplatted points_splatted{0};  // summed over the views (MVR) or the references (warping); PRR: binned once
  // The stages that made the frame's points (as the caller passed them), then the
  // renderer's: "lod" or "prepare", "interleave", then "splat" (MVR), "references",
  // "warp_horizontal", "warp_vertical", "fill_holes", "resolve" (warping methods), or "table"
  // (when it is built), "voxels", "retrace" (PRR).
  StageTimer stages;
  FrameHoles holes;                // the warping methods'
  FramePrr prr;                    // PRR's: the points binned, the voxels occupied and (the CPU's) the runs retraced
  const Lod* lod = nullptr;        // the level of detail splatted (null: every point); until the next frame
  double ms = 0;                   // the renderer's own wall time, without the caller's stages
};

class FrameRenderer {
 public:
  // keep_views: also keep every view of each frame (views()), e.g. to save some.
  // backend: where the stages run (null: here, on the CPU); it must support the method
  // (FrameBackend::supports). With one, the EIA stays on its device until eia() reads it.
  FrameRenderer(const Display& d, const RenderSettings& settings, bool keep_views = false,
                std::unique_ptr<FrameBackend> backend = nullptr);
  ~FrameRenderer();
  FrameRenderer(const FrameRenderer&) = delete;
  FrameRenderer& operator=(const FrameRenderer&) = delete;

  // Renders the stream's next frame from display-space points with radius and colour: the
  // EIA, every view when kept, and what the next frame's hole filling needs. changed:
  // false when cloud holds the same points as the previous frame (a still cloud): its level
  // of detail and prepared points are reused. source_stages: how the points were made
  // (load, fit, ...), put first in the report. The cloud is read only during the call.
  // pose: the camera's motion (splat.h PointPose): a still cloud seen under a new pose keeps
  // its level of detail (changed false), only its points are prepared again.
  // motion (set): cloud is a frame of the animated default scene as FramePlacer placed it,
  // not moved to this frame (PlacedFrame::motion): the backend moves it on its device and
  // builds its level of detail there (FrameBackend::build_moved_lod_on_device), or where it
  // does not, it is moved here (timed as "motion") and rendered as any cloud.
  const FrameReport& render(const PointCloud& cloud, bool changed = true, const StageTimer* source_stages = nullptr,
                            const PointPose& pose = {}, const SceneMotion* motion = nullptr);
  // Whether the backend moves the default scene on its device (FramePlacer::move_on_device).
  bool moves_scene_on_device() const;
  // The same from a level of detail built elsewhere (out of core, or read from a cache:
  // source/large_scan.h), which must outlive the renderer's use of it; input_points: the
  // points it was built from, for the report. The settings' level of detail must be enabled.
  // pose: as above (a new pose prepares the levels again, the level of detail kept).
  const FrameReport& render(const Lod& lod, std::size_t input_points, const StageTimer* source_stages = nullptr,
                            const PointPose& pose = {});

  // Renders only `views` of one frame, each handed to sink from a worker thread as it is
  // finished, as a first frame: no EIA, and the stream's previous frame is neither used nor
  // replaced. For evaluation over a sample of the grid.
  const FrameReport& render_views(const PointCloud& cloud, std::span<const ViewId> views, const ColorSink& sink,
                                  bool changed = true);
  // The same from a level of detail made elsewhere (a COPC file's levels: source/copc_levels.h),
  // as render(const Lod&, ...) renders one; the settings' level of detail must be enabled.
  const FrameReport& render_views(const Lod& lod, std::size_t input_points, std::span<const ViewId> views, const ColorSink& sink);

  // Views finished so far in a frame: MVR's on the CPU (called from worker threads), every
  // method's with a backend (after each batch of views, on the calling thread).
  void set_progress(Progress progress);
  // The next frame is a first frame: nothing to fill holes from.
  void reset();

  const Display& display() const;
  const RenderSettings& settings() const;
  // The last frame's EIA (with a backend: read back from its device on the first call after
  // a frame).
  const Image<Rgba8>& eia() const;
  const ViewSet& views() const;  // empty unless kept
  const FrameReport& report() const;
  // What the last frame left for the next one's hole filling (warping methods): its
  // references (Corner order, or dibr's one) and every view's depth at view resolution (view
  // v at [v.index(nx) * L_x * L_y]; +inf: background only, NaN: a filled hole). With a
  // backend the references stay on its device (empty here) and the depths are read back
  // on the first call after a frame.
  std::span<const ReferenceView> references() const;
  std::span<const float> view_depths() const;

 private:
  const FrameReport& render_started(std::chrono::steady_clock::time_point t0);  // after the points are set
  const FrameReport& render_views_started(std::chrono::steady_clock::time_point t0, std::span<const ViewId> views,
                                          const ColorSink& sink);  // render_views, after the points are set
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace px
