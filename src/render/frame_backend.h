// A second implementation of the frame's stages behind FrameRenderer (the GPU: src/gl,
// docs/gpu.md). The frame renderer keeps everything else (the level of detail, each view's
// selection of points, the warp plan, the report); a backend runs every method's stages (MVR's
// splat and resolve; the warping methods' references, passes, hole filling and resolve, by
// the plan; PRR's voxels and retrace) and the interleave on its own device and keeps the EIA there, read back only when
// asked. This header needs no GL: the CPU backend is FrameRenderer itself and never creates
// one.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "core/image.h"
#include "core/stage_timer.h"
#include "display/display.h"
#include "interleave/interleave.h"
#include "lod/lod.h"
#include "lod/lod_view.h"
#include "render/prr.h"
#include "render/render_settings.h"
#include "render/sinks.h"
#include "render/warp_plan.h"
#include "splat/view_points.h"

namespace px {

struct SceneMotion;  // scene/scene.h

// The stages a backend runs on its device, each timed on the device's clock (gl/resources.h
// GpuStageClock: timestamp queries): with a backend, a frame's other stages (the source's,
// "lod", "pose", "select", "upload", "tables", "interleave") are the host's. bench sums these as the device's
// time a frame. PRR's on the device are "prr_bin" and "prr_retrace" (the CPU's "voxels" and
// "retrace" stay the host's); its table ("table") is built on the host.
inline bool device_stage(std::string_view stage) {
  for (std::string_view s : {"prepare_levels", "splat", "references", "warp_horizontal", "warp_vertical", "fill_holes", "resolve",
                             "prr_bin", "prr_retrace", "gpu_select"})
    if (stage == s) return true;
  return false;
}

// One call of a backend: the frame's points and the views to render from them, where the
// results go, and (a warping method) the plan the frontend made for them.
struct FrameJob {
  const ViewPoints& points;  // prepared with settings.supersample
  const Display& d;
  const RenderSettings& settings;
  std::span<const ViewId> views;
  // Each view written under its lenses into the backend's EIA (panel-sized; the pixels under
  // no whole lens are the background).
  bool to_eia = false;
  const ColorSink* sink = nullptr;  // each view's colours read back, on the calling thread; or none
  StageTimer& stages;               // the device's stages, timed on its clock
  const Progress& progress;         // after each batch of views (may be empty)
  // A warping method's: plan_warp(points, d, settings). use_previous: fill holes from the
  // previous frame the backend kept (the last call with keep); keep: this frame becomes that
  // previous frame (its references and every view's depth stay on the device; views must then
  // be the whole grid).
  const WarpPlan* plan = nullptr;
  bool use_previous = false;
  bool keep = false;
  // Which points these are, whatever the pose: the same nonzero version as an earlier job's
  // means the same cloud (or level of detail), so a backend may keep what it uploaded of it
  // and apply only a new pose (0: never the same). pose: how the camera sees them (splat.h;
  // job.points was prepared, or a level of detail's levels are to be, under it).
  std::uint64_t points_version = 0;
  PointPose pose;
};

// An EIA a backend left on its device for a consumer that shares the device's objects: with
// the GL backend, a window whose context shares the backend's (gl/share_group.h;
// parallax view). buffer names a GL buffer object of width x height RGBA8 pixels (Rgba8's
// bytes, R first), rows from the top, whose frame the device has finished. The backend writes
// no later frame into it while a copy of the handle lives.
struct DeviceEia {
  unsigned buffer = 0;
  int width = 0, height = 0;
};

// The points a backend's render_mvr splatted, summed over the views: counted on the host, or
// left on its device (on_device: points is 0) to be read back only when asked for
// (FrameBackend::read_points_splatted).
struct SplatCount {
  std::size_t points = 0;
  bool on_device = false;
};

class FrameBackend {
 public:
  virtual ~FrameBackend() = default;
  virtual const char* name() const = 0;  // as --backend names it: "gl"
  // Whether it renders frames of these settings (the method, and for the warping methods
  // their quality).
  virtual bool supports(const RenderSettings& settings) const = 0;

  // MVR of job.views (render_mvr_views' contract). Returns the points splatted, summed over
  // the views (or that they stay on the device).
  virtual SplatCount render_mvr(const FrameJob& job) = 0;
  // A warping method by *job.plan (render_warped_views' contract): the references, both
  // passes, hole filling and the resolve on the device. Returns the holes and the points
  // splatted into the references (or that either stays on the device).
  virtual WarpStats render_warped(const FrameJob& job) = 0;
  // PRR of job.views (render_prr_views' contract; with to_eia, render_prr_eia's EIA) with the
  // table of workspace, which it builds or grows on the host as the CPU does. Returns the points
  // binned, or nullopt where they stay on the device with the voxels occupied (read_prr_counts).
  virtual std::optional<std::size_t> render_prr(const FrameJob& job, const PrrOptions& options, PrrWorkspace& workspace) = 0;
  // The points binned and the voxels occupied of the last render_prr that left them on the
  // device (runs: 0, the device counts none), read back; before the next render_prr.
  virtual PrrStats read_prr_counts() { return {}; }
  // Every view's depth of the frame last kept by render_warped (PreviousFrame::depth's
  // layout), read back into depth (resized).
  virtual void read_view_depths(const Display& d, std::vector<float>& depth) = 0;
  // The hole counts of the last render_warped that left them on the device
  // (WarpStats::holes_on_device), read back; before the next render_warped.
  virtual HoleStats read_hole_counts() { return {}; }
  // The points splatted by the last render that left them on the device (SplatCount::on_device,
  // WarpStats::splatted_on_device, render_prr's nullopt: its points binned), read back; before
  // the next render.
  virtual std::size_t read_points_splatted() { return 0; }
  // The EIA of the last render with to_eia, read back into eia (panel-sized).
  virtual void read_eia(Image<Rgba8>& eia) = 0;
  // The EIA of the last render with to_eia where it stays, for a consumer that shares the
  // device's objects (nothing read back), or null when this backend cannot share it (made
  // without a share group).
  virtual std::shared_ptr<const DeviceEia> shared_eia() const { return nullptr; }
  // The level of detail of points that change every frame (LodMethod::Sort without level 0:
  // lod_build_options' per-frame levels) built on the device, its points kept there for this
  // frame's render, or null where the host is to build it (the default; the GL backend's
  // with PARALLAX_GL_GPU_LOD=1, gl/gpu_lod.h). The Lod holds what the views choose and cull
  // from (cell edges, chunk ranges, radii and bounds), its level points empty; valid until
  // the next call.
  virtual const Lod* build_lod_on_device(const PointCloud&, const LodBuildOptions&) { return nullptr; }
  // Whether build_moved_lod_on_device moves the animated default scene on the device (the GL
  // backend's with PARALLAX_GL_GPU_LOD=1, unless PARALLAX_GL_GPU_MOTION=0): FramePlacer then
  // hands out its frames unmoved (PlacedFrame::motion).
  virtual bool moves_scene_on_device() const { return false; }
  // The default scene's frame `motion` moved on the device (scene/scene.h SceneMotion; placed:
  // a frame of it as FramePlacer placed it, whose still coordinates, radii and colours every
  // frame keeps) and its per-frame levels built there as build_lod_on_device builds them, the
  // finest cell finest.cell(the moved points' largest z) (lod_build_options' rule, evaluated
  // on the device from the bounds it reduces there), or null where the host is to move the
  // parts (the default).
  virtual const Lod* build_moved_lod_on_device(const SceneMotion&, const PointCloud&, const LodBuildOptions&,
                                               const FinestCellRule& /*finest*/) {
    return nullptr;
  }
};

// Makes the backend a frame renderer of settings renders on (null: the CPU), or says in one
// line why it cannot (no GL 4.5, buffers beyond the driver's limits). For every consumer that
// makes renderers: evaluate() (several), LiveRenderer (on its own thread), the commands.
using BackendFactory = std::function<StatusOr<std::unique_ptr<FrameBackend>>(const RenderSettings&)>;

}  // namespace px
