#include "warp/warp.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/cpu.h"
#include "core/status.h"
#include "warp/warp_internal.h"

namespace px {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

}  // namespace

namespace warp_isa {

bool have_v4() {
#if PX_WARP_HAVE_V4
  return use_x86_64_v4();
#else
  return false;
#endif
}

bool have_v3() {
#if PX_WARP_HAVE_V3
  return !have_v4() && use_x86_64_v3();
#else
  return false;
#endif
}

}  // namespace warp_isa

void warp_lines(const WarpSource& a, const WarpSource& b, float weight_b, int n, float join_dq,
                WarpScratch& scratch, float* out_q, Rgba8* out_color) {
#if PX_WARP_HAVE_V4
  if (warp_isa::have_v4()) return warp_isa::v4::warp_lines_isa(a, b, weight_b, n, join_dq, scratch, out_q, out_color);
#endif
  warp_isa::base::warp_lines_isa(a, b, weight_b, n, join_dq, scratch, out_q, out_color);
}

void mark_joins(const float* q, int n, float join_dq, std::uint8_t* joins) {
  joins[0] = 0;
  for (int i = 1; i < n; ++i) joins[i] = q[i - 1] < kInf && q[i] < kInf && std::fabs(q[i] - q[i - 1]) <= join_dq;
  joins[n] = 0;
}

void mark_joins(LineImage& img, float join_dq) {
  const std::size_t stride = std::size_t(img.length) + 1;
  img.joins.resize(std::size_t(img.lines) * stride);
  for (int l = 0; l < img.lines; ++l) mark_joins(img.q_line(l), img.length, join_dq, img.joins.data() + std::size_t(l) * stride);
}

void transpose(const LineImage& src, LineImage& dst) {
  dst.resize(src.length, src.lines);
  constexpr int kTile = 32;
  for (int l0 = 0; l0 < src.lines; l0 += kTile)
    for (int k0 = 0; k0 < src.length; k0 += kTile)
      for (int l = l0; l < std::min(src.lines, l0 + kTile); ++l)
        for (int k = k0; k < std::min(src.length, k0 + kTile); ++k) {
          const std::size_t from = std::size_t(l) * src.length + k, to = std::size_t(k) * dst.length + l;
          dst.q[to] = src.q[from];
          dst.color[to] = src.color[from];
        }
}

}  // namespace px
