// PRR's write kernels (prr_internal.h), compiled once per instruction set (prr_kernel_*.cpp
// define PX_PRR_ISA, and PX_PRR_X86_64_V4 or PX_PRR_X86_64_V3 for GCC's x86-64-v4 or x86-64-v3
// target, then include this): the same integer operations, so every build writes the same keys
// and pixels
// (tests/render/prr_test.cpp). prr.cpp picks one at run time. The target applies to the
// kernels' own functions only, not to the library templates they instantiate.
#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "core/status.h"
#include "render/prr_internal.h"

#if defined(PX_PRR_X86_64_V4)
#include <immintrin.h>
#pragma GCC push_options
#pragma GCC target("arch=x86-64-v4")
// GCC 12 warns inside avx512fintrin.h, where conversions start from _mm512_undefined_*().
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#elif defined(PX_PRR_X86_64_V3)
#include <immintrin.h>
#pragma GCC push_options
#pragma GCC target("arch=x86-64-v3")
#pragma GCC diagnostic push  // (popped with v4's, below)
#endif

namespace px::prr_isa::PX_PRR_ISA {
namespace {

// dst[0 .. n) = min(dst, src), n >= 1: the depth test of a run of keys.
inline void min_run(std::uint32_t* __restrict dst, const std::uint32_t* __restrict src, int n) {
#ifdef PX_PRR_X86_64_V4
  // 16 keys a vector, the last one's lanes past n too: their keys are kEmpty (Run), and the
  // row holds them (light_view), so a min leaves them as they are.
  for (int x = 0; x < n; x += 16) {
    const __m512i d = _mm512_loadu_si512(dst + x), s = _mm512_loadu_si512(src + x);
    _mm512_storeu_si512(dst + x, _mm512_min_epu32(d, s));
  }
#elif defined(PX_PRR_X86_64_V3)
  // 8 keys a vector, the last one's lanes past n as above (a run's keys are padded to 16).
  for (int x = 0; x < n; x += 8) {
    const __m256i d = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(dst + x));
    const __m256i s = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(src + x));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(dst + x), _mm256_min_epu32(d, s));
  }
#else
  for (int x = 0; x < n; ++x) dst[x] = std::min(dst[x], src[x]);
#endif
}

// filter_view with S a constant where it is one (the division by S x S a shift, the channel
// sums of a row one vector loop).
template <int kS>
void filter(std::uint32_t* keys, int width, int x_origin, int fl, int S, int lens_rows, int lenses, int rx, Rgba8 background,
            std::uint32_t* __restrict rb, std::uint32_t* __restrict g, Rgba8* out, std::size_t out_step) {
  if constexpr (kS > 0) S = kS;
  if constexpr (kS == 1) {  // (one subsample a pixel: the key's colour, or the background as it is)
    for (int m = 0; m < lens_rows; ++m) {
      std::uint32_t* const src = keys + std::size_t(m) * width + x_origin;
      Rgba8* const o = out + std::size_t(m) * out_step;
      for (int l = 0; l < lenses; ++l) o[std::size_t(l) * rx] = src[l] == kEmpty ? background : src[l] | 0xff000000u;
    }
    std::fill(keys, keys + std::size_t(lens_rows) * width, kEmpty);
    return;
  }
  const unsigned n = unsigned(S * S), half = n / 2;
  for (int m = 0; m < lens_rows; ++m) {
    // The channels of each subsampled lens column summed down the S rows (red and blue 16 bits
    // apart: at most 16 x 16 x 255 a channel).
    for (int sy = 0; sy < S; ++sy) {
      const std::uint32_t* __restrict const src = keys + (std::size_t(m) * S + sy) * width + x_origin;
      if (sy == 0) {
        for (int x = 0; x < fl; ++x) {
          const std::uint32_t c = src[x] == kEmpty ? background : src[x];
          rb[x] = c & 0x00ff00ffu;
          g[x] = (c >> 8) & 0xffu;
        }
      } else {
        for (int x = 0; x < fl; ++x) {
          const std::uint32_t c = src[x] == kEmpty ? background : src[x];
          rb[x] += c & 0x00ff00ffu;
          g[x] += (c >> 8) & 0xffu;
        }
      }
    }
    // Then across each lens's S columns: pixel (l, this view) of lens row m.
    Rgba8* const o = out + std::size_t(m) * out_step;
    for (int l = 0; l < lenses; ++l) {
      std::uint32_t srb = 0, sg = 0;
      for (int sx = 0; sx < S; ++sx) {
        srb += rb[l * S + sx];
        sg += g[l * S + sx];
      }
      o[std::size_t(l) * rx] =
          ((srb & 0xffffu) + half) / n | (((sg + half) / n) << 8) | ((((srb >> 16) + half) / n) << 16) | 0xff000000u;
    }
  }
  // (then every key reset, the columns beyond the view's too, which voxels outside it lit)
  std::fill(keys, keys + std::size_t(lens_rows) * S * width, kEmpty);
}

}  // namespace

void light_view(std::uint32_t* keys, const BandRow* rows, std::size_t n, const std::int32_t* shift, const Run* runs,
                const std::uint32_t* run_keys) {
  for (std::size_t t = 0; t < n; ++t) {
    const BandRow& row = rows[t];
    const std::int32_t off = shift[row.slab];
    if (off == kIrregular) continue;
    std::uint32_t* const dst = keys + std::ptrdiff_t(row.row) + off;
    for (std::uint32_t u = row.run0; u < row.run1; ++u) {
      const Run& r = runs[u];
      min_run(dst + r.i0, run_keys + r.key, r.n);
    }
  }
}

void filter_view(std::uint32_t* keys, int width, int x_origin, int fl, int S, int lens_rows, int lenses, int rx,
                 Rgba8 background, std::uint32_t* scratch, Rgba8* out, std::size_t out_step) {
  PX_ASSERT(S >= 1 && S <= 16 && lenses * S <= fl && x_origin >= 0 && x_origin + fl <= width);
  std::uint32_t* const rb = scratch;
  std::uint32_t* const g = scratch + fl;
  switch (S) {
    case 1: return filter<1>(keys, width, x_origin, fl, S, lens_rows, lenses, rx, background, rb, g, out, out_step);
    case 2: return filter<2>(keys, width, x_origin, fl, S, lens_rows, lenses, rx, background, rb, g, out, out_step);
    case 3: return filter<3>(keys, width, x_origin, fl, S, lens_rows, lenses, rx, background, rb, g, out, out_step);
    case 4: return filter<4>(keys, width, x_origin, fl, S, lens_rows, lenses, rx, background, rb, g, out, out_step);
    default: return filter<0>(keys, width, x_origin, fl, S, lens_rows, lenses, rx, background, rb, g, out, out_step);
  }
}

}  // namespace px::prr_isa::PX_PRR_ISA

#if defined(PX_PRR_X86_64_V4) || defined(PX_PRR_X86_64_V3)
#pragma GCC diagnostic pop
#pragma GCC pop_options
#endif
