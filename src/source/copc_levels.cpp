#include "source/copc_levels.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include <tbb/parallel_for.h>

#include "source/copc_view.h"

namespace px {
namespace {

// A key in the placed cube: its level and its cell along each display axis.
std::uint64_t packed(int level, std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  return (std::uint64_t(level) << 57) ^ (std::uint64_t(x) << 38) ^ (std::uint64_t(y) << 19) ^ std::uint64_t(z);
}

// A file point turned as turned_bounds turns the cube.
std::array<double, 3> turned(const std::array<double, 3>& p, Axis up) {
  if (up == Axis::Z) return {p[0], p[2], -p[1]};
  if (up == Axis::X) return {-p[1], p[0], p[2]};
  return p;
}

std::uint32_t spread3(std::uint32_t v) {  // the low 4 bits to every third bit
  std::uint32_t out = 0;
  for (int b = 0; b < 4; ++b) out |= ((v >> b) & 1u) << (3 * b);
  return out;
}

}  // namespace

StatusOr<Lod> lod_from_copc(const PointCloud& placed, const CopcNodesRead& read, const Placement& placement) {
  const std::size_t n = placed.size();
  std::size_t listed = 0;
  for (const CopcNode& node : read.nodes) listed += node.points;
  if (n == 0) return Status::error("COPC levels: no points read");
  if (listed != n)
    return Status::error("COPC levels: the nodes read hold " + std::to_string(listed) + " points, the cloud " + std::to_string(n));
  if (placed.color.size() != n) return Status::error("COPC levels: the points have no colour");
  const bool has_radius = placed.radius.size() == n;
  // The cube placed: a cube again (the turn permutes and flips axes; the placement scales).
  const CopcInfo& info = read.info;
  const double h = info.halfsize;
  const auto [tlo, thi] = turned_bounds({info.center[0] - h, info.center[1] - h, info.center[2] - h},
                                        {info.center[0] + h, info.center[1] + h, info.center[2] + h}, read.up);
  std::array<double, 3> lo;
  for (int k = 0; k < 3; ++k) lo[std::size_t(k)] = (tlo[std::size_t(k)] - placement.centre[std::size_t(k)]) * placement.scale;
  const double edge = 2.0 * h * placement.scale;
  if (!(edge > 0)) return Status::error("COPC levels: the octree's cube has no extent");
  int deepest = 0;
  for (const CopcNode& node : read.nodes) deepest = std::max(deepest, int(node.key.level));
  if (deepest > kMaxDepth) return Status::error("COPC levels: a node at level " + std::to_string(deepest) + ", deeper than " + std::to_string(kMaxDepth));
  // A place's cell at a level, clamped to the cube.
  const auto cell_of = [&](double v, int axis, int level) {
    const double k = std::floor((v - lo[std::size_t(axis)]) / edge * std::ldexp(1.0, level));
    const double top = std::ldexp(1.0, level) - 1.0;
    return std::uint32_t(std::clamp(k, 0.0, top));
  };
  // The nodes by their key in the placed cube (from their centres: away from any edge), and the
  // tree they make (the walk read every node's parent).
  std::unordered_map<std::uint64_t, std::uint32_t> by_key;
  by_key.reserve(read.nodes.size() * 2);
  const std::size_t nodes = read.nodes.size();
  std::vector<std::uint8_t> level_of(nodes);
  std::vector<std::array<std::uint32_t, 3>> key_of(nodes);
  for (std::size_t i = 0; i < nodes; ++i) {
    const CopcKey& k = read.nodes[i].key;
    const double e = std::ldexp(2.0 * h, -k.level);
    const std::array<double, 3> c = turned({info.center[0] - h + (k.x + 0.5) * e, info.center[1] - h + (k.y + 0.5) * e,
                                            info.center[2] - h + (k.z + 0.5) * e},
                                           read.up);
    std::array<std::uint32_t, 3>& key = key_of[i];
    for (int a = 0; a < 3; ++a) key[std::size_t(a)] = cell_of((c[std::size_t(a)] - placement.centre[std::size_t(a)]) * placement.scale, a, k.level);
    by_key[packed(k.level, key[0], key[1], key[2])] = std::uint32_t(i);
    level_of[i] = std::uint8_t(k.level);
  }
  constexpr std::uint32_t kNone = ~0u;
  std::vector<std::uint32_t> parent(nodes, kNone), child(nodes * 8, kNone);
  for (std::size_t i = 0; i < nodes; ++i) {
    const int l = level_of[i];
    if (l == 0) continue;
    const std::array<std::uint32_t, 3>& k = key_of[i];
    const auto it = by_key.find(packed(l - 1, k[0] >> 1, k[1] >> 1, k[2] >> 1));
    if (it == by_key.end()) return Status::error("COPC levels: node " + key_name(read.nodes[i].key) + " read without its parent");
    parent[i] = it->second;
    child[std::size_t(it->second) * 8 + ((k[0] & 1) << 2 | (k[1] & 1) << 1 | (k[2] & 1))] = std::uint32_t(i);
  }
  // Each point's node, the deepest node read around it (its own, or the descendant whose cube
  // holds it), and its chunk: from its cell at the deeper of those depths and the chunks'.
  std::vector<std::uint32_t> own(n);
  for (std::size_t i = 0, at = 0; i < nodes; ++i)
    for (std::uint32_t j = 0; j < read.nodes[i].points; ++j) own[at++] = std::uint32_t(i);
  const int fine = std::max(deepest, kChunkDepth);
  std::vector<std::uint32_t> deep(n);
  std::vector<std::uint16_t> chunk_code(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t p) {
    const std::uint32_t kx = cell_of(placed.x[p], 0, fine), ky = cell_of(placed.y[p], 1, fine), kz = cell_of(placed.z[p], 2, fine);
    std::uint32_t at = own[p];
    for (int d = level_of[at]; d < deepest; ++d) {
      const int shift = fine - d - 1;
      const std::uint32_t c = child[std::size_t(at) * 8 + ((kx >> shift & 1) << 2 | (ky >> shift & 1) << 1 | (kz >> shift & 1))];
      if (c == kNone) break;
      at = c;
    }
    deep[p] = at;
    const int shift = fine - kChunkDepth;
    chunk_code[p] = std::uint16_t(spread3(kx >> shift) << 2 | spread3(ky >> shift) << 1 | spread3(kz >> shift));
  });
  // Each node's sample spacing: that of the points in its cube at its depth or above (the
  // level's sample there: the node's and its ancestors'), by their occupancy (lod.h's rule) where
  // they are kSpacingCellPoints or more, else COPC's spacing at its depth.
  std::vector<std::uint32_t> in_cube(nodes, 0);
  for (std::size_t p = 0; p < n; ++p)
    for (std::uint32_t at = deep[p];; at = parent[at]) {
      ++in_cube[at];
      if (at == own[p]) break;
    }
  std::vector<float> spacing(nodes);
  for (std::size_t i = 0; i < nodes; ++i) {
    const int l = level_of[i];
    const double s = in_cube[i] >= kSpacingCellPoints ? kOccupancySpacing * std::ldexp(2.0 * h, -l) / std::sqrt(double(in_cube[i]))
                                                      : std::ldexp(info.spacing, -l);
    spacing[i] = float(s * placement.scale);
  }
  // The spacing around p at depth `level` (>= its own node's): its deepest node's, or that
  // node's ancestor's at `level`.
  const auto spacing_at = [&](std::size_t p, int level) {
    std::uint32_t at = deep[p];
    while (level_of[at] > level) at = parent[at];
    return spacing[at];
  };
  // The chunks occupied, in Morton order.
  constexpr std::size_t kCodes = std::size_t(1) << (3 * kChunkDepth);
  std::vector<std::uint32_t> chunk_of_code(kCodes, ~0u);
  for (std::size_t p = 0; p < n; ++p) chunk_of_code[chunk_code[p]] = 0;
  std::uint32_t chunks = 0;
  for (std::uint32_t& c : chunk_of_code)
    if (c == 0) c = chunks++;

  Lod lod;
  lod.method = LodMethod::Copc;
  lod.depth = deepest;
  lod.levels.resize(std::size_t(deepest) + 1);
  tbb::parallel_for(0, deepest + 1, [&](int j) {
    const int L = deepest - j;  // level j holds the nodes at depth <= L
    LodLevel& level = lod.levels[std::size_t(j)];
    std::vector<std::uint32_t>& begin = level.chunk_begin;
    begin.assign(std::size_t(chunks) + 1, 0);
    for (std::size_t p = 0; p < n; ++p)
      if (level_of[own[p]] <= L) ++begin[chunk_of_code[chunk_code[p]] + 1];
    for (std::size_t c = 0; c < chunks; ++c) begin[c + 1] += begin[c];
    const std::size_t m = begin[chunks];
    PointCloud& out = level.points;
    out.origin = placed.origin;
    out.has_file_color = placed.has_file_color;
    out.categorical_color = placed.categorical_color;
    for (auto* v : {&out.x, &out.y, &out.z, &out.radius}) v->resize(m);
    out.color.resize(m);
    level.chunk_max_radius.assign(chunks, 0.0f);
    std::vector<std::uint32_t> at(begin.begin(), begin.end() - 1);
    std::vector<float> spacings(m);
    for (std::size_t p = 0; p < n; ++p) {
      if (level_of[own[p]] > L) continue;
      const std::uint32_t c = chunk_of_code[chunk_code[p]];
      const std::uint32_t i = at[c]++;
      const float s = spacing_at(p, L);
      spacings[i] = s;
      out.x[i] = placed.x[p];
      out.y[i] = placed.y[p];
      out.z[i] = placed.z[p];
      out.color[i] = placed.color[p];
      const float r = kLodRadiusPerCell * s;
      out.radius[i] = has_radius ? (j == 0 ? placed.radius[p] : std::max(placed.radius[p], r)) : r;
      level.chunk_max_radius[c] = std::max(level.chunk_max_radius[c], out.radius[i]);
    }
    std::nth_element(spacings.begin(), spacings.begin() + std::ptrdiff_t(m / 2), spacings.end());
    level.cell = spacings[m / 2];
  });
  // A coarser level's cell is at least the finer's (the median spacings of levels whose nodes
  // fill their grids unevenly need not be).
  for (std::size_t j = 1; j < lod.levels.size(); ++j) lod.levels[j].cell = std::max(lod.levels[j].cell, lod.levels[j - 1].cell);
  // Each chunk's tight bounds: its points at the finest level (every point read).
  const LodLevel& finest = lod.levels.front();
  lod.chunk_bounds.resize(chunks);
  for (std::size_t c = 0; c < chunks; ++c) {
    Bounds& b = lod.chunk_bounds[c];
    const std::uint32_t b0 = finest.chunk_begin[c], b1 = finest.chunk_begin[c + 1];
    b.min = {finest.points.x[b0], finest.points.y[b0], finest.points.z[b0]};
    b.max = b.min;
    for (std::uint32_t i = b0 + 1; i < b1; ++i) {
      const float v[3] = {finest.points.x[i], finest.points.y[i], finest.points.z[i]};
      for (int k = 0; k < 3; ++k) {
        b.min[std::size_t(k)] = std::min(b.min[std::size_t(k)], v[k]);
        b.max[std::size_t(k)] = std::max(b.max[std::size_t(k)], v[k]);
      }
    }
  }
  return lod;
}

}  // namespace px
