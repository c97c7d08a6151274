// Level of detail: a hierarchy of ever coarser point sets over one octree.
//
// The cloud's bounding cube is split as an octree of depth B (cells of edge h = side / 2^B
// at the finest depth). Level 0 is the input itself (its own radii); level l >= 1 holds one
// point per occupied cell at depth B + 1 - l: the mean position and colour of the input
// points inside it (those in its front slab, kLodFrontSlab), with a splat radius from the
// cell edge. A palette of classes (PointCloud::categorical_color: colour by LAS class or
// return) is not averaged, as ground and vegetation would make mud: a cell takes the most
// common colour of its points (LodBuilder; the streaming builder reads PLY, which has none). Every level is stored in Morton
// order of its cells, so the points under any octree node are one contiguous range; the
// nodes at a fixed shallow depth (the chunks, at most 16^3) are what views cull.
//
// Three builders give the same levels: LodMethod::Octree orders the points with PCL's
// octree (OctreePointCloudPointVector, depth-first leaf order); LodMethod::Sort computes the
// Morton codes itself and radix-sorts the points (without level 0: a counting sort moves the
// points by chunk, then every level of a chunk is built from its points alone, the chunks in
// parallel); LodMethod::Hash (no level 0) never moves
// the points: it sums them into hashed cells in input order and sorts only the cells. Point
// sets that change every frame (animation, streaming) use Sort without level 0, the fastest
// measured: PCL's octree costs about half a second per million points for the whole
// hierarchy here (tests/bench/lod_bench.cpp measures all three).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include "core/point_cloud.h"
#include "core/progress.h"

namespace px {

struct Display;
struct PointPose;

// Copc is no builder: the levels a COPC file's nodes make (source/copc_levels.h lod_from_copc).
enum class LodMethod { Octree, Sort, Hash, Copc };

struct LodBuildOptions {
  LodMethod method = LodMethod::Sort;
  // Edge of the finest cells (metres, the cloud's units). 0: twice the median input radius,
  // so level 1 already merges a few input points. Clamped so the octree is at most
  // kMaxDepth deep.
  float finest_cell = 0.0f;
  // false: no level 0 (the input points), only the voxel levels; the input is not copied.
  // Per-frame sets whose views never need full resolution skip it. Hash needs false.
  bool keep_input = true;
  // true: only the finest voxel level, for a caller that splats it alone (serve's
  // display-aware level, lod_view.h): Sort without level 0 then builds no coarser level. That
  // level is the whole build's finest, bit for bit. Input without radii still gets every
  // level (the spacing floors are measured on the coarser ones: levels.front() is the same).
  bool finest_only = false;
  // The cloud's bounds, where the caller has them (bounds_in_parallel): not computed again.
  const Bounds* bounds = nullptr;
  // Told now and then how many of the points are in their cells (the sort without level 0).
  Progress progress;
};

// Splat radius of a voxel level's points, in cell edges: the representatives of a surface
// lie about one cell apart, irregularly. In the 1 mm case of tests/hard/depth_test.cpp
// (paper display), 0.75 left gaps through which the surface behind showed in 736 of about
// 18,000 pixels, 0.85 in 39 (one subsample of 16 each), 1.0 in none; but 1.0 widens
// silhouettes (dragon, 48 x 27, 100 views: MVR SSIM 0.9926 against 0.9966 at 0.85).
inline constexpr float kLodRadiusPerCell = 0.85f;
// A cell's representative averages only its points within this many cell edges of the
// cell's front (its largest z, nearest the viewer: every camera of the array looks from
// +Z), so two surfaces closer than a cell do not blend into a colour neither has: the front
// one, which every view sees, wins. A tilted surface's representative moves towards the
// front by at most a quarter cell (tests/hard/depth_test.cpp).
inline constexpr float kLodFrontSlab = 0.5f;
// Input without radii (none estimated: FramePlacer leaves them to the level of detail where
// no view splats the input itself) gets no level 0, and its voxel levels' radii from the
// octree's own cells: a chunk's spacing s from its occupancy (a surface sampled at spacing s
// puts about (h / s)^2 points in a cell of edge h, so s = kOccupancySpacing h / sqrt(points
// per occupied cell), the mean 8-NN distance of a uniform sample), taken at the finest
// level whose cells hold kSpacingCellPoints points on average, is the least radius of its
// points at every level (kLodRadiusPerSpacing s, as scene.h's kRadiusPerSpacing). A chunk
// of fewer than kSpacingCellPoints points (noise returns, floaters: the chunk level is one
// cell a chunk) gets no floor, its points the cells' radii: with 1.113 chunk edges / sqrt(points)
// they were discs wider than the scan's features (autzen_trim at 24 x 14: SSIM 0.91 against
// the k-NN truth before, 0.98 after; docs/io-lod.md "Isolated points").
// docs/large-scans.md compares it with exact k-NN radii.
inline constexpr double kOccupancySpacing = 1.113;
inline constexpr double kSpacingCellPoints = 8.0;
inline constexpr float kLodRadiusPerSpacing = 1.0f;
// The default level-of-detail tolerance, view pixels: a cell may project to half a subpixel of
// the 4 x 4 supersampled target (docs/io-lod.md and docs/performance.md give the measurements).
// Every default of it (the views' LodSelection, the out-of-core build, serve's display-aware
// level of detail, the commands' --lod-tolerance) is this one.
inline constexpr double kLodTolerancePx = 0.125;
inline constexpr int kMaxDepth = 21;    // 63-bit Morton codes
inline constexpr int kChunkDepth = 4;   // chunks: the octree nodes at this depth (<= 4096)
const char* lod_method_name(LodMethod m);  // "octree", "sort", "hash", "copc"

struct LodLevel {
  float cell = 0.0f;       // cell edge (0 for level 0: the input's own spacing)
  PointCloud points;       // x, y, z, color, radius; origin as the input's
  // Points of chunk k: [chunk_begin[k], chunk_begin[k + 1]).
  std::vector<std::uint32_t> chunk_begin;
  std::vector<float> chunk_max_radius;  // per chunk
  std::size_t size() const { return points.size(); }
};

struct Lod {
  std::vector<LodLevel> levels;  // finest first
  // Bounds of the input points in each chunk: tight (Octree, Sort) or the union of the
  // chunk's occupied finest cells (Hash).
  std::vector<Bounds> chunk_bounds;
  int depth = 0;  // B: the finest cells are the cloud's bounding cube / 2^B
  LodMethod method = LodMethod::Sort;  // the builder that made it
  std::size_t chunk_count() const { return chunk_bounds.size(); }
  // A level of detail whose chunks' bounds stay on a device (gl/gpu_lod.h, for a choice made
  // there): chunk_bounds is empty, device_chunks counts the chunks, and device_depth_range
  // gives the depth range its views see under a pose (LodViewPoints::depth_range: box_reach's
  // q over every chunk's corners), reduced on the device. Empty for a level of detail on the host.
  std::size_t device_chunks = 0;
  std::function<std::pair<float, float>(const Display&, const PointPose&)> device_depth_range;
};

// A level of detail in numbers, for reports: its depth, chunks, and each level's cell edge
// (0 for level 0) and point count.
struct LodShape {
  LodMethod method = LodMethod::Sort;
  int depth = 0;
  std::size_t chunks = 0;
  std::vector<std::pair<float, std::size_t>> levels;
};
LodShape shape_of(const Lod& lod);

// The spacing of points that fill cells of edge `cell` with points_per_cell on average
// (the rule above).
float spacing_of_occupancy(double cell, double points_per_cell);
// The spacing of a cloud by that rule, from its occupancy of cells of edge `cell` (one pass,
// a hash of the occupied cells): a quick measure of how densely it is sampled. Non-empty
// cloud, cell > 0.
float occupancy_spacing(const PointCloud& cloud, double cell);

// bounds(cloud), blocks of points on TBB's threads (a frame's builds ask for them every time).
Bounds bounds_in_parallel(const PointCloud& cloud);

// cloud: non-empty, with colour, and radius unless options.keep_input is false (radii then
// come from the cells, as above). Non-finite points must not be present.
Lod build_lod(const PointCloud& cloud, const LodBuildOptions& options = {});

// The same, keeping its memory from one build to the next: a caller that builds every
// frame allocates (and page-faults) nothing once the sizes have settled.
class LodBuilder {
 public:
  LodBuilder();
  ~LodBuilder();
  LodBuilder(const LodBuilder&) = delete;
  LodBuilder& operator=(const LodBuilder&) = delete;
  // Valid until the next build.
  const Lod& build(const PointCloud& cloud, const LodBuildOptions& options = {});
  // Frees what the builds keep for the next one (a still cloud, built once: for a 30 M point
  // scan the sort's 4 bytes a point), keeping the level of detail.
  void release_scratch();
  struct Scratch;

 private:
  friend Lod build_lod(const PointCloud&, const LodBuildOptions&);
  std::unique_ptr<Scratch> s_;
  Lod lod_;
};

// A level of detail of points handed in blocks, never all in memory (out of core:
// source/large_scan.h): the hash builder's cells from two passes over the same blocks
// (add_fronts for every block, then add_sums for every block again), in memory only the
// cells. The levels from finest_cell up, no level 0, radii from the cells (the floors above;
// blocks' radii are ignored). Blocks: display-space points (origin 0) with colour, inside
// `bounds`.
class StreamingLodBuilder {
 public:
  StreamingLodBuilder(const Bounds& bounds, float finest_cell, bool has_file_color);
  ~StreamingLodBuilder();
  StreamingLodBuilder(const StreamingLodBuilder&) = delete;
  StreamingLodBuilder& operator=(const StreamingLodBuilder&) = delete;
  void add_fronts(const PointCloud& block);
  void add_sums(const PointCloud& block);
  // After the first pass: the points and the occupied finest cells so far; and the occupied
  // cells `coarser` levels up (edge finest_cell() * 2^coarser).
  std::size_t points() const { return points_; }
  std::size_t cells(int coarser = 0) const;
  double finest_cell() const;
  Lod finish();

 private:
  struct State;
  std::unique_ptr<State> s_;
  std::size_t points_ = 0;
};

}  // namespace px
