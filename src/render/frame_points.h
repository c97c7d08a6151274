// The points of one frame as the renderers splat them: the display-space cloud prepared
// whole, or its level of detail (lod/lod.h) with each view's own selection, built by the
// stream's LodPolicy (lod/lod_view.h). FrameRenderer keeps one per frame.
#pragma once

#include <functional>
#include <memory>
#include <optional>

#include "core/point_cloud.h"
#include "core/stage_timer.h"
#include "display/display.h"
#include "lod/lod.h"
#include "lod/lod_view.h"
#include "splat/view_points.h"

namespace px {

// A level of detail built on a backend's device (FrameBackend::build_lod_on_device), or null.
using DeviceLodBuild = std::function<const Lod*(const PointCloud&, const LodBuildOptions&)>;

class FramePoints {
 public:
  // cloud: display-space, with colour, and radius unless the level of detail is enabled
  // (then only the levels the display shows are built, lod.h); kept by reference only while
  // building.
  // Timed into timer as "lod" (the hierarchy) and "prepare" (full resolution only; LOD
  // levels are prepared by the first view that needs them, inside the splat stages).
  // builder (optional): keeps the LOD's memory from frame to frame; the LOD it builds
  // lives in it, until its next build. pose: how the camera sees the points (splat.h).
  // device (optional): builds per-frame levels on the backend's device where it can (null:
  // the host builds them), timed as "lod" too.
  FramePoints(const PointCloud& cloud, const Display& d, int supersample, const LodPolicy& lod, StageTimer& timer,
              LodBuilder* builder = nullptr, const PointPose& pose = {}, const DeviceLodBuild& device = {});
  // From a level of detail built elsewhere (lod outlives this).
  FramePoints(const Lod& lod, const Display& d, int supersample, const LodPolicy& options);
  FramePoints(const FramePoints&) = delete;
  FramePoints& operator=(const FramePoints&) = delete;

  const ViewPoints& points() const { return *view_points_; }
  const Lod* lod() const { return lod_; }
  const PointPose& pose() const { return pose_; }

  // The same points seen under another pose (the camera moved): the level of detail is kept,
  // its levels prepared again as views select them; without one, cloud (the points this was
  // made from) is prepared again, timed as "prepare".
  void set_pose(const PointCloud& cloud, const PointPose& pose, StageTimer& timer);

 private:
  Display d_;
  int supersample_ = 1;
  LodSelection view_;
  PointPose pose_;
  SplatPoints all_;
  std::optional<Lod> own_lod_;
  const Lod* lod_ = nullptr;
  std::unique_ptr<ViewPoints> view_points_;
};

}  // namespace px
