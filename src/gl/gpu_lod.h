// The per-frame level of detail built on the GPU (docs/gpu.md "Moving points' level of detail
// on the GPU"): LodBuilder's LodMethod::Sort without level 0 (lod/lod.h), the levels that
// points changing every frame rebuild, in compute shaders (shaders/lod_*.comp) over the points
// uploaded once a frame. Every point's Morton code in the CPU builder's grid (its cube and
// depth from the points' bounds, both made on the GPU: lod_internal.h make_grid, lod_keys.comp
// GRID),
// a stable radix sort of the codes (4 bits a pass, the code as two 32-bit words: llvmpipe has
// no 64-bit integers), the finest cells from the runs of equal codes, each coarser depth by
// merging runs of children, and every depth's points in Morton order with each chunk's first
// cell, largest radius and bounds. The sums are the CPU's, in double and in the same order
// (the sort is stable), so where the driver's double arithmetic is IEEE's the levels are the
// CPU's bit for bit.
//
// The host reads back, at the end, the plan (each depth's cell count and the levels kept: the
// counts stay on the GPU while it builds, each dispatch over cells sized from them
// indirectly, lod_scan.comp PLAN; the grid's depth and side after them) and the chunk tables
// (4096 chunks a depth): five reads a build whatever the depth, the level of detail's shape
// (Lod with the level points left empty) that the views' choice and culling read. Where the
// views choose on the GPU (set_tables_on_host(false)) the tables stay here, the chunks'
// bounds too: one read, the depth range the host sizes the frame by read with the plan
// (depth_range). The grid's depth, which sizes the sort and the loop over depths, is not
// waited for: a build assumes the last build's and, where the grid's differs, is made again
// with it (depth_misses: a depth change costs a build more); the first build reads the
// grid's (12 words) before its sort, one read more. The
// points stay on the GPU (points(), level l from base(l)) unless read back (read_points).
//
// Not built here (the caller keeps the CPU builder): input without radii (the spacing floors),
// categorical colour (the vote), more than 2^24 points (a chunk's colour sums are 32-bit
// words), or more cells than one storage block holds (64 bytes a cell). Needs a current
// GlContext (gl/context.h) and its thread.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "core/point_cloud.h"
#include "core/status.h"
#include "gl/program.h"
#include "gl/resources.h"
#include "lod/lod.h"
#include "lod/lod_view.h"
#include "splat/splat.h"

namespace px {

class GpuLodBuilder {
 public:
  // Compiles the shaders (an error names the shader and line).
  static StatusOr<std::unique_ptr<GpuLodBuilder>> make();
  GpuLodBuilder(const GpuLodBuilder&) = delete;
  GpuLodBuilder& operator=(const GpuLodBuilder&) = delete;
  ~GpuLodBuilder();

  // Whether cloud can be built here (above); an error says why not.
  Status supports(const PointCloud& cloud) const;
  // The levels of cloud (LodMethod::Sort, keep_input false; options.finest_cell as the CPU's)
  // on the GPU; an error where supports() gives one.
  Status build(const PointCloud& cloud, const LodBuildOptions& options = {});
  // The same from the points already in input() (n of them, put there on the GPU: gpu_motion.h),
  // like: a cloud of the same count, colour and radii (what supports() checks, the levels'
  // origin and colour flag). The finest cell is the display's rule (lod_view.h FinestCellRule,
  // whose nearest depth is the points' largest z, lod_build_options') evaluated on the GPU from
  // the bounds it reduces, where options gives none and finest is not null; with neither,
  // twice the median of like's radii (make_grid's).
  Status build_from_input(const PointCloud& like, const LodBuildOptions& options, const FinestCellRule* finest);
  // The input buffers (x, y, z, radius, colour) for n points, to be filled on the GPU; tag:
  // who filled them last (0: a build from a cloud, which uploads its own), so that a filler
  // whose still parts are there already leaves them.
  std::array<GlBuffer, 5>& input(std::size_t n);
  std::uint64_t input_tag() const { return input_tag_; }
  void set_input_tag(std::uint64_t tag) { input_tag_ = tag; }
  // Bytes of points uploaded by build() (20 a point a build, written once into a persistent
  // mapped ring and copied on the GPU into the input: GlUploadRing) since this was made.
  std::uint64_t uploaded_bytes() const { return uploaded_bytes_; }
  // The last build's shape: depth, chunk bounds and each level's cell edge, chunk ranges and
  // largest radii (a level's points: its last chunk range's end, points_in_level), its points
  // empty. Valid until the next build.
  const Lod& shape() const { return shape_; }
  std::size_t points_in_level(std::size_t l) const { return count_[l]; }
  // The last build's grid as made on the GPU (make_grid's low corner and cube edge, m), and
  // the finest cell edge it was made for (m: the one given, or the display's rule's).
  const std::array<double, 3>& grid_min() const { return grid_min_; }
  double grid_side() const { return grid_side_; }
  double grid_finest_cell() const { return grid_finest_; }
  // Builds made since this was made (build_once's: every build, and each made again), and of
  // them those made again because the depth they assumed (the last build's) was not the grid's.
  std::uint64_t builds() const { return builds_; }
  std::uint64_t depth_misses() const { return depth_misses_; }
  // Level l's first point in points() (x, y, z, radius, colour).
  std::size_t base(std::size_t l) const { return base_[l]; }
  const std::array<GlBuffer, 5>& points() const { return out_; }
  // The last build as a Lod, its points read back (for tests and comparisons).
  Lod read_points() const;

  // The chunk tables on the GPU, over every chunk slot (kChunkDepth's 4,096, in Morton order):
  // each chunk's bounds (x, y, z as order-preserving words, lod_cells.comp ordered(); ~0 in
  // min where no point lies; the occupied slots are shape()'s chunk_bounds, in order), and
  // kept level j's first cell and largest radius (the float's bits) a chunk from word
  // j * chunk_slots(). Valid until the next build.
  static constexpr std::size_t chunk_slots() { return std::size_t(1) << (3 * kChunkDepth); }
  const GlBuffer& chunk_min() const { return bmin_; }
  const GlBuffer& chunk_max() const { return bmax_; }
  const GlBuffer& chunk_first() const { return chunk_first_; }
  const GlBuffer& chunk_radius() const { return chunk_radius_; }
  // The chunks some point lies in (the chunk depth's cells: a cell a chunk).
  std::size_t chunks_occupied() const { return count_.empty() ? 0 : count_.back(); }
  // false: the kept levels' chunk tables (first cell, largest radius) stay on the GPU, for
  // a selection made there (gl_backend.cpp, PARALLAX_GL_GPU_SELECT=1): shape()'s levels then
  // hold only their end in chunk_begin (their point count) and no radii (LodViewPoints
  // chooses nothing from them), and the chunks' bounds stay here too: shape()'s chunk_bounds
  // is empty, its device_chunks counts them and its device_depth_range is depth_range's.
  // true (the default): read back into shape().
  void set_tables_on_host(bool on) { tables_on_host_ = on; }

 private:
  GpuLodBuilder() = default;
  // An exclusive scan of the first `count` words of `in` into out (a sort pass's histogram:
  // one dispatch, lod_scan.comp WHOLE).
  void scan(const GlBuffer& in, std::size_t count, GlBuffer& out);
  // One build assuming depth last_depth_ (0: the grid's, read back first); again: the depth
  // was not the grid's, or the levels outgrew the output: nothing built, to be made again.
  Status build_once(const PointCloud& cloud, const LodBuildOptions& options, const FinestCellRule* finest, bool& again);
  // The depth range of the chunks' boxes under a pose (LodViewPoints': the tables off the
  // host), reduced here (warp_plan.comp): the one the build read with its plan where the pose
  // and display are the last asked for (a frame's, every frame the same), else reduced and
  // read back now (8 bytes), and read with the next build's plan.
  std::pair<float, float> depth_range(const Display& d, const PointPose& pose);
  void reduce_range();  // for range_pose_, into range_buf_

  GlProgram bounds_, grid_, keys_, sort_count_, sort_scatter_, scan_whole_, counted_reduce_, counted_top_, counted_starts_,
      point_heads_, finest_, merge_, level_, level_heads_, range_plan_;
  std::array<GlBuffer, 5> in_;      // the input's x, y, z, radius, colour
  GlUploadRing ring_;               // build()'s upload into in_
  std::array<GlBuffer, 2> key_, index_;  // the sort's, ping-pong
  GlBuffer box_, grid_buf_, hist_, hist_at_, flag_, start_, sums_, meta_, plan_, bmin_, bmax_, chunk_first_, chunk_radius_;
  std::array<GlBuffer, 2> cells_;   // a depth's cells and the next coarser's
  std::array<GlBuffer, 5> out_;     // every depth's points, the finest first
  std::size_t out_points_ = 0;      // out_'s capacity in points
  std::size_t total_ = 0;           // the points the last build wrote there
  Lod shape_;
  std::vector<std::size_t> count_, base_;  // per kept level: its points, its first in out_
  std::vector<std::uint32_t> depth_index_;  // per kept level: B - its depth
  std::uint64_t input_tag_ = 0, uploaded_bytes_ = 0, builds_ = 0, depth_misses_ = 0;
  int last_depth_ = 0;                // the last build's grid depth (0: none yet)
  std::array<double, 3> grid_min_{};  // and its low corner, cube edge
  double grid_side_ = 0, grid_finest_ = 0;
  std::vector<float> median_;         // the radii, for their median (no finest cell given)
  bool tables_on_host_ = true;
  GlBuffer range_buf_;                   // reduce_range's: warp_plan.comp's values
  std::optional<PointPose> range_pose_;  // the last pose depth_range was asked for (none yet)
  double range_distance_ = 0;            // and its display's viewing distance (0: parallel)
  bool range_parallel_ = false;
  std::pair<float, float> range_{0.0f, 0.0f};
  bool range_fresh_ = false;  // range_ is this build's, under range_pose_
};

}  // namespace px
