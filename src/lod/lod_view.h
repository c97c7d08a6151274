// The level of detail each view of a display needs (lod.h builds the hierarchy).
//
// Every camera of the array shares the ZPP as its image plane, so a point's magnification
// m = D / (D - Z) is the same in every view: a cell of edge h projects to h m L_x / W_zpp
// view pixels. Per view: the chunks outside its frustum (its part of the ZPP and the margin a
// reference carries, widened by the splat radius) are culled; of the rest, the coarsest level whose cells project to at
// most `tolerance_px` view pixels at the nearest visible chunk is chosen; with a point
// budget, coarser levels are taken until the view's points fit it (or none is coarser).
#pragma once

#include <cstddef>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include "display/display.h"
#include "lod/lod.h"
#include "splat/view_points.h"

namespace px {

// The level of detail's four kinds of options, by who uses them: LodSelection (how each view
// chooses its level), LodPolicy (whether a stream has a level of detail, which builder, the
// whole hierarchy or per-frame levels, and its views' selection), LodBuildOptions (lod.h: what
// one build makes), and the commands' RenderOptions (tools/parallax/options.h), which
// frame_settings turns into a LodPolicy.

// How a view chooses its level: the coarsest whose cells project to at most tolerance_px.
struct LodSelection {
  double tolerance_px = kLodTolerancePx;  // projected cell edge, view pixels (not subpixels)
  std::size_t budget = 0;                 // most points a view splats; 0: no budget
};

// How a stream of frames builds and uses its level of detail.
struct LodPolicy {
  bool enabled = true;
  LodSelection view;  // tolerance and budget per view
  LodMethod method = LodMethod::Octree;
  // false: the whole hierarchy (a still cloud, built once). true: only the levels the
  // display can use (coarser than the tolerance at the scene's nearest point), for point
  // sets that change every frame. Hash always builds this way.
  bool per_frame = false;
  bool method_asked = false;  // method was chosen by the user, not by the policy
};

// The policy: the level of detail is on when the tolerance is positive; the builder is the
// one asked for, or (none asked) PCL's octree for a still cloud, built once, and the radix
// sort for points that change every frame (the fastest per-frame builder measured:
// tests/bench/lod_bench.cpp). Points that change, and Hash, get only the levels the display
// shows.
LodPolicy lod_policy(const LodSelection& view, std::optional<LodMethod> method, bool animated);

// Whether a display-space cloud without radii needs its own, per point (exact k-NN): when it
// is sampled so sparsely (occupancy_spacing, lod.h, over cells 8 x the finest useful one)
// that the level of detail's finest cells would hold single points (spacing above
// kSparseSpacing finest cells), so that views would splat the input. Clouds of fewer than 2
// points: true.
inline constexpr double kSparseSpacing = 0.7;
bool needs_point_radii(const PointCloud& cloud, const Display& d, double tolerance_px);

// The finest cell edge a display can show of a cloud at this tolerance: tolerance_px view
// pixels at the cloud's nearest point (largest magnification). The octree's cells are that
// or the next smaller power of two of its cube, the level every view would choose.
float finest_useful_cell(const PointCloud& cloud, const Display& d, double tolerance_px);
float finest_useful_cell(double z_max, const Display& d, double tolerance_px);  // from the nearest point's z

// The rule's inputs, the display's values as finest_useful_cell computes them (one definition:
// a device that evaluates the rule, gl/gpu_lod.h on the GPU's bounds, takes these and repeats
// cell()'s arithmetic in double, so that the CPU and the device cannot drift apart).
struct FinestCellRule {
  double tolerance_px = kLodTolerancePx;
  double view_px_per_m = 1;  // lenses_x / zpp_width_m: view pixels per metre on the ZPP
  double distance_m = 0;     // D, the viewing distance (unused where infinite)
  double nearest_m = 0;      // D - kNearPlaneM: the nearest z the magnification is taken at
  bool infinite = true;      // an infinite viewing distance: magnification 1
  // The finest useful cell edge (m) where the cloud's nearest point lies at z = nearest_z (m).
  float cell(double nearest_z) const;
};
FinestCellRule finest_cell_rule(const Display& d, double tolerance_px);

// How a frame's level of detail is built from its display-space cloud by these options
// (FramePoints' rule): the whole hierarchy for a still cloud with radii; only the levels the
// display shows for frames that change, the hash builder, or a cloud without radii.
// known: the cloud's bounds where the caller has them (bounds_in_parallel, lod.h), for the
// finest cell and, as LodBuildOptions::bounds (so it must outlive the build), the grid: one
// pass over the points instead of two.
LodBuildOptions lod_build_options(const PointCloud& cloud, const Display& d, const LodPolicy& lod, const Bounds* known = nullptr);
// (FramePoints builds by it, and a source that makes its points ready off the frame's thread.)

class LodViewPoints final : public ViewPoints {
 public:
  // lod must outlive this. Levels are prepared for splatting (prepare_splat_points) the
  // first time a view selects them. pose: the camera's motion (splat.h PointPose): the
  // chunks are culled and the levels chosen and prepared as the posed points lie, so that a
  // hierarchy built once serves every pose. (Its finest level is the finest it was built
  // with: a pose that brings a cloud built to the display's finest useful cell nearer than
  // it was splats that level, a little coarser than the tolerance.)
  LodViewPoints(const Lod& lod, const Display& d, int supersample, const LodSelection& settings, const PointPose& pose = {});
  ~LodViewPoints() override;
  int supersample() const override { return supersample_; }
  void select(double sx, double sy, Margin margin, ViewSelection& out) const override;
  std::pair<float, float> depth_range() const override { return range_; }

  // The level chosen for a view and its point count, without preparing anything.
  struct Choice {
    int level = 0;
    std::size_t points = 0;
  };
  Choice choose(double sx, double sy, Margin margin = {}) const;
  // select()'s level and ranges without preparing the level (out.pts stays null): for a
  // backend that keeps the hierarchy on its device and prepares its levels there (the GL
  // backend: docs/gpu.md). Thread-safe.
  void select_ranges(double sx, double sy, Margin margin, ViewSelection& out) const;
  const Lod& lod() const { return lod_; }
  const PointPose& pose() const { return pose_; }
  const LodSelection& selection() const { return settings_; }
  // Whether every level has its chunk tables (chunk_begin per chunk, chunk_max_radius): a
  // level of detail built on a device may keep them there (gl/gpu_lod.h set_tables_on_host),
  // for a choice made there, with the chunks' bounds (Lod::device_depth_range); choose, select
  // and select_ranges then may not be called (the depth range is there still, reduced on the
  // device).
  bool has_tables() const;

 private:
  struct ChunkReach;  // a chunk's subpixel extent as a function of the camera slope
  struct Prepared;
  bool visible(std::size_t chunk, int level, float sx, float sy, Margin margin) const;
  const SplatPoints& prepared(int level) const;

  const Lod& lod_;
  Display display_;
  int supersample_;
  LodSelection settings_;
  PointPose pose_;
  double view_px_per_m_;
  std::vector<ChunkReach> reach_;
  std::vector<std::vector<float>> radius_px_;  // [level][chunk], subpixels at the chunk's nearest
  std::pair<float, float> range_{0.0f, 0.0f};
  std::vector<std::unique_ptr<Prepared>> prepared_;
};

}  // namespace px
