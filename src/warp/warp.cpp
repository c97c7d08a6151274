#include "warp/warp.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/status.h"

namespace px {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// floor() without a libm call (the x86-64 baseline has no SSE4.1 round instruction).
inline int fast_floor(float x) {
  const int i = int(x);
  return i - (float(i) > x);
}

// x clamped to [-2, n + 2] before any conversion to int: a far surface's shift can exceed
// the int range (a parallel array, a scene thousands of km deep), and callers only need to
// know that such a position lies off the line.
inline float on_line(float x, int n) { return std::clamp(x, -2.0f, float(n) + 2.0f); }

// Per-channel linear blend in 8.8 fixed point, t in [0, 1].
Rgba8 lerp_color(Rgba8 a, Rgba8 b, float t) {
  const std::uint32_t w = std::uint32_t(t * 256.0f + 0.5f), v = 256 - w;
  const std::uint32_t rb = (((a & 0x00ff00ffu) * v + (b & 0x00ff00ffu) * w + 0x00800080u) >> 8) & 0x00ff00ffu;
  const std::uint32_t g = ((((a >> 8) & 0xffu) * v + ((b >> 8) & 0xffu) * w + 0x80u) >> 8) & 0xffu;
  return rb | (g << 8) | 0xff000000u;
}

// Forward-warps one source line into (tq, tc) with a depth test. Sample i owns the target
// pixel centres in [left_i, right_i): from its warped position x_i to x_{i+1} when joined to
// its right neighbour (interpolated), else half a pixel each side. Traversal follows the
// occlusion-compatible order (left to right for a positive shift: later samples land
// nearer), and ties go to the later sample, so the result is the same as a painter's pass.
void splat_line(const WarpSource& s, int n, float join_dq, float* tq, Rgba8* tc) {
  auto joined = [&](int i, int j) {
    return s.q[i] < kInf && s.q[j] < kInf && std::fabs(s.q[i] - s.q[j]) <= join_dq;
  };
  auto write = [&](int j, float qv, Rgba8 cv) {
    if (qv <= tq[j]) { tq[j] = qv; tc[j] = cv; }
  };
  const bool forward = s.shift >= 0.0f;
  for (int k = 0; k < n; ++k) {
    const int i = forward ? k : n - 1 - k;
    const float qi = s.q[i];
    if (!(qi < kInf)) continue;
    if (s.paper) {
      const int j = i + fast_floor(std::clamp(s.shift * qi, -float(n) - 2.0f, float(n) + 2.0f));
      if (j >= 0 && j < n) write(j, qi, s.color[i]);
      continue;
    }
    const float x = float(i) + 0.5f + s.shift * qi;
    const bool join_left = i > 0 && joined(i - 1, i);
    const bool join_right = i + 1 < n && joined(i, i + 1);
    if (!join_left && !join_right) {  // an isolated sample: the one pixel whose centre it covers
      const int j = fast_floor(on_line(x, n));
      if (j >= 0 && j < n) write(j, qi, s.color[i]);
      continue;
    }
    const float x_next = join_right ? float(i) + 1.5f + s.shift * s.q[i + 1] : 0.0f;
    const float left = join_left ? x : x - 0.5f;
    const float right = join_right ? x_next : x + 0.5f;
    if (!(right > left)) continue;  // folded over: hidden by its own surface
    // Centres j + 0.5 in [left, right): j from ceil(left - 0.5) to ceil(right - 0.5) - 1.
    const int j0 = std::max(0, -fast_floor(0.5f - on_line(left, n)));
    const int j1 = std::min(n - 1, -fast_floor(0.5f - on_line(right, n)) - 1);
    if (!join_right) {
      for (int j = j0; j <= j1; ++j) write(j, qi, s.color[i]);
      continue;
    }
    const float inv_span = 1.0f / (x_next - x), dq = s.q[i + 1] - qi;
    for (int j = j0; j <= j1; ++j) {
      const float t = std::clamp((float(j) + 0.5f - x) * inv_span, 0.0f, 1.0f);
      const float qv = qi + dq * t;
      if (qv <= tq[j]) { tq[j] = qv; tc[j] = t > 0.0f ? lerp_color(s.color[i], s.color[i + 1], t) : s.color[i]; }
    }
  }
}

}  // namespace

void warp_lines(const WarpSource& a, const WarpSource& b, float weight_b, int n, float join_dq,
                WarpScratch& scratch, float* out_q, Rgba8* out_color) {
  PX_ASSERT(a.q && a.color);
  if (!b.q) {
    std::fill(out_q, out_q + n, kInf);
    splat_line(a, n, join_dq, out_q, out_color);
    return;
  }
  // a straight into the output, b into scratch, then merged in place.
  scratch.qb.resize(std::size_t(n));
  scratch.cb.resize(std::size_t(n));
  std::fill(out_q, out_q + n, kInf);
  std::fill(scratch.qb.begin(), scratch.qb.end(), kInf);
  splat_line(a, n, join_dq, out_q, out_color);
  splat_line(b, n, join_dq, scratch.qb.data(), scratch.cb.data());
  for (int j = 0; j < n; ++j) {
    const float qa = out_q[j], qb = scratch.qb[j];
    // A target that coincides with a source is that source wherever it has a sample (the
    // other's warped samples are only approximations of it there).
    if (weight_b <= 0.0f && qa < kInf) continue;
    if (weight_b >= 1.0f && qb < kInf) { out_q[j] = qb; out_color[j] = scratch.cb[j]; continue; }
    if (qa < kInf && qb < kInf && std::fabs(qa - qb) <= join_dq) {
      // One surface seen by both: blend towards the nearer source.
      out_q[j] = qa + (qb - qa) * weight_b;
      out_color[j] = lerp_color(out_color[j], scratch.cb[j], weight_b);
    } else if (qb < qa) {
      out_q[j] = qb;
      out_color[j] = scratch.cb[j];
    }
  }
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
