// The points of one frame as the renderers splat them: the display-space cloud prepared
// whole, or its level of detail (lod/lod.h) with each view's own selection.
#pragma once

#include <memory>
#include <optional>

#include "core/point_cloud.h"
#include "core/stage_timer.h"
#include "display/display.h"
#include "lod/lod.h"
#include "lod/lod_view.h"
#include "splat/view_points.h"

namespace px {

struct LodOptions {
  bool enabled = true;
  LodSettings view;  // tolerance and budget per view
  LodMethod method = LodMethod::Octree;
  // false: the whole hierarchy (a still cloud, built once). true: only the levels the
  // display can use (coarser than the tolerance at the scene's nearest point), for point
  // sets that change every frame. Hash always builds this way.
  bool per_frame = false;
};

class FramePoints {
 public:
  // cloud: display-space, with radius and colour; kept by reference only while building.
  // Timed into timer as "lod" (the hierarchy) and "prepare" (full resolution only; LOD
  // levels are prepared by the first view that needs them, inside the splat stages).
  // builder (optional): keeps the LOD's memory from frame to frame; the LOD it builds
  // lives in it, until its next build.
  FramePoints(const PointCloud& cloud, const Display& d, int supersample, const LodOptions& lod, StageTimer& timer,
              LodBuilder* builder = nullptr);
  FramePoints(const FramePoints&) = delete;
  FramePoints& operator=(const FramePoints&) = delete;

  const ViewPoints& points() const { return *view_points_; }
  const Lod* lod() const { return lod_; }

 private:
  SplatPoints all_;
  std::optional<Lod> own_lod_;
  const Lod* lod_ = nullptr;
  std::unique_ptr<ViewPoints> view_points_;
};

// The finest cell edge a display can show of a cloud at this tolerance: tolerance_px view
// pixels at the cloud's nearest point (largest magnification). The octree's cells are that
// or the next smaller power of two of its cube, the level every view would choose.
float finest_useful_cell(const PointCloud& cloud, const Display& d, double tolerance_px);

}  // namespace px
