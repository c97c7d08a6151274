#include "lod/lod.h"

#include <algorithm>
#include <cmath>

#include <tbb/parallel_for.h>

#include "core/status.h"
#include "lod/lod_internal.h"

namespace px {
namespace lod_detail {
namespace {

std::uint64_t spread3(std::uint32_t v) {  // 21 bits -> every third of 63
  std::uint64_t x = v & 0x1fffffu;
  x = (x | x << 32) & 0x1f00000000ffffull;
  x = (x | x << 16) & 0x1f0000ff0000ffull;
  x = (x | x << 8) & 0x100f00f00f00f00full;
  x = (x | x << 4) & 0x10c30c30c30c30c3ull;
  x = (x | x << 2) & 0x1249249249249249ull;
  return x;
}

std::uint32_t cell_key(float v, double min, double inv_cell, std::uint32_t max_key) {
  const double k = (double(v) - min) * inv_cell;
  return k <= 0 ? 0u : std::min(max_key, std::uint32_t(k));
}

}  // namespace

std::uint64_t morton(std::uint32_t kx, std::uint32_t ky, std::uint32_t kz) {
  return spread3(kx) << 2 | spread3(ky) << 1 | spread3(kz);
}

Ordered order_by_sort(const PointCloud& cloud, const Grid& g) {
  const std::size_t n = cloud.size();
  std::vector<std::uint64_t> code(n);
  const double inv = 1.0 / g.cell();
  const std::uint32_t max_key = std::uint32_t((std::uint64_t(1) << g.depth) - 1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 16384), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i)
      code[i] = morton(cell_key(cloud.x[i], g.min[0], inv, max_key), cell_key(cloud.y[i], g.min[1], inv, max_key),
                       cell_key(cloud.z[i], g.min[2], inv, max_key));
  });
  // Least-significant-digit radix sort of (code, index), 11 bits a pass over the 3B bits
  // in use: stable, so points of one cell keep their input order.
  constexpr int kBits = 11;
  constexpr std::size_t kBuckets = std::size_t(1) << kBits;
  Ordered out;
  out.index.resize(n);
  for (std::size_t i = 0; i < n; ++i) out.index[i] = std::uint32_t(i);
  out.code = std::move(code);
  std::vector<std::uint64_t> code_tmp(n);
  std::vector<std::uint32_t> index_tmp(n);
  std::vector<std::size_t> count(kBuckets);
  for (int shift = 0; shift < 3 * g.depth; shift += kBits) {
    std::fill(count.begin(), count.end(), 0);
    for (std::size_t i = 0; i < n; ++i) ++count[(out.code[i] >> shift) & (kBuckets - 1)];
    std::size_t sum = 0;
    for (std::size_t& c : count) { const std::size_t t = c; c = sum; sum += t; }
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t at = count[(out.code[i] >> shift) & (kBuckets - 1)]++;
      code_tmp[at] = out.code[i];
      index_tmp[at] = out.index[i];
    }
    out.code.swap(code_tmp);
    out.index.swap(index_tmp);
  }
  return out;
}

}  // namespace lod_detail

namespace {

using lod_detail::Grid;
using lod_detail::Ordered;

Grid make_grid(const PointCloud& cloud, float finest_cell) {
  const Bounds b = bounds(cloud);
  const auto e = b.extent();
  Grid g;
  double side = std::max({double(e[0]), double(e[1]), double(e[2])});
  // A margin so the farthest point falls inside the last cell; a floor for clouds with no
  // extent (one point, or all identical).
  side = std::max(side * (1.0 + 1e-6), 1e-6);
  for (int k = 0; k < 3; ++k) g.min[k] = double(b.min[k]);
  g.side = side;
  double cell = finest_cell;
  if (!(cell > 0)) {
    std::vector<float> r(cloud.radius);
    std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
    cell = 2.0 * r[r.size() / 2];
  }
  int depth = kMaxDepth;
  if (cell > 0) depth = int(std::ceil(std::log2(side / cell)));
  g.depth = std::clamp(depth, kChunkDepth, kMaxDepth);
  return g;
}

struct CellSum {
  std::uint64_t code = 0;
  double x = 0, y = 0, z = 0;
  double radius = 0;  // sum of the input radii
  std::uint64_t r = 0, g = 0, b = 0, n = 0;
  void add(const CellSum& o) {
    x += o.x; y += o.y; z += o.z; radius += o.radius;
    r += o.r; g += o.g; b += o.b; n += o.n;
  }
};

// The level's points from its cells (codes at depth `depth`) and its chunk ranges.
LodLevel make_level(const std::vector<CellSum>& cells, int depth, double cell_edge, const PointCloud& input) {
  LodLevel level;
  level.cell = float(cell_edge);
  PointCloud& p = level.points;
  p.origin = input.origin;
  p.has_file_color = input.has_file_color;
  p.reserve(cells.size());
  p.color.reserve(cells.size());
  p.radius.reserve(cells.size());
  const int shift = 3 * (depth - kChunkDepth);
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const CellSum& c = cells[i];
    const double inv = 1.0 / double(c.n);
    p.push(float(c.x * inv), float(c.y * inv), float(c.z * inv));
    p.color.push_back(pack_rgba(std::uint8_t((double(c.r) * inv) + 0.5), std::uint8_t((double(c.g) * inv) + 0.5),
                                std::uint8_t((double(c.b) * inv) + 0.5)));
    // A cell holding one sparse point keeps that point's own radius.
    const float radius = float(std::max(kLodRadiusPerCell * cell_edge, c.radius * inv));
    p.radius.push_back(radius);
    if (i == 0 || (c.code >> shift) != (cells[i - 1].code >> shift)) {
      level.chunk_begin.push_back(std::uint32_t(i));
      level.chunk_max_radius.push_back(radius);
    }
    level.chunk_max_radius.back() = std::max(level.chunk_max_radius.back(), radius);
  }
  level.chunk_begin.push_back(std::uint32_t(cells.size()));
  return level;
}

}  // namespace

Lod build_lod(const PointCloud& cloud, const LodBuildOptions& options) {
  PX_ASSERT(cloud.size() > 0 && cloud.color.size() == cloud.size() && cloud.radius.size() == cloud.size());
  PX_ASSERT(cloud.size() < (std::size_t(1) << 32));
  const Grid g = make_grid(cloud, options.finest_cell);
  const Ordered o = options.method == LodMethod::Octree ? lod_detail::order_by_octree(cloud, g)
                                                        : lod_detail::order_by_sort(cloud, g);
  const std::size_t n = cloud.size();
  Lod lod;
  lod.cube_min = {g.min[0], g.min[1], g.min[2]};
  lod.cube_side = g.side;
  lod.depth = g.depth;

  // Finest cells (depth B) from the sorted points; chunk bounds on the way.
  std::vector<CellSum> cells;
  const int chunk_shift = 3 * (g.depth - kChunkDepth);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t j = o.index[i];
    if (i == 0 || o.code[i] != o.code[i - 1]) cells.push_back(CellSum{o.code[i]});
    if (i == 0 || (o.code[i] >> chunk_shift) != (o.code[i - 1] >> chunk_shift)) {
      Bounds b;
      b.min = b.max = {cloud.x[j], cloud.y[j], cloud.z[j]};
      lod.chunk_bounds.push_back(b);
    }
    Bounds& b = lod.chunk_bounds.back();
    const float v[3] = {cloud.x[j], cloud.y[j], cloud.z[j]};
    for (int k = 0; k < 3; ++k) { b.min[k] = std::min(b.min[k], v[k]); b.max[k] = std::max(b.max[k], v[k]); }
    CellSum& c = cells.back();
    c.x += v[0]; c.y += v[1]; c.z += v[2];
    c.radius += cloud.radius[j];
    c.r += red(cloud.color[j]); c.g += green(cloud.color[j]); c.b += blue(cloud.color[j]);
    ++c.n;
  }

  if (options.keep_input) {
    LodLevel l0;
    PointCloud& p = l0.points;
    p.origin = cloud.origin;
    p.has_file_color = cloud.has_file_color;
    p.x.resize(n); p.y.resize(n); p.z.resize(n); p.color.resize(n); p.radius.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t j = o.index[i];
      p.x[i] = cloud.x[j]; p.y[i] = cloud.y[j]; p.z[i] = cloud.z[j];
      p.color[i] = cloud.color[j]; p.radius[i] = cloud.radius[j];
    }
    for (std::size_t i = 0; i < n; ++i)
      if (i == 0 || (o.code[i] >> chunk_shift) != (o.code[i - 1] >> chunk_shift)) l0.chunk_begin.push_back(std::uint32_t(i));
    l0.chunk_begin.push_back(std::uint32_t(n));
    for (std::size_t k = 0; k + 1 < l0.chunk_begin.size(); ++k)
      l0.chunk_max_radius.push_back(*std::max_element(p.radius.begin() + l0.chunk_begin[k], p.radius.begin() + l0.chunk_begin[k + 1]));
    lod.levels.push_back(std::move(l0));
  }

  // Depth B, B - 1, ..., the chunk depth: each level's cells merge runs of the finer one's.
  // A level that merges less than a tenth of the points of the finer one kept is skipped:
  // it would cost memory and splat nearly as many points (deep, sparse octrees).
  for (int depth = g.depth;; --depth) {
    const std::size_t finer = lod.levels.empty() ? 0 : lod.levels.back().size();
    if (depth == kChunkDepth || lod.levels.empty() || double(cells.size()) < 0.9 * double(finer))
      lod.levels.push_back(make_level(cells, depth, g.side / double(std::uint64_t(1) << depth), cloud));
    if (depth == kChunkDepth) break;
    std::vector<CellSum> coarser;
    for (const CellSum& c : cells) {
      const std::uint64_t parent = c.code >> 3;
      if (coarser.empty() || coarser.back().code != parent) coarser.push_back(CellSum{parent});
      coarser.back().add(c);
    }
    cells.swap(coarser);
  }
  return lod;
}

}  // namespace px
