// Shared by the LOD's builders (lod.cpp, which chooses one; lod_octree.cpp, lod_sort.cpp,
// lod_hash.cpp, lod_streaming.cpp): the octree's cube and the Morton order of the points in its
// finest cells, the cells' sums and the levels folded from them (lod_cells.cpp), the hash
// builder's table, and each builder's entry point.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "core/point_cloud.h"
#include "core/progress.h"
#include "lod/lod.h"

namespace px::lod_detail {

struct Grid {
  double min[3] = {0, 0, 0};
  double side = 0;  // cube edge
  int depth = 0;    // B: finest cells are side / 2^B
  double cell() const { return side / double(std::uint64_t(1) << depth); }
};

// Points in Morton order of their finest cells (stable: input order inside a cell), with
// each point's code (x bit above y above z at every depth, as PCL's child index).
struct Ordered {
  std::vector<std::uint32_t> index;
  std::vector<std::uint64_t> code;
};

inline std::uint64_t spread3(std::uint32_t v) {  // 21 bits -> every third of 63
  std::uint64_t x = v & 0x1fffffu;
  x = (x | x << 32) & 0x1f00000000ffffull;
  x = (x | x << 16) & 0x1f0000ff0000ffull;
  x = (x | x << 8) & 0x100f00f00f00f00full;
  x = (x | x << 4) & 0x10c30c30c30c30c3ull;
  x = (x | x << 2) & 0x1249249249249249ull;
  return x;
}

// x bits of the key spread to every third bit, from bit 2 (y from 1, z from 0). Inline: the
// builders compute one for every point.
inline std::uint64_t morton(std::uint32_t kx, std::uint32_t ky, std::uint32_t kz) {
  return spread3(kx) << 2 | spread3(ky) << 1 | spread3(kz);
}
std::array<std::uint32_t, 3> unmorton(std::uint64_t code);

// Which finest cell v falls in along one axis (PCL's formula: (v - min) / cell, truncated).
inline std::uint32_t cell_key(float v, double min, double inv_cell, std::uint32_t max_key) {
  const double k = (double(v) - min) * inv_cell;
  return k <= 0 ? 0u : k < double(max_key) ? std::uint32_t(k) : max_key;
}
// Sorts code (and index with it) on its low `bits` bits, stably; *_tmp are scratch.
void radix_sort(std::vector<std::uint64_t>& code, std::vector<std::uint32_t>& index, int bits,
                std::vector<std::uint64_t>& code_tmp, std::vector<std::uint32_t>& index_tmp);

// The sort by chunks (lod_sort.cpp). Chunks at most kTableDepth levels above the finest cells
// (the whole code in 30 bits) build their finest cells from a table indexed by the cell's
// code within the chunk (2^18 cells at most: a 32 KiB bitmap, 1 MiB of slots touched only
// where occupied); deeper octrees sort each chunk's codes.
inline constexpr int kTableDepth = 6;

// Bits 0-9 of v to every third bit (0, 3, ..., 27), as spread3 in 32 bits; bits 0-3 likewise.
inline std::uint32_t spread10(std::uint32_t v) {
  v &= 0x3ffu;
  v = (v | v << 16) & 0x030000ffu;
  v = (v | v << 8) & 0x0300f00fu;
  v = (v | v << 4) & 0x030c30c3u;
  v = (v | v << 2) & 0x09249249u;
  return v;
}
inline std::uint32_t spread4(std::uint32_t v) {
  v = (v | v << 4) & 0x0c3u;
  return (v | v << 2) & 0x249u;
}

// Points [i, i + m) of cloud (m <= kKeyBatch) in g: each point's chunk (the top 3 x kChunkDepth
// bits of its code) and, where g.depth - kChunkDepth <= kTableDepth, its finest cell's code
// within the chunk (else 0); axis: its cell_key along each axis. Finite coordinates.
inline constexpr std::size_t kKeyBatch = 256;
struct ChunkKeys {
  std::uint32_t chunk[kKeyBatch], key[kKeyBatch];
  std::uint32_t axis[3][kKeyBatch];
};
// Three builds of the same loops (lod_chunk_keys.inc), as the warp kernel's: the x86-64
// baseline's and, where the compiler can target them (PX_LOD_HAVE_V4 and PX_LOD_HAVE_V3, from
// CMake's checks in src/core), x86-64-v4's (AVX-512, eight doubles a vector) and x86-64-v3's
// (AVX2, four), which the builder takes where have_v4() or have_v3() says (core/cpu.h
// use_x86_64_v4(), use_x86_64_v3(): the CPU runs it and PARALLAX_ISA allows it).
namespace base {
void chunk_keys(const PointCloud& cloud, std::size_t i, std::size_t m, const Grid& g, ChunkKeys& k);
}
#if PX_LOD_HAVE_V4
namespace v4 {
void chunk_keys(const PointCloud& cloud, std::size_t i, std::size_t m, const Grid& g, ChunkKeys& k);
}
#endif
#if PX_LOD_HAVE_V3
namespace v3 {
void chunk_keys(const PointCloud& cloud, std::size_t i, std::size_t m, const Grid& g, ChunkKeys& k);
}
#endif
bool have_v4();
// Whether the builder takes x86-64-v3's build: compiled, allowed, and have_v4() false.
bool have_v3();
// The build the builder takes: v4::chunk_keys where have_v4(), else v3::chunk_keys where
// have_v3(), else base::chunk_keys (the only one where the compiler cannot target either
// level, clang's fuzz build among them).
using ChunkKeysBuild = void (*)(const PointCloud& cloud, std::size_t i, std::size_t m, const Grid& g, ChunkKeys& k);
ChunkKeysBuild chunk_keys_build();

// make_grid's cube: its edge the largest extent times kGridMargin (so the farthest point
// falls inside the last cell), at least kGridFloor (clouds with no extent: one point, or all
// identical). Named for the GPU's grid (gl/gpu_lod.cpp passes them to lod_keys.comp GRID).
inline constexpr double kGridMargin = 1.0 + 1e-6, kGridFloor = 1e-6;

// The cube of bounds b with finest cells of edge `cell` (at most), its depth clamped to
// [kChunkDepth, kMaxDepth]; a cloud's, from its bounds (`known`, else computed) and
// finest_cell (0: twice the median radius, lod.h).
Grid make_grid(const Bounds& b, double cell);
// make_grid's depth for side / cell = x: ceil(log2(x)), exact (from frexp), clamped to
// [kChunkDepth, kMaxDepth] (NaN: kMaxDepth).
int grid_depth(double x);
Grid make_grid(const PointCloud& cloud, float finest_cell, const Bounds* known = nullptr);

struct CellSum {
  std::uint64_t code = 0;
  float front = -std::numeric_limits<float>::infinity();  // largest z (nearest the viewer) summed
  double x = 0, y = 0, z = 0;
  double radius = 0;  // sum of the input radii (0 for input without radii)
  std::uint64_t r = 0, g = 0, b = 0, n = 0;
  std::uint64_t all = 0;  // every input point in the cell, in its front slab or not
  void add(const CellSum& o) {
    x += o.x;
    y += o.y;
    z += o.z;
    radius += o.radius;
    r += o.r;
    g += o.g;
    b += o.b;
    n += o.n;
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
// The same into `to`, field by field: a point made whole and then copied went through the
// stack, where the copy's 16-byte load of its first fields waited on the narrower stores that
// had just made them (store forwarding fails; 12-14 % of the chunk build's samples sat on
// it, perf annotate).
inline void put_level_point(LevelPoint& to, const CellSum& c, double cell_edge) {
  const LevelPoint q = level_point(c, cell_edge);
  to.x = q.x;
  to.y = q.y;
  to.z = q.z;
  to.color = q.color;
  to.radius = q.radius;
}

// The parents of cells[0..n) (Morton order, codes one depth finer) into out (room for n),
// in Morton order: each the children whose front lies within slab of the parent's front.
// Returns how many.
std::size_t merge_children(const CellSum* cells, std::size_t n, float slab, CellSum* out);

// The front slab of the cells at `depth`.
inline float front_slab(const Grid& g, int depth) { return float(kLodFrontSlab * g.side / double(std::uint64_t(1) << depth)); }

// Empties a level for its points to be written again, keeping its arrays' memory.
void clear_level(const PointCloud& input, double cell_edge, LodLevel& level);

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
    if (slots_[i].code == kEmpty) {
      slots_[i].code = code;
      ++used_;
    }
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
    t.x += c.x;
    t.y += c.y;
    t.z += c.z;
    t.radius += c.radius;
    t.r += c.r;
    t.g += c.g;
    t.b += c.b;
    t.n += c.n;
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

// The sort by chunks' scratch (lod_sort.cpp), made by its first build.
struct ChunkScratch;
struct ChunkScratchFree {
  void operator()(ChunkScratch* s) const;
};

}  // namespace px::lod_detail

namespace px {

// What a builder keeps from one build to the next.
struct LodBuilder::Scratch {
  std::vector<lod_detail::CellTable> tables;
  std::vector<std::uint64_t> code, code_tmp;
  std::vector<std::uint32_t> slot, index_tmp;
  std::vector<lod_detail::CellSum> cells, coarser;
  std::vector<std::uint64_t> chunk_points;  // input points per chunk (input without radii)
  // levels_by_chunks' (lod_sort.cpp), made by its first build.
  std::unique_ptr<lod_detail::ChunkScratch, lod_detail::ChunkScratchFree> chunks;
  std::vector<LodLevel> old_levels;  // the last build's levels, while the next is built from their arrays
  bool once = false;                 // build_lod's: nothing is kept for another build
};

}  // namespace px

namespace px::lod_detail {

// The builders' steps, as LodBuilder::build (lod.cpp) calls them: an order of the points, or
// the finest cells with lod's chunk bounds and then fold_levels; levels_by_chunks builds every
// level itself.
Ordered order_by_sort(const PointCloud& cloud, const Grid& g);    // lod_sort.cpp
Ordered order_by_octree(const PointCloud& cloud, const Grid& g);  // PCL (lod_octree.cpp)
// Finest cells from the points in Morton order (Octree, Sort; lod_cells.cpp), into cells;
// chunk bounds are tight; level 0 (the input reordered) when keep_input.
void cells_from_order(const PointCloud& cloud, const Grid& g, const Ordered& o, bool keep_input, Lod& lod,
                      std::vector<CellSum>& cells);
// Finest cells by hashing (Hash; lod_hash.cpp); chunk bounds are the union of their cells.
void cells_by_hash(const PointCloud& cloud, const Grid& g, Lod& lod, LodBuilder::Scratch& s);
// The finest cells of a table in Morton order, into s.cells; chunk bounds are the union of
// their cells (lod_hash.cpp). relative: the table's position sums are offsets from each cell's
// low corner (the streaming builder's, so that a float sum of thousands of points keeps its
// precision).
void cells_of_table(const CellTable& all, const Grid& g, Lod& lod, LodBuilder::Scratch& s, bool relative = false);
// All voxel levels by chunks (Sort without level 0; lod_sort.cpp), or only the finest
// (finest_only), into lod (levels from `old`'s arrays where it has them) and s.chunk_points
// (each chunk's input points); progress: after each group of chunks, the points placed so far.
void levels_by_chunks(const PointCloud& cloud, const Grid& g, bool finest_only, std::vector<LodLevel>& old, Lod& lod,
                      LodBuilder::Scratch& s, const Progress& progress);

// From the finest cells (s.cells) up: every level after level 0 (reuse: the levels already
// made, 0 or 1), their arrays taken from `old` where it has them; the spacing floors when
// the input had no radii. input: for the levels' origin and has_file_color (lod_cells.cpp).
void fold_levels(const Grid& g, const PointCloud& input, std::size_t reuse, bool has_radius, std::vector<LodLevel>& old, Lod& lod,
                 LodBuilder::Scratch& s);
// A categorical colour (PointCloud::categorical_color, a palette of classes): each voxel
// level's point takes the most common colour of the input points in its cell (all of them,
// not only its front slab; ties to the smaller Rgba8) instead of their mean (lod.h;
// lod_cells.cpp). The cells are those of g, so every builder's levels get the same colours.
void vote_colors(const PointCloud& cloud, const Grid& g, Lod& lod);
// Input without radii: each chunk's point spacing from its occupancy is the least radius of
// its points at every level (lod.h; lod_cells.cpp).
void apply_spacing_floors(const std::vector<std::uint64_t>& chunk_points, Lod& lod);

}  // namespace px::lod_detail
