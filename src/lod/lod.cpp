// The level of detail's front: LodBuilder hands a build to its method's builder, one file each
// (lod.h says how they differ): LodMethod::Octree in lod_octree.cpp (PCL), Sort in
// lod_sort.cpp, Hash in lod_hash.cpp; StreamingLodBuilder in lod_streaming.cpp; the cells and
// levels they share in lod_cells.cpp (lod_internal.h).
#include "lod/lod.h"

#include <algorithm>
#include <cmath>

#include "core/status.h"
#include "lod/lod_internal.h"

namespace px {

using lod_detail::apply_spacing_floors;
using lod_detail::cells_by_hash;
using lod_detail::cells_from_order;
using lod_detail::CellSum;
using lod_detail::CellTable;
using lod_detail::fold_levels;
using lod_detail::Grid;
using lod_detail::levels_by_chunks;
using lod_detail::make_grid;
using lod_detail::Ordered;

float spacing_of_occupancy(double cell, double points_per_cell) {
  return float(kOccupancySpacing * cell / std::sqrt(std::max(points_per_cell, 1.0)));
}

float occupancy_spacing(const PointCloud& cloud, double cell) {
  PX_ASSERT(cloud.size() > 0 && cell > 0);
  const Bounds b = bounds(cloud);
  const double inv = 1.0 / cell;
  const std::uint32_t max_key = (1u << kMaxDepth) - 1;
  // At most 4 M points looked at, evenly spread: a cloud dense enough to matter puts
  // hundreds in each cell, so a sample occupies the same cells (a much sparser one, fewer:
  // it looks denser than it is, but still sparse).
  const std::size_t stride = std::max<std::size_t>(1, cloud.size() / (std::size_t(4) << 20));
  CellTable table;
  for (std::size_t i = 0; i < cloud.size(); i += stride)
    table.at(lod_detail::morton(lod_detail::cell_key(cloud.x[i], b.min[0], inv, max_key),
                                lod_detail::cell_key(cloud.y[i], b.min[1], inv, max_key),
                                lod_detail::cell_key(cloud.z[i], b.min[2], inv, max_key)));
  return spacing_of_occupancy(cell, double(cloud.size()) / double(table.used()));
}

const char* lod_method_name(LodMethod m) {
  switch (m) {
    case LodMethod::Octree: return "octree";
    case LodMethod::Sort: return "sort";
    case LodMethod::Hash: return "hash";
    case LodMethod::Copc: return "copc";
  }
  return "?";
}

LodBuilder::LodBuilder() : s_(std::make_unique<Scratch>()) {}

void LodBuilder::release_scratch() { *s_ = Scratch{}; }
LodBuilder::~LodBuilder() = default;

const Lod& LodBuilder::build(const PointCloud& cloud, const LodBuildOptions& options) {
  // Without radii (none estimated: lod.h), level 0 cannot be splatted and is not built.
  const bool has_radius = cloud.radius.size() == cloud.size();
  PX_ASSERT(cloud.size() > 0 && cloud.color.size() == cloud.size() && (has_radius || cloud.radius.empty()));
  PX_ASSERT(has_radius || !options.keep_input);
  PX_ASSERT(cloud.size() < (std::size_t(1) << 32));
  PX_ASSERT(options.method != LodMethod::Hash || !options.keep_input);
  PX_ASSERT(options.method != LodMethod::Copc);  // (read, not built)
  const Grid g = make_grid(cloud, options.finest_cell, options.bounds);
  Lod& lod = lod_;
  lod.depth = g.depth;
  lod.chunk_bounds.clear();
  // Levels are rebuilt in place (their arrays keep their capacity, and so does the array of
  // them: swapped with the one kept in scratch); level 0 is a copy.
  std::vector<LodLevel>& old = s_->old_levels;
  old.swap(lod.levels);
  lod.levels.clear();
  std::vector<CellSum>& cells = s_->cells;
  if (options.method == LodMethod::Hash) {
    cells_by_hash(cloud, g, lod, *s_);
  } else if (options.method == LodMethod::Sort && !options.keep_input) {
    levels_by_chunks(cloud, g, options.finest_only && has_radius, old, lod, *s_, options.progress);
    lod.method = options.method;
    if (!has_radius) apply_spacing_floors(s_->chunk_points, lod);
    if (cloud.categorical_color) lod_detail::vote_colors(cloud, g, lod);
    return lod;
  } else {
    const Ordered o = options.method == LodMethod::Octree ? lod_detail::order_by_octree(cloud, g)
                                                          : lod_detail::order_by_sort(cloud, g);
    cells_from_order(cloud, g, o, options.keep_input, lod, cells);
  }
  lod.method = options.method;
  fold_levels(g, cloud, options.keep_input ? 1 : 0, has_radius, old, lod, *s_);
  if (cloud.categorical_color) lod_detail::vote_colors(cloud, g, lod);
  return lod;
}

Lod build_lod(const PointCloud& cloud, const LodBuildOptions& options) {
  LodBuilder builder;
  builder.s_->once = true;
  builder.build(cloud, options);
  return std::move(builder.lod_);
}

LodShape shape_of(const Lod& lod) {
  LodShape s;
  s.method = lod.method;
  s.depth = lod.depth;
  s.chunks = lod.device_depth_range ? lod.device_chunks : lod.chunk_count();
  // (A level's points end its last chunk's range: a level kept on a device, gl/gpu_lod.h, has
  // its points there and none here.)
  for (const LodLevel& lv : lod.levels) s.levels.emplace_back(lv.cell, lv.chunk_begin.empty() ? lv.size() : lv.chunk_begin.back());
  return s;
}

}  // namespace px
