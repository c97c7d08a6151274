#include "lod/lod.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include <sys/mman.h>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/cpu.h"
#include "core/status.h"
#include "lod/lod_internal.h"

namespace px {
namespace lod_detail {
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

std::array<std::uint32_t, 3> unmorton(std::uint64_t code) {
  return {compact3(code >> 2), compact3(code >> 1), compact3(code)};
}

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
    for (std::size_t& c : count) { const std::size_t t = c; c = sum; sum += t; }
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t at = count[(code[i] >> shift) & (kBuckets - 1)]++;
      code_tmp[at] = code[i];
      index_tmp[at] = index[i];
    }
    code.swap(code_tmp);
    index.swap(index_tmp);
  }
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
  Ordered out;
  out.index.resize(n);
  for (std::size_t i = 0; i < n; ++i) out.index[i] = std::uint32_t(i);
  out.code = std::move(code);
  std::vector<std::uint64_t> code_tmp;
  std::vector<std::uint32_t> index_tmp;
  radix_sort(out.code, out.index, 3 * g.depth, code_tmp, index_tmp);
  return out;
}

}  // namespace lod_detail

namespace {

// Asks the kernel to back a large fresh array with 2 MiB pages (io/file_io.h's reserve_points
// does the same for clouds): first-touch faults are most of what filling it costs under a
// hypervisor. A hint: ignored where transparent huge pages are off.
void huge_pages(void* p, std::size_t bytes) {
  constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20;
  const std::uintptr_t a = (reinterpret_cast<std::uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t b = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kHuge - 1);
  if (b > a) ::madvise(reinterpret_cast<void*>(a), b - a, MADV_HUGEPAGE);
}

using lod_detail::ChunkKeys;
using lod_detail::Grid;
using lod_detail::kKeyBatch;
using lod_detail::kTableDepth;
using lod_detail::Ordered;

Grid make_grid(const Bounds& b, double cell) {
  const auto e = b.extent();
  Grid g;
  double side = std::max({double(e[0]), double(e[1]), double(e[2])});
  // A margin so the farthest point falls inside the last cell; a floor for clouds with no
  // extent (one point, or all identical).
  side = std::max(side * (1.0 + 1e-6), 1e-6);
  for (int k = 0; k < 3; ++k) g.min[k] = double(b.min[k]);
  g.side = side;
  int depth = kMaxDepth;
  if (cell > 0) depth = int(std::ceil(std::log2(side / cell)));
  g.depth = std::clamp(depth, kChunkDepth, kMaxDepth);
  return g;
}

// bounds(cloud), blocks of points in parallel (a frame's builds ask for them every time).
Bounds bounds_in_parallel(const PointCloud& cloud) {
  constexpr std::size_t kMostBlocks = 64;
  const std::size_t n = cloud.size();
  const std::size_t blocks = std::min({kMostBlocks, std::size_t(tbb::this_task_arena::max_concurrency()),
                                       std::max<std::size_t>(1, n / 262144)});
  if (blocks == 1) return bounds(cloud);
  std::array<Bounds, kMostBlocks> part;
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t t) { part[t] = bounds(cloud, n * t / blocks, n * (t + 1) / blocks); });
  Bounds b = part[0];
  for (std::size_t t = 1; t < blocks; ++t)
    for (int k = 0; k < 3; ++k) {
      b.min[k] = std::min(b.min[k], part[t].min[k]);
      b.max[k] = std::max(b.max[k], part[t].max[k]);
    }
  return b;
}

Grid make_grid(const PointCloud& cloud, float finest_cell) {
  double cell = finest_cell;
  if (!(cell > 0)) {
    std::vector<float> r(cloud.radius);
    std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
    cell = 2.0 * r[r.size() / 2];
  }
  return make_grid(bounds_in_parallel(cloud), cell);
}

struct CellSum {
  std::uint64_t code = 0;
  float front = -std::numeric_limits<float>::infinity();  // largest z (nearest the viewer) summed
  double x = 0, y = 0, z = 0;
  double radius = 0;  // sum of the input radii (0 for input without radii)
  std::uint64_t r = 0, g = 0, b = 0, n = 0;
  std::uint64_t all = 0;  // every input point in the cell, in its front slab or not
  void add(const CellSum& o) {
    x += o.x; y += o.y; z += o.z; radius += o.radius;
    r += o.r; g += o.g; b += o.b; n += o.n;
  }
};

// A voxel level's point from its cell: the mean of the points summed (those in the cell's
// front slab), with the radius from the cell edge (a cell holding one sparse point keeps that
// point's own radius).
struct LevelPoint {
  float x, y, z;
  Rgba8 color;
  float radius;
};
// (The counts converted as signed: the same values, without the x86-64 baseline's branches
// for unsigned 64-bit conversions.)
inline LevelPoint level_point(const CellSum& c, double cell_edge) {
  const auto f = [](std::uint64_t v) { return double(std::int64_t(v)); };
  const double inv = 1.0 / f(c.n);
  return {float(c.x * inv), float(c.y * inv), float(c.z * inv),
          pack_rgba(std::uint8_t((f(c.r) * inv) + 0.5), std::uint8_t((f(c.g) * inv) + 0.5), std::uint8_t((f(c.b) * inv) + 0.5)),
          float(std::max(kLodRadiusPerCell * cell_edge, c.radius * inv))};
}

// The parents of cells[0..n) (Morton order, codes one depth finer) into out (room for n),
// in Morton order: each the children whose front lies within slab of the parent's front.
// Returns how many.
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

// The front slab of the cells at `depth`.
float front_slab(const Grid& g, int depth) { return float(kLodFrontSlab * g.side / double(std::uint64_t(1) << depth)); }

// Empties a level for its points to be written again, keeping its arrays' memory.
void clear_level(const PointCloud& input, double cell_edge, LodLevel& level) {
  level.cell = float(cell_edge);
  PointCloud& p = level.points;
  p.origin = input.origin;
  p.has_file_color = input.has_file_color;
  level.chunk_begin.clear();
  level.chunk_max_radius.clear();
}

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

// A hashed cell: float sums (a cell of the per-frame builder holds a few dozen points at
// most: float keeps them to 1e-6 of the cell) keep a slot at 40 bytes.
struct HashCell {
  std::uint64_t code;
  float front;  // largest z of the cell's points
  float x, y, z, radius;
  std::uint32_t r, g, b, n;
  std::uint32_t all;  // every point of the cell (pass 1)
};
constexpr float kNoFront = -std::numeric_limits<float>::infinity();

// Open addressing over Morton codes, for the hashing builder.
class CellTable {
 public:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t(0);
  explicit CellTable(std::size_t capacity_pow2 = 1 << 14) { reset(capacity_pow2); }
  // Empty, keeping the capacity the last build grew to (no rehashing the next frame).
  void clear() {
    std::fill(slots_.begin(), slots_.end(), HashCell{kEmpty, kNoFront, 0, 0, 0, 0, 0, 0, 0, 0, 0});
    used_ = 0;
  }
  HashCell& at(std::uint64_t code) {
    if (2 * (used_ + 1) > slots_.size()) grow();
    std::size_t i = slot(code);
    while (slots_[i].code != code && slots_[i].code != kEmpty) i = (i + 1) & mask_;
    if (slots_[i].code == kEmpty) { slots_[i].code = code; ++used_; }
    return slots_[i];
  }
  // The cell of code, which must be present (no insertion: safe to share between threads).
  const HashCell& find(std::uint64_t code) const {
    std::size_t i = slot(code);
    while (slots_[i].code != code) i = (i + 1) & mask_;
    return slots_[i];
  }
  HashCell& find_mutable(std::uint64_t code) { return const_cast<HashCell&>(find(code)); }
  void add(const HashCell& c) {
    HashCell& t = at(c.code);
    t.front = std::max(t.front, c.front);
    t.x += c.x; t.y += c.y; t.z += c.z; t.radius += c.radius;
    t.r += c.r; t.g += c.g; t.b += c.b; t.n += c.n;
    t.all += c.all;
  }
  const std::vector<HashCell>& slots() const { return slots_; }
  std::vector<HashCell>& slots() { return slots_; }
  std::size_t used() const { return used_; }

 private:
  std::size_t slot(std::uint64_t code) const { return std::size_t((code * 0x9E3779B97F4A7C15ull) >> shift_); }
  void reset(std::size_t capacity) {
    slots_.assign(capacity, HashCell{kEmpty, kNoFront, 0, 0, 0, 0, 0, 0, 0, 0, 0});
    mask_ = capacity - 1;
    shift_ = 64 - std::countr_zero(capacity);
    used_ = 0;
  }
  void grow() {
    std::vector<HashCell> old = std::move(slots_);
    reset(old.size() * 2);
    for (const HashCell& c : old)
      if (c.code != kEmpty) add(c);
  }
  std::vector<HashCell> slots_;
  std::size_t mask_ = 0, used_ = 0;
  int shift_ = 64;
};

// A point as the counting sort moves it: its payload travels with it, so a chunk reads its
// points in order from one array instead of gathering them from five; key: its finest cell's
// code within the chunk where that fits 32 bits (the table's index).
struct ChunkPoint {
  float x, y, z;
  Rgba8 color;
  float radius;  // 0 for input without radii
  std::uint32_t key;
};

// A chunk's levels as its own build leaves them, before they are laid out.
struct ChunkLevels {
  std::vector<LevelPoint> points;   // every depth's points, the finest first
  std::vector<std::uint32_t> begin; // depth d's: [begin[B - d], begin[B - d + 1])
  std::vector<float> max_radius;    // per depth, the finest first
  Bounds bounds;                    // of the chunk's input points
};

// A finest cell as a chunk's table sums it: one cache line (a CellSum spans two). Its counts
// fit 32 bits in a chunk of fewer than kFineSumPoints points (255 a colour channel a point).
struct alignas(64) FineSum {
  float front;
  std::uint32_t all;
  std::uint32_t r = 0, g = 0, b = 0, n = 0;
  double x = 0, y = 0, z = 0, radius = 0;
};
constexpr std::size_t kFineSumPoints = std::size_t(1) << 24;

// One thread's scratch for building chunks.
struct ChunkWork {
  std::vector<std::uint64_t> occupied, summary;  // the table's bitmap, a bit a cell; a bit per word of it
  std::vector<std::uint32_t> slot;               // per cell code: its entry in fine (where occupied)
  std::vector<FineSum> fine;                     // the finest cells as met
  std::vector<CellSum> cells, coarser;           // Morton order
  std::vector<std::uint64_t> code, code_tmp;     // the sort's (octrees too deep for the table)
  std::vector<std::uint32_t> index, index_tmp;
};

// What the sort by chunks keeps from one build to the next.
struct ChunkScratch {
  std::vector<std::vector<std::uint32_t>> block_count;  // per block of input points, per chunk
  std::vector<std::size_t> begin;                       // per chunk: its first point in chunk order
  std::vector<std::size_t> occupied;                    // the chunks with points
  std::unique_ptr<ChunkPoint[]> order;                  // points in chunk order
  std::size_t order_capacity = 0;
  std::vector<ChunkLevels> chunks;                      // per occupied chunk
  tbb::enumerable_thread_specific<ChunkWork> work;
};

}  // namespace

// What a builder keeps from one build to the next.
struct LodBuilder::Scratch {
  std::vector<CellTable> tables;
  std::vector<std::uint64_t> code, code_tmp;
  std::vector<std::uint32_t> slot, index_tmp;
  std::vector<CellSum> cells, coarser;
  std::vector<std::uint64_t> chunk_points;  // input points per chunk (input without radii)
  ChunkScratch chunks;  // levels_by_chunks
  std::vector<LodLevel> old_levels;  // the last build's levels, while the next is built from their arrays
  bool once = false;  // build_lod's: nothing is kept for another build
};

namespace {

// Finest cells by hashing, in Morton order, into s.cells; chunk bounds are the union of
// their cells.
// relative: the table's position sums are offsets from each cell's low corner (the streaming
// builder's, so that a float sum of thousands of points keeps its precision).
void cells_of_table(const CellTable& all, const Grid& g, Lod& lod, LodBuilder::Scratch& s, bool relative = false);

void cells_by_hash(const PointCloud& cloud, const Grid& g, Lod& lod, LodBuilder::Scratch& s) {
  const std::size_t n = cloud.size();
  const double inv = 1.0 / g.cell();
  const std::uint32_t max_key = std::uint32_t((std::uint64_t(1) << g.depth) - 1);
  // One table per block of points (blocks keep the input's locality: consecutive points
  // mostly share a cell, which is then found without probing), merged at the end.
  const std::size_t blocks = std::min<std::size_t>(std::size_t(tbb::this_task_arena::max_concurrency()),
                                                   std::max<std::size_t>(1, n / 65536));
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
      if (code != last) { c = &table.at(code); last = code; }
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
      c->x += cloud.x[i]; c->y += cloud.y[i]; c->z += cloud.z[i];
      if (has_radius) c->radius += cloud.radius[i];
      c->r += red(cloud.color[i]); c->g += green(cloud.color[i]); c->b += blue(cloud.color[i]);
      ++c->n;
    }
  });
  CellTable& all = s.tables[0];
  for (std::size_t t = 1; t < blocks; ++t)
    for (const HashCell& c : s.tables[t].slots())
      if (c.code != CellTable::kEmpty) all.add(c);
  cells_of_table(all, g, lod, s);
}

// The finest cells of a table in Morton order, into s.cells; chunk bounds are the union of
// their cells.
void cells_of_table(const CellTable& all, const Grid& g, Lod& lod, LodBuilder::Scratch& s, bool relative) {
  // Radix sort of (code, slot) over the 3B bits, then the cells in that order.
  s.code.clear();
  s.slot.clear();
  const std::vector<HashCell>& slots = all.slots();
  for (std::size_t i = 0; i < slots.size(); ++i)
    if (slots[i].code != CellTable::kEmpty) { s.code.push_back(slots[i].code); s.slot.push_back(std::uint32_t(i)); }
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
    for (int a = 0; a < 3; ++a) { b.min[a] = std::min(b.min[a], box.min[a]); b.max[a] = std::max(b.max[a], box.max[a]); }
  }
}

// The cells of points in Morton order (index[i] with code[i], i < n), appended to cells, and
// the bounds of each chunk's points (a bound pushed to chunk_bounds where the chunk changes).
void cells_of_run(const PointCloud& cloud, const std::uint32_t* index, const std::uint64_t* code, std::size_t n,
                  const Grid& g, std::vector<CellSum>& cells, std::vector<Bounds>& chunk_bounds) {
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
      for (int k = 0; k < 3; ++k) { b.min[k] = std::min(b.min[k], v[k]); b.max[k] = std::max(b.max[k], v[k]); }
      c.front = std::max(c.front, v[2]);
    }
    c.all = i1 - i0;
    for (std::size_t i = i0; i < i1; ++i) {  // the points within the front slab
      const std::uint32_t j = index[i];
      if (cloud.z[j] < c.front - slab) continue;
      c.x += cloud.x[j]; c.y += cloud.y[j]; c.z += cloud.z[j];
      if (has_radius) c.radius += cloud.radius[j];
      c.r += red(cloud.color[j]); c.g += green(cloud.color[j]); c.b += blue(cloud.color[j]);
      ++c.n;
    }
    cells.push_back(c);
    i0 = i1;
  }
}

// The sort by chunks (Sort without level 0: frames that change, a still scan whose radii come
// from its cells). A counting sort moves every point, with its payload, into chunk order
// (two streaming passes over the input: the counts, then the moves, stable); each chunk then
// builds all its levels on its own, in cache, the chunks in parallel: every cell of every
// level lies in one chunk. Its finest cells come from a table indexed by the cell's code
// within the chunk (a bit per cell says it is occupied, so they are read back in Morton
// order without sorting; the points are visited in input order, so each cell sums them in
// the order the sort of every point would), or, for octrees too deep for a table, from a
// radix sort of the chunk's points. The levels are then laid out from the chunks' counts.
// The same levels and tight chunk bounds as sorting every point (cells_from_order), bit for
// bit.

// The finest cells of one chunk's points (p[0..m), input order) into w.cells[0..return) in
// Morton order (codes within the chunk), and the points' bounds.
std::size_t chunk_finest_cells(const ChunkPoint* p, std::size_t m, const Grid& g, ChunkWork& w, Bounds& box) {
  const int low = g.depth - kChunkDepth;
  const float slab = float(kLodFrontSlab * g.cell());
  // A chunk has at most as many cells as points. Both arrays only ever grow (they are
  // swapped level after level).
  if (w.cells.size() < m) w.cells.resize(m);
  if (w.coarser.size() < m) w.coarser.resize(m);
  CellSum* cells = w.cells.data();
  std::size_t count = 0;
  float lo[3] = {p[0].x, p[0].y, p[0].z}, hi[3] = {p[0].x, p[0].y, p[0].z};
  // A cell's sums: the points within its front slab, in input order.
  const auto add = [](CellSum& s, const ChunkPoint& q) {
    s.x += q.x; s.y += q.y; s.z += q.z;
    s.radius += q.radius;  // 0 without radii: the sum stays 0
    s.r += red(q.color); s.g += green(q.color); s.b += blue(q.color);
    ++s.n;
  };
  if (low <= kTableDepth && m < kFineSumPoints) {
    const std::size_t words = std::max<std::size_t>(1, (std::size_t(1) << (3 * low)) >> 6);
    if (w.occupied.size() < words) {  // all clear between chunks: each word is cleared as it is read
      w.occupied.assign(words, 0);
      w.summary.assign((words + 63) / 64, 0);
      w.slot.resize(std::size_t(1) << (3 * low));
    }
    if (w.fine.size() < m) w.fine.resize(m);
    std::uint64_t* occupied = w.occupied.data();
    std::uint64_t* summary = w.summary.data();
    std::uint32_t* slot = w.slot.data();
    FineSum* fine = w.fine.data();
    // Each cell's front and count, its entry numbered as met.
    std::uint32_t met = 0;
    for (std::size_t i = 0; i < m; ++i) {
      const ChunkPoint& q = p[i];
      const std::uint32_t c = q.key;
      lo[0] = std::min(lo[0], q.x); hi[0] = std::max(hi[0], q.x);
      lo[1] = std::min(lo[1], q.y); hi[1] = std::max(hi[1], q.y);
      lo[2] = std::min(lo[2], q.z); hi[2] = std::max(hi[2], q.z);
      const std::uint64_t bit = std::uint64_t(1) << (c & 63);
      if (occupied[c >> 6] & bit) {
        FineSum& f = fine[slot[c]];
        f.front = std::max(f.front, q.z);
        ++f.all;
        continue;
      }
      occupied[c >> 6] |= bit;
      summary[c >> 12] |= std::uint64_t(1) << ((c >> 6) & 63);
      slot[c] = met;
      fine[met++] = FineSum{q.z, 1};
    }
    box.min = {lo[0], lo[1], lo[2]};
    box.max = {hi[0], hi[1], hi[2]};
    for (std::size_t i = 0; i < m; ++i) {  // the sums of the points within their cell's front slab, in input order
      const ChunkPoint& q = p[i];
      FineSum& f = fine[slot[q.key]];
      if (q.z < f.front - slab) continue;
      f.x += q.x; f.y += q.y; f.z += q.z;
      f.radius += q.radius;  // 0 without radii: the sum stays 0
      f.r += red(q.color); f.g += green(q.color); f.b += blue(q.color);
      ++f.n;
    }
    // The occupied cells in code order (Morton order).
    for (std::size_t sw = 0; sw < (words + 63) / 64; ++sw) {
      for (std::uint64_t sb = summary[sw]; sb; sb &= sb - 1) {
        const std::size_t word = sw * 64 + std::size_t(std::countr_zero(sb));
        for (std::uint64_t b = occupied[word]; b; b &= b - 1) {
          const std::size_t code = word * 64 + std::size_t(std::countr_zero(b));
          const FineSum& f = fine[slot[code]];
          CellSum& s = cells[count++];
          s.code = code;
          s.front = f.front;
          s.x = f.x; s.y = f.y; s.z = f.z; s.radius = f.radius;
          s.r = f.r; s.g = f.g; s.b = f.b; s.n = f.n;
          s.all = f.all;
        }
        occupied[word] = 0;
      }
      summary[sw] = 0;
    }
    return count;
  }
  // Too deep for a table: a radix sort of the codes (stable), then runs of equal codes.
  const double inv = 1.0 / g.cell();
  const std::uint32_t max_key = std::uint32_t((std::uint64_t(1) << g.depth) - 1), mask = (1u << low) - 1;
  w.code.resize(m);
  w.index.resize(m);
  for (std::size_t i = 0; i < m; ++i) {
    w.code[i] = lod_detail::morton(lod_detail::cell_key(p[i].x, g.min[0], inv, max_key) & mask,
                                   lod_detail::cell_key(p[i].y, g.min[1], inv, max_key) & mask,
                                   lod_detail::cell_key(p[i].z, g.min[2], inv, max_key) & mask);
    w.index[i] = std::uint32_t(i);
  }
  lod_detail::radix_sort(w.code, w.index, 3 * low, w.code_tmp, w.index_tmp);
  for (std::size_t i = 0; i < m; ++i) {
    lo[0] = std::min(lo[0], p[i].x); hi[0] = std::max(hi[0], p[i].x);
    lo[1] = std::min(lo[1], p[i].y); hi[1] = std::max(hi[1], p[i].y);
    lo[2] = std::min(lo[2], p[i].z); hi[2] = std::max(hi[2], p[i].z);
  }
  box.min = {lo[0], lo[1], lo[2]};
  box.max = {hi[0], hi[1], hi[2]};
  for (std::size_t i0 = 0; i0 < m;) {
    std::size_t i1 = i0 + 1;
    while (i1 < m && w.code[i1] == w.code[i0]) ++i1;
    CellSum& c = cells[count++];
    c = CellSum{w.code[i0]};
    for (std::size_t i = i0; i < i1; ++i) c.front = std::max(c.front, p[w.index[i]].z);
    c.all = i1 - i0;
    for (std::size_t i = i0; i < i1; ++i)
      if (p[w.index[i]].z >= c.front - slab) add(c, p[w.index[i]]);
    i0 = i1;
  }
  return count;
}

// One chunk's levels, from its finest depth B to the chunk depth (one cell), into out.
void build_chunk(const ChunkPoint* p, std::size_t m, const Grid& g, ChunkWork& w, ChunkLevels& out) {
  std::size_t cells = chunk_finest_cells(p, m, g, w, out.bounds);
  out.begin.clear();
  out.max_radius.clear();
  std::size_t at = 0;
  for (int depth = g.depth;; --depth) {
    const double edge = g.side / double(std::uint64_t(1) << depth);
    out.begin.push_back(std::uint32_t(at));
    if (out.points.size() < at + cells) out.points.resize(std::max(at + cells, 2 * out.points.size()));
    float max_radius = 0;
    for (std::size_t i = 0; i < cells; ++i) {
      const LevelPoint q = level_point(w.cells[i], edge);
      out.points[at++] = q;
      max_radius = std::max(max_radius, q.radius);
    }
    out.max_radius.push_back(max_radius);
    if (depth == kChunkDepth) break;
    cells = merge_children(w.cells.data(), cells, front_slab(g, depth - 1), w.coarser.data());
    w.cells.swap(w.coarser);
  }
  out.begin.push_back(std::uint32_t(at));
}

}  // namespace

namespace lod_detail {
namespace {

// chunk_keys' body, compiled into each build below: lanes of doubles and 32-bit integers,
// the same IEEE and integer operations in every build (a difference and a product: nothing
// to contract), so every build gives the same keys (tests/lod/lod_test.cpp).
[[gnu::always_inline]] inline void chunk_keys_body(const PointCloud& cloud, std::size_t i, std::size_t m, const Grid& g,
                                                   ChunkKeys& k) {
  const double inv = 1.0 / g.cell(), top = double((std::uint64_t(1) << g.depth) - 1);
  const float* v[3] = {cloud.x.data() + i, cloud.y.data() + i, cloud.z.data() + i};
  for (int a = 0; a < 3; ++a) {  // cell_key, clamped first and then truncated: the same for finite input
    const double lo = g.min[a];
    std::uint32_t* out = k.axis[a];
    for (std::size_t j = 0; j < m; ++j) out[j] = std::uint32_t(std::int32_t(std::min(std::max((double(v[a][j]) - lo) * inv, 0.0), top)));
  }
  const int low = g.depth - kChunkDepth;
  if (low <= kTableDepth) {  // the whole 3 x B bit code: its top 12 bits the chunk, the rest the key
    const int shift = 3 * low;
    const std::uint32_t mask = (1u << shift) - 1;
    for (std::size_t j = 0; j < m; ++j) {
      const std::uint32_t c = spread10(k.axis[0][j]) << 2 | spread10(k.axis[1][j]) << 1 | spread10(k.axis[2][j]);
      k.chunk[j] = c >> shift;
      k.key[j] = c & mask;
    }
    return;
  }
  for (std::size_t j = 0; j < m; ++j) {  // only the chunk: the chunk's sort computes its codes
    k.chunk[j] = spread4(k.axis[0][j] >> low) << 2 | spread4(k.axis[1][j] >> low) << 1 | spread4(k.axis[2][j] >> low);
    k.key[j] = 0;
  }
}

}  // namespace

void chunk_keys_base(const PointCloud& cloud, std::size_t i, std::size_t m, const Grid& g, ChunkKeys& k) {
  chunk_keys_body(cloud, i, m, g, k);
}
#if PX_LOD_HAVE_V4
[[gnu::target("arch=x86-64-v4")]] void chunk_keys_v4(const PointCloud& cloud, std::size_t i, std::size_t m, const Grid& g,
                                                     ChunkKeys& k) {
  chunk_keys_body(cloud, i, m, g, k);
}
#endif
bool have_v4() { return PX_LOD_HAVE_V4 && use_x86_64_v4(); }

ChunkKeysBuild chunk_keys_build() {
#if PX_LOD_HAVE_V4
  if (have_v4()) return chunk_keys_v4;
#endif
  return chunk_keys_base;
}

}  // namespace lod_detail

namespace {

// All voxel levels by chunks (above), into lod (levels from `old`'s arrays where it has them)
// and s.chunk_points (each chunk's input points).
void levels_by_chunks(const PointCloud& cloud, const Grid& g, std::vector<LodLevel>& old, Lod& lod,
                      LodBuilder::Scratch& s, const std::function<void(std::size_t, std::size_t)>& progress) {
  const std::size_t n = cloud.size();
  const int low = g.depth - kChunkDepth;  // key bits below a chunk, per axis
  constexpr std::size_t kChunks = std::size_t(1) << (3 * kChunkDepth);
  ChunkScratch& cs = s.chunks;
  // Per block of points, its count in each chunk; the offsets block after block within a chunk
  // keep the sort stable.
  const std::size_t blocks = std::min<std::size_t>(std::size_t(tbb::this_task_arena::max_concurrency()),
                                                   std::max<std::size_t>(1, n / 65536));
  std::vector<std::vector<std::uint32_t>>& count = cs.block_count;
  count.resize(blocks);
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t t) {
    count[t].assign(4 * kChunks, 0);
    ChunkKeys k;
    const lod_detail::ChunkKeysBuild chunk_keys = lod_detail::chunk_keys_build();
    for (std::size_t i = n * t / blocks, end = n * (t + 1) / blocks; i < end; i += kKeyBatch) {
      const std::size_t m = std::min(kKeyBatch, end - i);
      chunk_keys(cloud, i, m, g, k);
      // Four counts a chunk, a point in four to each: an increment in memory right after
      // another of the same count would wait for it (consecutive points share a chunk often,
      // in runs too short and irregular to count in a register).
      std::uint32_t* c = count[t].data();
      std::size_t j = 0;
      for (; j + 4 <= m; j += 4) {
        ++c[k.chunk[j]];
        ++c[kChunks + k.chunk[j + 1]];
        ++c[2 * kChunks + k.chunk[j + 2]];
        ++c[3 * kChunks + k.chunk[j + 3]];
      }
      for (; j < m; ++j) ++c[k.chunk[j]];
    }
    for (std::size_t q = 0; q < kChunks; ++q)
      count[t][q] += count[t][kChunks + q] + count[t][2 * kChunks + q] + count[t][3 * kChunks + q];
  });
  std::vector<std::size_t>& begin = cs.begin;
  begin.assign(kChunks + 1, 0);
  std::size_t sum = 0;
  for (std::size_t k = 0; k < kChunks; ++k) {
    begin[k] = sum;
    for (std::size_t t = 0; t < blocks; ++t) {
      const std::uint32_t c = count[t][k];
      count[t][k] = std::uint32_t(sum);
      sum += c;
    }
  }
  begin[kChunks] = sum;
  std::vector<std::size_t>& occupied = cs.occupied;
  occupied.clear();
  std::size_t largest = 0;
  for (std::size_t k = 0; k < kChunks; ++k)
    if (begin[k + 1] > begin[k]) {
      occupied.push_back(k);
      largest = std::max(largest, begin[k + 1] - begin[k]);
    }
  // The chunks in groups of consecutive ones, each group's points moved and built before the
  // next: a build done once (a still scan) holds a sixth of the points at a time (4 bytes a
  // point), for more passes over the keys; one kept from frame to frame, all of them at once.
  const std::size_t cap = s.once ? std::max(largest, n / 6 + 1) : n;
  if (cs.order_capacity < cap) {  // every entry is written before it is read: not zeroed
    cs.order.reset(new ChunkPoint[cap]);
    cs.order_capacity = cap;
    huge_pages(cs.order.get(), cap * sizeof(ChunkPoint));
  }
  ChunkPoint* order = cs.order.get();
  if (cs.chunks.size() < occupied.size()) cs.chunks.resize(occupied.size());
  const bool has_radius = !cloud.radius.empty();
  for (std::size_t c0 = 0; c0 < occupied.size();) {
    std::size_t c1 = c0 + 1;
    while (c1 < occupied.size() && begin[occupied[c1] + 1] - begin[occupied[c0]] <= cap) ++c1;
    const std::size_t k0 = occupied[c0], k1 = occupied[c1 - 1] + 1, base = begin[k0];
    tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t t) {
      std::uint32_t* at = count[t].data();
      ChunkKeys k;
      const lod_detail::ChunkKeysBuild chunk_keys = lod_detail::chunk_keys_build();
      for (std::size_t i0 = n * t / blocks, end = n * (t + 1) / blocks; i0 < end; i0 += kKeyBatch) {
        const std::size_t m = std::min(kKeyBatch, end - i0);
        chunk_keys(cloud, i0, m, g, k);
        // Each point's place first (the increments wait on each other where consecutive points
        // share a chunk), then the moves, which do not.
        std::uint32_t place[kKeyBatch];
        for (std::size_t j = 0; j < m; ++j) {
          const std::uint32_t c = k.chunk[j];
          place[j] = c >= k0 && c < k1 ? at[c]++ : ~0u;
        }
        for (std::size_t j = 0; j < m; ++j) {
          if (place[j] == ~0u) continue;
          const std::size_t i = i0 + j;
          ChunkPoint& q = order[place[j] - base];
          q.x = cloud.x[i]; q.y = cloud.y[i]; q.z = cloud.z[i];
          q.color = cloud.color[i];
          q.radius = has_radius ? cloud.radius[i] : 0.0f;
          q.key = k.key[j];
        }
      }
    });
    tbb::parallel_for(c0, c1, [&](std::size_t c) {
      const std::size_t k = occupied[c];
      build_chunk(order + (begin[k] - base), begin[k + 1] - begin[k], g, cs.work.local(), cs.chunks[c]);
    });
    if (progress) progress(begin[k1], n);
    c0 = c1;
  }
  if (s.once) {  // no next build to keep it for: freed before the levels are laid out
    cs.order.reset();
    cs.order_capacity = 0;
    cs.work.clear();
  }
  // The levels: every depth from B to the chunk depth, less those that merge less than a tenth
  // of the points of the finer one kept (fold_levels' rule); each chunk's points copied to its
  // place in each.
  const std::vector<ChunkLevels>& chunks = cs.chunks;
  const std::size_t chunk_count = occupied.size(), depths = std::size_t(low) + 1;
  std::array<std::size_t, kMaxDepth + 1> kept;  // depth index (B - d) of each level, finest first
  std::size_t levels = 0;
  for (std::size_t l = 0, finer = 0; l < depths; ++l) {
    std::size_t points = 0;
    for (std::size_t c = 0; c < chunk_count; ++c) points += chunks[c].begin[l + 1] - chunks[c].begin[l];
    if (l + 1 == depths || levels == 0 || double(points) < 0.9 * double(finer)) {
      kept[levels++] = l;
      finer = points;
    }
  }
  for (std::size_t j = 0; j < levels; ++j) {
    const std::size_t l = kept[j];
    lod.levels.push_back(j < old.size() ? std::move(old[j]) : LodLevel{});
    LodLevel& level = lod.levels.back();
    clear_level(cloud, g.side / double(std::uint64_t(1) << (g.depth - int(l))), level);
    level.chunk_begin.resize(chunk_count + 1);
    level.chunk_max_radius.resize(chunk_count);
    std::uint32_t at = 0;
    for (std::size_t c = 0; c < chunk_count; ++c) {
      level.chunk_begin[c] = at;
      level.chunk_max_radius[c] = chunks[c].max_radius[l];
      at += chunks[c].begin[l + 1] - chunks[c].begin[l];
    }
    level.chunk_begin[chunk_count] = at;
    PointCloud& p = level.points;
    for (auto* v : {&p.x, &p.y, &p.z, &p.radius}) v->resize(at);
    p.color.resize(at);
  }
  tbb::parallel_for(std::size_t(0), chunk_count, [&](std::size_t c) {
    for (std::size_t j = 0; j < levels; ++j) {
      const std::size_t l = kept[j];
      PointCloud& p = lod.levels[j].points;
      const std::size_t to = lod.levels[j].chunk_begin[c];
      const LevelPoint* q = chunks[c].points.data() + chunks[c].begin[l];
      for (std::size_t i = 0, m = chunks[c].begin[l + 1] - chunks[c].begin[l]; i < m; ++i) {
        p.x[to + i] = q[i].x; p.y[to + i] = q[i].y; p.z[to + i] = q[i].z;
        p.color[to + i] = q[i].color; p.radius[to + i] = q[i].radius;
      }
    }
  });
  s.chunk_points.resize(chunk_count);
  for (std::size_t c = 0; c < chunk_count; ++c) {
    lod.chunk_bounds.push_back(chunks[c].bounds);
    s.chunk_points[c] = begin[occupied[c] + 1] - begin[occupied[c]];
  }
  if (s.once) cs.chunks.clear();
}

// Finest cells from the points in Morton order (Octree, Sort); chunk bounds are tight;
// level 0 (the input reordered) when asked for.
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

// The input points of each chunk, from the finest cells (in Morton order).
void chunk_totals(const std::vector<CellSum>& cells, int chunk_shift, std::vector<std::uint64_t>& out) {
  out.clear();
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (i == 0 || (cells[i].code >> chunk_shift) != (cells[i - 1].code >> chunk_shift)) out.push_back(0);
    out.back() += cells[i].all;
  }
}

// Input without radii: each chunk's point spacing from its occupancy (occupancy_spacing's
// rule, at the finest level whose cells hold kSpacingCellPoints points on average) is the
// least radius of its points at every level, so a chunk sampled more sparsely than the
// finest cells stays closed. Dense chunks are unchanged (the spacing is below a cell).
void apply_spacing_floors(const std::vector<std::uint64_t>& chunk_points, Lod& lod) {
  for (std::size_t k = 0; k < chunk_points.size(); ++k) {
    float spacing = 0;
    for (const LodLevel& lv : lod.levels) {
      const std::size_t cells = lv.chunk_begin[k + 1] - lv.chunk_begin[k];
      spacing = spacing_of_occupancy(lv.cell, double(chunk_points[k]) / double(cells));
      if (double(chunk_points[k]) >= kSpacingCellPoints * double(cells)) break;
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

void fold_levels(const Grid& g, const PointCloud& input, std::size_t reuse, bool has_radius, std::vector<LodLevel>& old,
                 Lod& lod, LodBuilder::Scratch& s);

}  // namespace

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
  const Grid g = make_grid(cloud, options.finest_cell);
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
    levels_by_chunks(cloud, g, old, lod, *s_, options.progress);  // every level, not only the finest cells
    lod.method = options.method;
    if (!has_radius) apply_spacing_floors(s_->chunk_points, lod);
    return lod;
  } else {
    const Ordered o = options.method == LodMethod::Octree ? lod_detail::order_by_octree(cloud, g)
                                                          : lod_detail::order_by_sort(cloud, g);
    cells_from_order(cloud, g, o, options.keep_input, lod, cells);
  }
  lod.method = options.method;
  fold_levels(g, cloud, options.keep_input ? 1 : 0, has_radius, old, lod, *s_);
  return lod;
}

namespace {

// From the finest cells (s.cells) up: every level after level 0 (reuse: the levels already
// made, 0 or 1), their arrays taken from `old` where it has them; the spacing floors when
// the input had no radii. input: for the levels' origin and has_file_color.
void fold_levels(const Grid& g, const PointCloud& input, std::size_t reuse, bool has_radius, std::vector<LodLevel>& old,
                 Lod& lod, LodBuilder::Scratch& s) {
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

}  // namespace

Lod build_lod(const PointCloud& cloud, const LodBuildOptions& options) {
  LodBuilder builder;
  builder.s_->once = true;
  builder.build(cloud, options);
  return std::move(builder.lod_);
}

struct StreamingLodBuilder::State {
  Grid grid;
  CellTable table;
  PointCloud level_input;  // origin 0, has_file_color: what the levels copy from their input
  LodBuilder::Scratch scratch;
};

StreamingLodBuilder::StreamingLodBuilder(const Bounds& bounds, float finest_cell, bool has_file_color)
    : s_(std::make_unique<State>()) {
  PX_ASSERT(finest_cell > 0);
  s_->grid = make_grid(bounds, finest_cell);
  s_->level_input.has_file_color = has_file_color;
}

StreamingLodBuilder::~StreamingLodBuilder() = default;

std::size_t StreamingLodBuilder::cells(int coarser) const {
  if (coarser == 0) return s_->table.used();
  std::vector<std::uint64_t> parents;
  parents.reserve(s_->table.used());
  for (const HashCell& c : s_->table.slots())
    if (c.code != CellTable::kEmpty) parents.push_back(c.code >> (3 * coarser));
  std::sort(parents.begin(), parents.end());
  return std::size_t(std::unique(parents.begin(), parents.end()) - parents.begin());
}
double StreamingLodBuilder::finest_cell() const { return s_->grid.cell(); }

namespace {

// The finest cell of each point of a block, as cells_by_hash computes them.
template <typename Fn>
void for_each_code(const PointCloud& b, const Grid& g, Fn&& fn) {
  const double inv = 1.0 / g.cell();
  const std::uint32_t max_key = std::uint32_t((std::uint64_t(1) << g.depth) - 1);
  for (std::size_t i = 0; i < b.size(); ++i)
    fn(i, lod_detail::morton(lod_detail::cell_key(b.x[i], g.min[0], inv, max_key), lod_detail::cell_key(b.y[i], g.min[1], inv, max_key),
                             lod_detail::cell_key(b.z[i], g.min[2], inv, max_key)));
}

}  // namespace

void StreamingLodBuilder::add_fronts(const PointCloud& b) {
  CellTable& table = s_->table;
  std::uint64_t last = CellTable::kEmpty;
  HashCell* c = nullptr;
  for_each_code(b, s_->grid, [&](std::size_t i, std::uint64_t code) {
    if (code != last) { c = &table.at(code); last = code; }
    c->front = std::max(c->front, b.z[i]);
    ++c->all;
  });
  points_ += b.size();
}

void StreamingLodBuilder::add_sums(const PointCloud& b) {
  PX_ASSERT(b.color.size() == b.size());
  const float slab = float(kLodFrontSlab * s_->grid.cell());
  CellTable& table = s_->table;
  std::uint64_t last = CellTable::kEmpty;
  HashCell* c = nullptr;
  float cut = 0;
  const Grid& g = s_->grid;
  float corner[3] = {0, 0, 0};
  for_each_code(b, g, [&](std::size_t i, std::uint64_t code) {
    if (code != last) {
      c = &table.find_mutable(code);  // every point was in the first pass
      cut = c->front - slab;
      last = code;
      const auto k = lod_detail::unmorton(code);
      for (int a = 0; a < 3; ++a) corner[a] = float(g.min[a] + double(k[std::size_t(a)]) * g.cell());
    }
    if (b.z[i] < cut) return;
    c->x += b.x[i] - corner[0]; c->y += b.y[i] - corner[1]; c->z += b.z[i] - corner[2];
    c->r += red(b.color[i]); c->g += green(b.color[i]); c->b += blue(b.color[i]);
    ++c->n;
  });
}

Lod StreamingLodBuilder::finish() {
  Lod lod;
  lod.depth = s_->grid.depth;
  lod.method = LodMethod::Hash;
  cells_of_table(s_->table, s_->grid, lod, s_->scratch, true);
  std::vector<LodLevel> old;
  fold_levels(s_->grid, s_->level_input, 0, false, old, lod, s_->scratch);
  return lod;
}

LodShape shape_of(const Lod& lod) {
  LodShape s;
  s.method = lod.method;
  s.depth = lod.depth;
  s.chunks = lod.chunk_count();
  for (const LodLevel& lv : lod.levels) s.levels.emplace_back(lv.cell, lv.size());
  return s;
}

}  // namespace px
