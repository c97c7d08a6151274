// Shared by the two LOD builders (lod.cpp, lod_octree.cpp): the octree's cube and the
// Morton order of the points in its finest cells.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/point_cloud.h"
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

// The sort by chunks (lod.cpp). Chunks at most kTableDepth levels above the finest cells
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
// Two builds of the same loops, the same keys: the x86-64 baseline's and, where GCC can
// target it, x86-64-v4's (AVX-512, eight doubles a vector), which the builder uses where
// have_v4() says (core/cpu.h use_x86_64_v4(): the CPU runs it and PARALLAX_ISA allows it).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define PX_LOD_HAVE_V4 1
#else
#define PX_LOD_HAVE_V4 0
#endif
void chunk_keys_base(const PointCloud& cloud, std::size_t i, std::size_t m, const Grid& g, ChunkKeys& k);
#if PX_LOD_HAVE_V4
void chunk_keys_v4(const PointCloud& cloud, std::size_t i, std::size_t m, const Grid& g, ChunkKeys& k);
#endif
bool have_v4();
// The build the builder takes: chunk_keys_v4 where have_v4(), else chunk_keys_base (the only
// one where the compiler cannot target x86-64-v4, clang's fuzz build among them).
using ChunkKeysBuild = void (*)(const PointCloud& cloud, std::size_t i, std::size_t m, const Grid& g, ChunkKeys& k);
ChunkKeysBuild chunk_keys_build();

Ordered order_by_sort(const PointCloud& cloud, const Grid& g);
Ordered order_by_octree(const PointCloud& cloud, const Grid& g);  // PCL (lod_octree.cpp)

}  // namespace px::lod_detail
