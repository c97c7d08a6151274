#include "render/frame_points.h"

#include <algorithm>

namespace px {

FramePoints::FramePoints(const PointCloud& cloud, const Display& d, int supersample, const LodPolicy& lod,
                         StageTimer& timer, LodBuilder* builder, const PointPose& pose, const DeviceLodBuild& device)
    : d_(d), supersample_(supersample), view_(lod.view), pose_(pose) {
  if (!lod.enabled || cloud.size() == 0) {
    set_pose(cloud, pose, timer);
    return;
  }
  timer.time("lod", [&] {
    // The cloud's bounds once, on TBB's threads, for both the finest cell and the grid (a
    // frame's points: the panel's, every frame), inside the stage.
    const Bounds known = bounds_in_parallel(cloud);
    const LodBuildOptions build = lod_build_options(cloud, d, lod, &known);
    if (device && lod.per_frame && build.method == LodMethod::Sort && !build.keep_input && (lod_ = device(cloud, build))) return;
    if (builder) {
      lod_ = &builder->build(cloud, build);
      if (!lod.per_frame) builder->release_scratch();  // built once
    } else {
      own_lod_ = build_lod(cloud, build);
      lod_ = &*own_lod_;
    }
  });
  view_points_ = std::make_unique<LodViewPoints>(*lod_, d, supersample, lod.view, pose);
}

FramePoints::FramePoints(const Lod& lod, const Display& d, int supersample, const LodPolicy& options)
    : d_(d), supersample_(supersample), view_(options.view), lod_(&lod) {
  view_points_ = std::make_unique<LodViewPoints>(lod, d, supersample, options.view);
}

void FramePoints::set_pose(const PointCloud& cloud, const PointPose& pose, StageTimer& timer) {
  pose_ = pose;
  view_points_.reset();  // (before what it points to is replaced)
  if (lod_) {
    // (the chunks' reach under the pose: the host's work a frame of a turned still cloud)
    timer.time("pose", [&] { view_points_ = std::make_unique<LodViewPoints>(*lod_, d_, supersample_, view_, pose); });
    return;
  }
  all_ = timer.time("prepare", [&] { return prepare_splat_points(cloud, d_, supersample_, false, pose); });
  view_points_ = std::make_unique<AllPoints>(all_);
}

}  // namespace px
