// The cells every builder shares: the octree's cube, Morton codes and their radix sort, the
// finest cells of points in Morton order (Octree, Sort with level 0), and the levels folded up
// from the finest cells (every builder but the sort by chunks, which folds each chunk itself).
#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/status.h"
#include "lod/lod_internal.h"

namespace px::lod_detail {
namespace {

std::uint32_t compact3(std::uint64_t x) {  // inverse of spread3
  x &= 0x1249249249249249ull;
  x = (x ^ (x >> 2)) & 0x10c30c30c30c30c3ull;
  x = (x ^ (x >> 4)) & 0x100f00f00f00f00full;
  x = (x ^ (x >> 8)) & 0x1f0000ff0000ffull;
  x = (x ^ (x >> 16)) & 0x1f00000000ffffull;
  x = (x ^ (x >> 32)) & 0x1fffffull;
  return std::uint32_t(x);
}

}  // namespace

}  // namespace px::lod_detail

namespace px {

Bounds bounds_in_parallel(const PointCloud& cloud) {
  constexpr std::size_t kMostBlocks = 64;
  const std::size_t n = cloud.size();
  const std::size_t blocks =
      std::min({kMostBlocks, std::size_t(tbb::this_task_arena::max_concurrency()), std::max<std::size_t>(1, n / 262144)});
  if (blocks == 1) return bounds(cloud);
  std::array<Bounds, kMostBlocks> part;
  tbb::parallel_for(std::size_t(0), blocks,
                    [&](std::size_t t) { part[t] = bounds(cloud, n * t / blocks, n * (t + 1) / blocks); });
  Bounds b = part[0];
  for (std::size_t t = 1; t < blocks; ++t)
    for (int k = 0; k < 3; ++k) {
      b.min[k] = std::min(b.min[k], part[t].min[k]);
      b.max[k] = std::max(b.max[k], part[t].max[k]);
    }
  return b;
}

}  // namespace px

namespace px::lod_detail {

std::array<std::uint32_t, 3> unmorton(std::uint64_t code) { return {compact3(code >> 2), compact3(code >> 1), compact3(code)}; }

void radix_sort(std::vector<std::uint64_t>& code, std::vector<std::uint32_t>& index, int bits,
                std::vector<std::uint64_t>& code_tmp, std::vector<std::uint32_t>& index_tmp) {
  // Least significant digit first, 11 bits a pass: stable, so equal codes keep their order.
  constexpr int kBits = 11;
  constexpr std::size_t kBuckets = std::size_t(1) << kBits;
  const std::size_t n = code.size();
  code_tmp.resize(n);
  index_tmp.resize(n);
  std::size_t count[kBuckets];
  for (int shift = 0; shift < bits; shift += kBits) {
    std::fill(count, count + kBuckets, 0);
    for (std::size_t i = 0; i < n; ++i) ++count[(code[i] >> shift) & (kBuckets - 1)];
    std::size_t sum = 0;
    for (std::size_t& c : count) {
      const std::size_t t = c;
      c = sum;
      sum += t;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t at = count[(code[i] >> shift) & (kBuckets - 1)]++;
      code_tmp[at] = code[i];
      index_tmp[at] = index[i];
    }
    code.swap(code_tmp);
    index.swap(index_tmp);
  }
}

Grid make_grid(const Bounds& b, double cell) {
  const auto e = b.extent();
  Grid g;
  double side = std::max({double(e[0]), double(e[1]), double(e[2])});
  side = std::max(side * kGridMargin, kGridFloor);  // (lod_internal.h: the margin and the floor)
  for (int k = 0; k < 3; ++k) g.min[k] = double(b.min[k]);
  g.side = side;
  g.depth = cell > 0 ? grid_depth(side / cell) : kMaxDepth;
  return g;
}

int grid_depth(double x) {
  // ceil(log2(x)) from x's binary exponent, exactly: std::log2 rounds its result, so that x
  // within an ulp or so above a power of two 2^k gave k where the exact value is k + 1; the
  // GPU's grid (shaders/lod_keys.comp GRID, which has no double log2) takes the same frexp, so
  // both agree bit for bit. Out of range (NaN and infinity too): the nearer bound.
  if (!(x <= double(std::uint64_t(1) << kMaxDepth))) return kMaxDepth;
  if (x <= double(1 << kChunkDepth)) return kChunkDepth;
  int e = 0;
  const double m = std::frexp(x, &e);  // x = m 2^e, m in [0.5, 1)
  return m == 0.5 ? e - 1 : e;
}

Grid make_grid(const PointCloud& cloud, float finest_cell, const Bounds* known) {
  double cell = finest_cell;
  if (!(cell > 0)) {
    std::vector<float> r(cloud.radius);
    std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
    cell = 2.0 * r[r.size() / 2];
  }
  return make_grid(known ? *known : bounds_in_parallel(cloud), cell);
}

std::size_t merge_children(const CellSum* cells, std::size_t n, float slab, CellSum* out) {
  std::size_t count = 0;
  for (std::size_t k0 = 0; k0 < n;) {
    const std::uint64_t parent = cells[k0].code >> 3;
    std::size_t k1 = k0 + 1;
    while (k1 < n && (cells[k1].code >> 3) == parent) ++k1;
    CellSum& p = out[count++];
    p = CellSum{parent};
    for (std::size_t k = k0; k < k1; ++k) {
      p.front = std::max(p.front, cells[k].front);
      p.all += cells[k].all;
    }
    for (std::size_t k = k0; k < k1; ++k)
      if (cells[k].front >= p.front - slab) p.add(cells[k]);
    k0 = k1;
  }
  return count;
}

void clear_level(const PointCloud& input, double cell_edge, LodLevel& level) {
  level.cell = float(cell_edge);
  PointCloud& p = level.points;
  p.origin = input.origin;
  p.has_file_color = input.has_file_color;
  level.chunk_begin.clear();
  level.chunk_max_radius.clear();
}

namespace {

// The level's points from its cells (codes at depth `depth`) and its chunk ranges.
void make_level(const std::vector<CellSum>& cells, int depth, double cell_edge, const PointCloud& input, LodLevel& level) {
  clear_level(input, cell_edge, level);
  PointCloud& p = level.points;
  for (auto* v : {&p.x, &p.y, &p.z, &p.radius}) v->clear();
  p.color.clear();
  p.reserve(cells.size());
  p.color.reserve(cells.size());
  p.radius.reserve(cells.size());
  const int shift = 3 * (depth - kChunkDepth);
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const CellSum& c = cells[i];
    const LevelPoint q = level_point(c, cell_edge);
    p.push(q.x, q.y, q.z);
    p.color.push_back(q.color);
    p.radius.push_back(q.radius);
    if (i == 0 || (c.code >> shift) != (cells[i - 1].code >> shift)) {
      level.chunk_begin.push_back(std::uint32_t(i));
      level.chunk_max_radius.push_back(q.radius);
    }
    level.chunk_max_radius.back() = std::max(level.chunk_max_radius.back(), q.radius);
  }
  level.chunk_begin.push_back(std::uint32_t(cells.size()));
}

}  // namespace

namespace {

// The cells of points in Morton order (index[i] with code[i], i < n), appended to cells, and
// the bounds of each chunk's points (a bound pushed to chunk_bounds where the chunk changes).
void cells_of_run(const PointCloud& cloud, const std::uint32_t* index, const std::uint64_t* code, std::size_t n, const Grid& g,
                  std::vector<CellSum>& cells, std::vector<Bounds>& chunk_bounds) {
  const int chunk_shift = 3 * (g.depth - kChunkDepth);
  const float slab = float(kLodFrontSlab * g.cell());
  const bool has_radius = !cloud.radius.empty();
  for (std::size_t i0 = 0; i0 < n;) {
    std::size_t i1 = i0 + 1;
    while (i1 < n && code[i1] == code[i0]) ++i1;
    CellSum c{code[i0]};
    for (std::size_t i = i0; i < i1; ++i) {  // chunk bounds over every point; the cell's front
      const std::uint32_t j = index[i];
      if (i == 0 || (code[i] >> chunk_shift) != (code[i - 1] >> chunk_shift)) {
        Bounds b;
        b.min = b.max = {cloud.x[j], cloud.y[j], cloud.z[j]};
        chunk_bounds.push_back(b);
      }
      Bounds& b = chunk_bounds.back();
      const float v[3] = {cloud.x[j], cloud.y[j], cloud.z[j]};
      for (int k = 0; k < 3; ++k) {
        b.min[k] = std::min(b.min[k], v[k]);
        b.max[k] = std::max(b.max[k], v[k]);
      }
      c.front = std::max(c.front, v[2]);
    }
    c.all = i1 - i0;
    for (std::size_t i = i0; i < i1; ++i) {  // the points within the front slab
      const std::uint32_t j = index[i];
      if (cloud.z[j] < c.front - slab) continue;
      c.x += cloud.x[j];
      c.y += cloud.y[j];
      c.z += cloud.z[j];
      if (has_radius) c.radius += cloud.radius[j];
      c.r += red(cloud.color[j]);
      c.g += green(cloud.color[j]);
      c.b += blue(cloud.color[j]);
      ++c.n;
    }
    cells.push_back(c);
    i0 = i1;
  }
}

}  // namespace

void cells_from_order(const PointCloud& cloud, const Grid& g, const Ordered& o, bool keep_input, Lod& lod,
                      std::vector<CellSum>& cells) {
  const std::size_t n = cloud.size();
  const int chunk_shift = 3 * (g.depth - kChunkDepth);
  cells.clear();
  cells_of_run(cloud, o.index.data(), o.code.data(), n, g, cells, lod.chunk_bounds);
  if (!keep_input) return;
  LodLevel l0;
  PointCloud& p = l0.points;
  p.origin = cloud.origin;
  p.has_file_color = cloud.has_file_color;
  p.x.resize(n);
  p.y.resize(n);
  p.z.resize(n);
  p.color.resize(n);
  p.radius.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t j = o.index[i];
    p.x[i] = cloud.x[j];
    p.y[i] = cloud.y[j];
    p.z[i] = cloud.z[j];
    p.color[i] = cloud.color[j];
    p.radius[i] = cloud.radius[j];
  }
  for (std::size_t i = 0; i < n; ++i)
    if (i == 0 || (o.code[i] >> chunk_shift) != (o.code[i - 1] >> chunk_shift)) l0.chunk_begin.push_back(std::uint32_t(i));
  l0.chunk_begin.push_back(std::uint32_t(n));
  for (std::size_t k = 0; k + 1 < l0.chunk_begin.size(); ++k)
    l0.chunk_max_radius.push_back(
        *std::max_element(p.radius.begin() + l0.chunk_begin[k], p.radius.begin() + l0.chunk_begin[k + 1]));
  lod.levels.push_back(std::move(l0));
}

namespace {

// The input points of each chunk, from the finest cells (in Morton order).
void chunk_totals(const std::vector<CellSum>& cells, int chunk_shift, std::vector<std::uint64_t>& out) {
  out.clear();
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (i == 0 || (cells[i].code >> chunk_shift) != (cells[i - 1].code >> chunk_shift)) out.push_back(0);
    out.back() += cells[i].all;
  }
}

}  // namespace

// Input without radii: each chunk's point spacing from its occupancy (occupancy_spacing's
// rule, at the finest level whose cells hold kSpacingCellPoints points on average) is the
// least radius of its points at every level, so a chunk sampled more sparsely than the
// finest cells stays closed. Dense chunks are unchanged (the spacing is below a cell); a
// chunk of fewer points than that gets none.
void apply_spacing_floors(const std::vector<std::uint64_t>& chunk_points, Lod& lod) {
  for (std::size_t k = 0; k < chunk_points.size(); ++k) {
    // A chunk of fewer than kSpacingCellPoints points (the chunk level is one cell a chunk)
    // has no spacing to measure: a few isolated points (noise returns, floaters), which
    // would otherwise get 1.113 chunk edges / sqrt(points), discs wider than the cloud's
    // features. They keep the cells' radii.
    float spacing = 0;
    for (const LodLevel& lv : lod.levels) {
      const std::size_t cells = lv.chunk_begin[k + 1] - lv.chunk_begin[k];
      if (double(chunk_points[k]) < kSpacingCellPoints * double(cells)) continue;
      spacing = spacing_of_occupancy(lv.cell, double(chunk_points[k]) / double(cells));
      break;
    }
    const float floor = kLodRadiusPerSpacing * spacing;
    for (LodLevel& lv : lod.levels) {
      if (floor <= kLodRadiusPerCell * lv.cell) continue;
      for (std::uint32_t i = lv.chunk_begin[k]; i < lv.chunk_begin[k + 1]; ++i)
        lv.points.radius[i] = std::max(lv.points.radius[i], floor);
      lv.chunk_max_radius[k] = std::max(lv.chunk_max_radius[k], floor);
    }
  }
}

void vote_colors(const PointCloud& cloud, const Grid& g, Lod& lod) {
  const Ordered o = order_by_sort(cloud, g);  // the points in Morton order of their finest cells
  const std::size_t n = cloud.size();
  std::vector<std::pair<Rgba8, std::uint32_t>> tally;  // a cell's colours and their counts (a palette: a few)
  for (LodLevel& lv : lod.levels) {
    if (lv.cell == 0.0f) continue;  // level 0: the points themselves
    const int depth = int(std::lround(std::log2(g.side / double(lv.cell))));
    const int shift = 3 * (g.depth - depth);
    std::size_t cell = 0;
    for (std::size_t i0 = 0; i0 < n;) {
      const std::uint64_t code = o.code[i0] >> shift;
      tally.clear();
      std::size_t i1 = i0;
      for (; i1 < n && (o.code[i1] >> shift) == code; ++i1) {
        const Rgba8 c = cloud.color[o.index[i1]];
        auto it = std::find_if(tally.begin(), tally.end(), [&](const auto& t) { return t.first == c; });
        if (it == tally.end()) tally.emplace_back(c, 1);
        else ++it->second;
      }
      auto best = tally.begin();
      for (auto it = tally.begin(); it != tally.end(); ++it)
        if (it->second > best->second || (it->second == best->second && it->first < best->first)) best = it;
      PX_ASSERT(cell < lv.size());  // one level point a cell, in Morton order (lod.h)
      lv.points.color[cell++] = best->first;
      i0 = i1;
    }
    PX_ASSERT(cell == lv.size());
  }
}

void fold_levels(const Grid& g, const PointCloud& input, std::size_t reuse, bool has_radius, std::vector<LodLevel>& old, Lod& lod,
                 LodBuilder::Scratch& s) {
  std::vector<CellSum>& cells = s.cells;
  std::vector<std::uint64_t>& chunk_points = s.chunk_points;
  if (!has_radius) chunk_totals(cells, 3 * (g.depth - kChunkDepth), chunk_points);

  // Depth B, B - 1, ..., the chunk depth: each level's cells merge runs of the finer one's.
  // A level that merges less than a tenth of the points of the finer one kept is skipped:
  // it would cost memory and splat nearly as many points (deep, sparse octrees).
  std::vector<CellSum>& coarser = s.coarser;
  for (int depth = g.depth;; --depth) {
    const std::size_t finer = lod.levels.empty() ? 0 : lod.levels.back().size();
    if (depth == kChunkDepth || lod.levels.empty() || double(cells.size()) < 0.9 * double(finer)) {
      lod.levels.push_back(reuse < old.size() ? std::move(old[reuse]) : LodLevel{});
      ++reuse;
      make_level(cells, depth, g.side / double(std::uint64_t(1) << depth), input, lod.levels.back());
    }
    if (depth == kChunkDepth) break;
    // The parent of a run of children: the children whose front lies within its front slab.
    coarser.resize(cells.size());
    coarser.resize(merge_children(cells.data(), cells.size(), front_slab(g, depth - 1), coarser.data()));
    cells.swap(coarser);
  }
  if (!has_radius) apply_spacing_floors(chunk_points, lod);
}

}  // namespace px::lod_detail
