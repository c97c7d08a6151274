// The warp kernel, compiled once per instruction set (warp_kernel_*.cpp define PX_WARP_ISA,
// and PX_WARP_X86_64_V4 for GCC's x86-64-v4 target, then include this): the same source, the same IEEE
// operations in the same order (no contraction into FMA: -ffp-contract=off), so every
// build gives bit for bit the same result (tests/warp/warp_test.cpp). warp.cpp picks one
// at run time. The target applies to the kernel's own functions only, not to the library
// templates it instantiates (their one copy in the program must run on every CPU).
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/status.h"
#include "warp/warp_internal.h"

#ifdef PX_WARP_X86_64_V4
#pragma GCC push_options
#pragma GCC target("arch=x86-64-v4")
#endif

namespace px::warp_isa::PX_WARP_ISA {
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

// Per-channel linear blend in 8.8 fixed point: w in [0, 256] is b's weight.
inline Rgba8 lerp_fixed(Rgba8 a, Rgba8 b, std::uint32_t w) {
  const std::uint32_t v = 256 - w;
  const std::uint32_t rb = (((a & 0x00ff00ffu) * v + (b & 0x00ff00ffu) * w + 0x00800080u) >> 8) & 0x00ff00ffu;
  const std::uint32_t g = ((((a >> 8) & 0xffu) * v + ((b >> 8) & 0xffu) * w + 0x80u) >> 8) & 0xffu;
  return rb | (g << 8) | 0xff000000u;
}

// The same with t in [0, 1].
inline Rgba8 lerp_color(Rgba8 a, Rgba8 b, float t) { return lerp_fixed(a, b, std::uint32_t(t * 256.0f + 0.5f)); }

// Forward-warps one source line into (tq, tc) with a depth test. Sample i owns the target
// pixel centres in [left_i, right_i): from its warped position x_i to x_{i+1} when joined to
// its right neighbour (interpolated), else half a pixel each side. Traversal follows the
// occlusion-compatible order (left to right for a positive shift: later samples land
// nearer), and ties go to the later sample, so the result is the same as a painter's pass.
//
// The warped positions x_i and the first pixel centre at or after each, ceil(x_i - 0.5),
// are computed for the whole line first (a loop that vectorizes); a sample joined on both
// sides, the common case, then only reads them.
void paper_line(const WarpSource& s, int m, int n, float* tq, Rgba8* tc) {
  const bool forward = s.shift >= 0.0f;
  for (int k = 0; k < m; ++k) {
    const int i = forward ? k : m - 1 - k;
    const float qi = s.q[i];
    if (!(qi < kInf)) continue;
    const int j = i - s.origin + fast_floor(std::clamp(s.shift * qi, -float(m) - 2.0f, float(m) + 2.0f));
    if (j >= 0 && j < n && qi <= tq[j]) { tq[j] = qi; tc[j] = s.color[i]; }
  }
}

// Centres j + 0.5 at or after y: ceil(y - 0.5), with y clamped to the line first.
inline int first_centre(float y, int n) { return -fast_floor(0.5f - on_line(y, n)); }

// m source samples into n target pixels (m > n: the source's margin, origin samples before
// the target's first).
void splat_line(const WarpSource& s, const std::uint8_t* joins, int m, int n, WarpScratch& scratch, float* tq, Rgba8* tc) {
  scratch.x.resize(std::size_t(m));
  scratch.first.resize(std::size_t(m));
  float* X = scratch.x.data();
  int* C = scratch.first.data();
  const float* q = s.q;
  const float shift = s.shift;
  const float start = 0.5f - float(s.origin);
  for (int i = 0; i < m; ++i) {
    const float qi = std::fabs(q[i]) < kInf ? q[i] : 0.0f;  // non-finite samples are skipped below
    X[i] = float(i) + start + shift * qi;
    C[i] = first_centre(X[i], n);
  }
  const bool forward = shift >= 0.0f;
  const int step = forward ? 1 : -1;
  for (int i = forward ? 0 : m - 1; i >= 0 && i < m; i += step) {
    const float qi = q[i];
    if (!(std::fabs(qi) < kInf)) continue;
    const bool join_left = joins[i], join_right = joins[i + 1];
    const float x = X[i];
    const Rgba8 ci = s.color[i];
    if (join_right) {
      const float x_next = X[i + 1];
      if (!(x_next > (join_left ? x : x - 0.5f))) continue;  // folded over: hidden by its own surface
      const int j0 = std::max(0, join_left ? C[i] : first_centre(x - 0.5f, n));
      const int j1 = std::min(n - 1, C[i + 1] - 1);
      const float inv_span = 1.0f / (x_next - x), dq = q[i + 1] - qi;
      const Rgba8 cn = s.color[i + 1];
      for (int j = j0; j <= j1; ++j) {
        const float t = std::clamp((float(j) + 0.5f - x) * inv_span, 0.0f, 1.0f);
        const float qv = qi + dq * t;
        if (qv <= tq[j]) { tq[j] = qv; tc[j] = t > 0.0f ? lerp_color(ci, cn, t) : ci; }
      }
    } else if (join_left) {
      if (!(x + 0.5f > x)) continue;
      const int j0 = std::max(0, C[i]);
      const int j1 = std::min(n - 1, first_centre(x + 0.5f, n) - 1);
      for (int j = j0; j <= j1; ++j)
        if (qi <= tq[j]) { tq[j] = qi; tc[j] = ci; }
    } else {  // an isolated sample: the one pixel whose centre it covers
      const int j = fast_floor(on_line(x, n));
      if (j >= 0 && j < n && qi <= tq[j]) { tq[j] = qi; tc[j] = ci; }
    }
  }
}

// The source's joins, or marked into scratch when it has none.
const std::uint8_t* joins_of(const WarpSource& s, int n, float join_dq, std::vector<std::uint8_t>& scratch) {
  if (s.joins) return s.joins;
  scratch.resize(std::size_t(n) + 1);
  mark_joins(s.q, n, join_dq, scratch.data());
  return scratch.data();
}

void warp_source(const WarpSource& s, int n, float join_dq, WarpScratch& scratch, float* tq, Rgba8* tc) {
  const int m = s.length > 0 ? s.length : n;
  if (s.paper) paper_line(s, m, n, tq, tc);
  else splat_line(s, joins_of(s, m, join_dq, scratch.joins), m, n, scratch, tq, tc);
}

}  // namespace

void warp_lines_isa(const WarpSource& a, const WarpSource& b, float weight_b, int n, float join_dq,
                WarpScratch& scratch, float* out_q, Rgba8* out_color) {
  PX_ASSERT(a.q && a.color);
  if (!b.q) {
    std::fill(out_q, out_q + n, kInf);
    warp_source(a, n, join_dq, scratch, out_q, out_color);
    return;
  }
  // a straight into the output, b into scratch, then merged in place.
  scratch.qb.resize(std::size_t(n));
  scratch.cb.resize(std::size_t(n));
  std::fill(out_q, out_q + n, kInf);
  std::fill(scratch.qb.begin(), scratch.qb.end(), kInf);
  warp_source(a, n, join_dq, scratch, out_q, out_color);
  warp_source(b, n, join_dq, scratch, scratch.qb.data(), scratch.cb.data());
  // A target that coincides with a source is that source wherever it has a sample (the
  // other's warped samples are only approximations of it there). In between, one surface
  // seen by both blends towards the nearer source; otherwise the nearer sample wins.
  const float* const qb = scratch.qb.data();
  const Rgba8* const cb = scratch.cb.data();
  if (weight_b <= 0.0f) {
    for (int j = 0; j < n; ++j)
      if (!(out_q[j] < kInf) && qb[j] < kInf) { out_q[j] = qb[j]; out_color[j] = cb[j]; }
    return;
  }
  if (weight_b >= 1.0f) {
    for (int j = 0; j < n; ++j)
      if (qb[j] < kInf) { out_q[j] = qb[j]; out_color[j] = cb[j]; }
    return;
  }
  const std::uint32_t w = std::uint32_t(weight_b * 256.0f + 0.5f);  // as lerp_color rounds it
  for (int j = 0; j < n; ++j) {
    const float qa = out_q[j], qbj = qb[j];
    const bool same = qa < kInf && qbj < kInf && std::fabs(qa - qbj) <= join_dq;
    const bool take_b = !same && qbj < qa;
    const float blended = qa + (qbj - qa) * weight_b;
    out_q[j] = same ? blended : take_b ? qbj : qa;
    const Rgba8 ca = out_color[j];
    out_color[j] = same ? lerp_fixed(ca, cb[j], w) : take_b ? cb[j] : ca;
  }
}

}  // namespace px::warp_isa::PX_WARP_ISA

#ifdef PX_WARP_X86_64_V4
#pragma GCC pop_options
#endif
