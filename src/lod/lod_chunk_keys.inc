// The chunk keys of a batch of points (lod_internal.h ChunkKeys), compiled once per
// instruction set (lod_chunk_keys_*.cpp define PX_LOD_ISA, and PX_LOD_X86_64_V4 or
// PX_LOD_X86_64_V3 for GCC's x86-64-v4 or x86-64-v3 target, then include this), as the warp
// kernel is (warp/warp_kernel.inc): lanes of doubles and 32-bit integers, the same IEEE and integer operations in every build (a
// difference and a product: nothing to contract; -ffp-contract=off all the same), so every
// build gives the same keys (tests/lod/lod_test.cpp). lod_sort.cpp picks one at run time.
#include <algorithm>
#include <cstdint>

#include "lod/lod_internal.h"

#if defined(PX_LOD_X86_64_V4)
#pragma GCC push_options
#pragma GCC target("arch=x86-64-v4")
#elif defined(PX_LOD_X86_64_V3)
#pragma GCC push_options
#pragma GCC target("arch=x86-64-v3")
#endif

namespace px::lod_detail::PX_LOD_ISA {

void chunk_keys(const PointCloud& cloud, std::size_t i, std::size_t m, const Grid& g, ChunkKeys& k) {
  const double inv = 1.0 / g.cell(), top = double((std::uint64_t(1) << g.depth) - 1);
  const float* v[3] = {cloud.x.data() + i, cloud.y.data() + i, cloud.z.data() + i};
  for (int a = 0; a < 3; ++a) {  // cell_key, clamped first and then truncated: the same for finite input
    const double lo = g.min[a];
    std::uint32_t* out = k.axis[a];
    for (std::size_t j = 0; j < m; ++j)
      out[j] = std::uint32_t(std::int32_t(std::min(std::max((double(v[a][j]) - lo) * inv, 0.0), top)));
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

}  // namespace px::lod_detail::PX_LOD_ISA

#if defined(PX_LOD_X86_64_V4) || defined(PX_LOD_X86_64_V3)
#pragma GCC pop_options
#endif
