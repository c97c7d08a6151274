// LodMethod::Hash: the points never move; they are summed into hashed cells in input order
// (a table per block of points, merged) and only the occupied cells are sorted. The streaming
// builder (lod_streaming.cpp) reads its cells out of such a table too.
#include <algorithm>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "lod/lod_internal.h"

namespace px::lod_detail {

void cells_by_hash(const PointCloud& cloud, const Grid& g, Lod& lod, LodBuilder::Scratch& s) {
  const std::size_t n = cloud.size();
  const double inv = 1.0 / g.cell();
  const std::uint32_t max_key = std::uint32_t((std::uint64_t(1) << g.depth) - 1);
  // One table per block of points (blocks keep the input's locality: consecutive points
  // mostly share a cell, which is then found without probing), merged at the end.
  const std::size_t blocks =
      std::min<std::size_t>(std::size_t(tbb::this_task_arena::max_concurrency()), std::max<std::size_t>(1, n / 65536));
  if (s.tables.size() < blocks) s.tables.resize(blocks);
  // Pass 1: each cell's front (largest z) and point count in the block's table, merged into
  // table 0. The codes are computed again in pass 2 rather than kept (8 bytes a point).
  const float slab = float(kLodFrontSlab * g.cell());
  const auto code_of = [&](std::size_t i) {
    return lod_detail::morton(lod_detail::cell_key(cloud.x[i], g.min[0], inv, max_key),
                              lod_detail::cell_key(cloud.y[i], g.min[1], inv, max_key),
                              lod_detail::cell_key(cloud.z[i], g.min[2], inv, max_key));
  };
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t t) {
    CellTable& table = s.tables[t];
    table.clear();
    std::uint64_t last = CellTable::kEmpty;
    HashCell* c = nullptr;
    for (std::size_t i = n * t / blocks, end = n * (t + 1) / blocks; i < end; ++i) {
      const std::uint64_t code = code_of(i);
      if (code != last) {
        c = &table.at(code);
        last = code;
      }
      c->front = std::max(c->front, cloud.z[i]);
      ++c->all;
    }
  });
  for (std::size_t t = 1; t < blocks; ++t)
    for (const HashCell& c : s.tables[t].slots())
      if (c.code != CellTable::kEmpty) {
        HashCell& a = s.tables[0].at(c.code);
        a.front = std::max(a.front, c.front);
        a.all += c.all;
      }
  // Each block's cells get the merged fronts (their counts are in table 0 now), so that pass 2
  // finds a point's cell and its front in one probe of its own table.
  const CellTable& fronts = s.tables[0];
  tbb::parallel_for(std::size_t(1), std::max<std::size_t>(blocks, 1), [&](std::size_t t) {
    for (HashCell& c : s.tables[t].slots())
      if (c.code != CellTable::kEmpty) {
        c.front = fronts.find(c.code).front;
        c.all = 0;
      }
  });
  // Pass 2: the sums of the points within the front slab of their cell.
  const bool has_radius = !cloud.radius.empty();
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t t) {
    CellTable& table = s.tables[t];
    std::uint64_t last = CellTable::kEmpty;
    HashCell* c = nullptr;
    float cut = 0;
    for (std::size_t i = n * t / blocks, end = n * (t + 1) / blocks; i < end; ++i) {
      const std::uint64_t code = code_of(i);
      if (code != last) {
        c = &table.find_mutable(code);
        cut = c->front - slab;
        last = code;
      }
      if (cloud.z[i] < cut) continue;
      c->x += cloud.x[i];
      c->y += cloud.y[i];
      c->z += cloud.z[i];
      if (has_radius) c->radius += cloud.radius[i];
      c->r += red(cloud.color[i]);
      c->g += green(cloud.color[i]);
      c->b += blue(cloud.color[i]);
      ++c->n;
    }
  });
  CellTable& all = s.tables[0];
  for (std::size_t t = 1; t < blocks; ++t)
    for (const HashCell& c : s.tables[t].slots())
      if (c.code != CellTable::kEmpty) all.add(c);
  cells_of_table(all, g, lod, s);
}

void cells_of_table(const CellTable& all, const Grid& g, Lod& lod, LodBuilder::Scratch& s, bool relative) {
  // Radix sort of (code, slot) over the 3B bits, then the cells in that order.
  s.code.clear();
  s.slot.clear();
  const std::vector<HashCell>& slots = all.slots();
  for (std::size_t i = 0; i < slots.size(); ++i)
    if (slots[i].code != CellTable::kEmpty) {
      s.code.push_back(slots[i].code);
      s.slot.push_back(std::uint32_t(i));
    }
  lod_detail::radix_sort(s.code, s.slot, 3 * g.depth, s.code_tmp, s.index_tmp);
  s.cells.resize(s.code.size());
  for (std::size_t i = 0; i < s.code.size(); ++i) {
    const HashCell& h = slots[s.slot[i]];
    s.cells[i] = CellSum{h.code, h.front, h.x, h.y, h.z, h.radius, h.r, h.g, h.b, h.n, h.all};
    if (relative) {
      const auto k = lod_detail::unmorton(h.code);
      s.cells[i].x += double(h.n) * (g.min[0] + double(k[0]) * g.cell());
      s.cells[i].y += double(h.n) * (g.min[1] + double(k[1]) * g.cell());
      s.cells[i].z += double(h.n) * (g.min[2] + double(k[2]) * g.cell());
    }
  }
  const int chunk_shift = 3 * (g.depth - kChunkDepth);
  const double cell = g.cell();
  for (std::size_t i = 0; i < s.cells.size(); ++i) {
    const auto k = lod_detail::unmorton(s.cells[i].code);
    Bounds box;
    for (int a = 0; a < 3; ++a) {
      box.min[a] = float(g.min[a] + double(k[std::size_t(a)]) * cell);
      box.max[a] = float(g.min[a] + double(k[std::size_t(a)] + 1) * cell);
    }
    if (i == 0 || (s.cells[i].code >> chunk_shift) != (s.cells[i - 1].code >> chunk_shift)) {
      lod.chunk_bounds.push_back(box);
      continue;
    }
    Bounds& b = lod.chunk_bounds.back();
    for (int a = 0; a < 3; ++a) {
      b.min[a] = std::min(b.min[a], box.min[a]);
      b.max[a] = std::max(b.max[a], box.max[a]);
    }
  }
}

}  // namespace px::lod_detail
