// The area warp (area_warp.cpp) of up to 16 views at once, one AVX-512 lane a view, for
// x86-64-v4 (GCC's target pragma; area_warp.cpp picks it at run time, warp_internal.h).
//
// The views of one grid column warp the same source lines: every sample's depth, colour and
// joins are shared, and so is the traversal (the shift's sign is the same for every view of a
// source but the source's own row, which runs as a second pass of its own lanes). What differs
// per lane is where a sample lands: its interval [L, R), the pixels it overlaps, and when a
// lane's piece (one surface's share of one pixel) is complete and laid over that lane's target
// pixel: a gather of the lane's pixel state where something lies there already (a bit a
// pixel tells), stores lane by lane. The targets are lane-major (field[j * 16 + lane]), so
// the merges of layers and sources are plain vector loads and stores.
//
// Every lane does the scalar kernel's IEEE operations in its order (no FMA:
// -ffp-contract=off; min and max with the operands in the order that makes _mm512_min_ps and
// _mm512_max_ps return what std::min and std::max return), so the result is area_warp_lines'
// bit for bit (tests/warp/area_warp_test.cpp).
#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/status.h"
#include "warp/warp_internal.h"

#pragma GCC push_options
#pragma GCC target("arch=x86-64-v4")
// GCC 12 warns inside avx512fintrin.h, where conversions start from _mm512_undefined_*().
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

namespace px::warp_isa::v4 {
namespace {




constexpr int kLanes = 16;
static_assert(kLanes == kAreaViews);
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kSliver = 1e-3f;  // as area_warp.cpp

// std::min(a, b) is (b < a) ? b : a, which _mm512_min_ps(b, a) returns (it returns its second
// operand unless the first is less); likewise std::max(a, b) = _mm512_max_ps(b, a).
inline __m512 std_min(__m512 a, __m512 b) { return _mm512_min_ps(b, a); }
inline __m512 std_max(__m512 a, __m512 b) { return _mm512_max_ps(b, a); }

// One target line of n pixels, lane-major: pixel j of lane v at [j * 16 + v].
struct Target {
  float *q, *r, *g, *b, *a, *lo, *hi;
  void clear(int n) const {
    const __m512 inf = _mm512_set1_ps(kInf), zero = _mm512_setzero_ps();
    for (int j = 0; j < n; ++j) {
      const std::size_t o = std::size_t(j) * kLanes;
      _mm512_storeu_ps(q + o, inf);
      _mm512_storeu_ps(r + o, zero);
      _mm512_storeu_ps(g + o, zero);
      _mm512_storeu_ps(b + o, zero);
      _mm512_storeu_ps(a + o, zero);
      _mm512_storeu_ps(lo + o, zero);
      _mm512_storeu_ps(hi + o, zero);
    }
  }
};

// Each lane's piece: area_warp.cpp's Piece.
struct Pieces {
  __m512i j;  // -1: none
  __m512 r, g, b, a, lo, hi, qw;
  __mmask16 has;  // lanes with j >= 0
};

// lay_over (area_warp.cpp) in the lanes of m. occ: each lane's pixels that hold something
// (bit j), where use_occ (lines of up to 32 pixels); else the pixel's extent tells (hi > lo).
inline void lay_over(const Pieces& p, __mmask16 m, const Target& t, __m512i& occ, bool use_occ) {
  m &= _mm512_cmp_ps_mask(p.a, _mm512_set1_ps(kSliver), _CMP_GT_OQ);
  if (!m) return;
  const __m512i idx = _mm512_add_epi32(_mm512_slli_epi32(p.j, 4), _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15));
  const __m512 zero = _mm512_setzero_ps();
  const __m512 q = _mm512_div_ps(p.qw, p.a);
  __m512 tlo = zero, thi = zero;
  __mmask16 occupied;
  if (use_occ) {
    const __m512i bit = _mm512_sllv_epi32(_mm512_set1_epi32(1), p.j);
    occupied = _mm512_mask_test_epi32_mask(m, occ, bit);
    occ = _mm512_mask_or_epi32(occ, m, occ, bit);
    if (occupied) {
      tlo = _mm512_mask_i32gather_ps(zero, occupied, idx, t.lo, 4);
      thi = _mm512_mask_i32gather_ps(zero, occupied, idx, t.hi, 4);
    }
  } else {
    tlo = _mm512_mask_i32gather_ps(zero, m, idx, t.lo, 4);
    thi = _mm512_mask_i32gather_ps(zero, m, idx, t.hi, 4);
    occupied = m & _mm512_cmp_ps_mask(thi, tlo, _CMP_GT_OQ);
  }
  __m512 r = p.r, g = p.g, b = p.b, a = p.a, tq = q, lo = p.lo, hi = p.hi;
  if (occupied) {
    const __m512 overlap = std_max(zero, _mm512_sub_ps(std_min(p.hi, thi), std_max(p.lo, tlo)));
    const __m512 density = std_min(_mm512_set1_ps(1.0f), _mm512_div_ps(p.a, std_max(_mm512_sub_ps(p.hi, p.lo), _mm512_set1_ps(1e-6f))));
    const __m512 keep = _mm512_sub_ps(_mm512_set1_ps(1.0f), _mm512_mul_ps(_mm512_div_ps(overlap, _mm512_sub_ps(thi, tlo)), density));
    const __m512 cr = _mm512_mask_i32gather_ps(zero, occupied, idx, t.r, 4);
    const __m512 cg = _mm512_mask_i32gather_ps(zero, occupied, idx, t.g, 4);
    const __m512 cb = _mm512_mask_i32gather_ps(zero, occupied, idx, t.b, 4);
    const __m512 ca = _mm512_mask_i32gather_ps(zero, occupied, idx, t.a, 4);
    const __m512 cq = _mm512_mask_i32gather_ps(zero, occupied, idx, t.q, 4);
    const __m512 kept_a = _mm512_mul_ps(ca, keep);
    r = _mm512_mask_add_ps(r, occupied, _mm512_mul_ps(cr, keep), p.r);
    g = _mm512_mask_add_ps(g, occupied, _mm512_mul_ps(cg, keep), p.g);
    b = _mm512_mask_add_ps(b, occupied, _mm512_mul_ps(cb, keep), p.b);
    a = _mm512_mask_add_ps(a, occupied, kept_a, p.a);
    // The depth of the surface that covers more; of the nearer where they cover about as much.
    const __m512 tie = _mm512_set1_ps(1e-3f);
    const __mmask16 take = _mm512_cmp_ps_mask(p.a, _mm512_add_ps(kept_a, tie), _CMP_GT_OQ) |
                           (_mm512_cmp_ps_mask(p.a, _mm512_sub_ps(kept_a, tie), _CMP_GE_OQ) & _mm512_cmp_ps_mask(q, cq, _CMP_LT_OQ));
    tq = _mm512_mask_mov_ps(tq, occupied & ~take, cq);
    lo = _mm512_mask_mov_ps(lo, occupied, std_min(tlo, p.lo));
    hi = _mm512_mask_mov_ps(hi, occupied, std_max(thi, p.hi));
  }
  // Stored lane by lane: for the few lanes a piece ends in at once, seven scatters measured
  // slower here (a column of 80 views: 3.6 against 2.8 ms, docs/performance.md).
  alignas(64) float buf[7][kLanes];
  alignas(64) int jj[kLanes];
  _mm512_store_ps(buf[0], r);
  _mm512_store_ps(buf[1], g);
  _mm512_store_ps(buf[2], b);
  _mm512_store_ps(buf[3], a);
  _mm512_store_ps(buf[4], tq);
  _mm512_store_ps(buf[5], lo);
  _mm512_store_ps(buf[6], hi);
  _mm512_store_si512(jj, idx);
  for (unsigned bits = m; bits; bits &= bits - 1) {
    const int l = __builtin_ctz(bits), o = jj[l];
    t.r[o] = buf[0][l]; t.g[o] = buf[1][l]; t.b[o] = buf[2][l]; t.a[o] = buf[3][l];
    t.q[o] = buf[4][l]; t.lo[o] = buf[5][l]; t.hi[o] = buf[6][l];
  }
}

// area_warp_line (area_warp.cpp) in the lanes of `active`, which all traverse one way, into t
// (empty on entry for those lanes). X: scratch of 16 floats a source sample.
void warp_line(const AreaLine& s, __m512 shift, __mmask16 active, bool forward, int n, int f, float* X, const Target& t) {
  const int first = s.first, end = s.end < 0 ? (s.length > 0 ? s.length : n * f) : s.end;
  if (first >= end || !active) return;
  const float inv_f = 1.0f / float(f), half = 0.5f * inv_f, fn = float(n);
  const float* const q = s.q;
  const std::uint8_t* const joins = s.joins;
  const __m512 lo_clamp = _mm512_set1_ps(-2.0f), hi_clamp = _mm512_set1_ps(fn + 2.0f);
  for (int i = first; i < end; ++i) {
    const float qi = std::fabs(q[i]) < kInf ? q[i] : 0.0f;
    const __m512 x = _mm512_add_ps(_mm512_set1_ps((float(i) + 0.5f) * inv_f - s.origin), _mm512_mul_ps(shift, _mm512_set1_ps(qi)));
    // std::clamp(x, lo, hi) = x < lo ? lo : hi < x ? hi : x
    _mm512_storeu_ps(X + std::size_t(i) * kLanes, std_max(lo_clamp, std_min(x, hi_clamp)));
  }
  const auto X_at = [&](int i) { return _mm512_loadu_ps(X + std::size_t(i) * kLanes); };
  const __m512 vhalf = _mm512_set1_ps(half), vpoint5 = _mm512_set1_ps(0.5f), zero = _mm512_setzero_ps(), vfn = _mm512_set1_ps(fn);
  const __m512i nm1 = _mm512_set1_epi32(n - 1), one = _mm512_set1_epi32(1);
  // Which pixels of each lane hold something (bit j; lines of up to 32 pixels, else the
  // state's own extent tells: empty where hi <= lo).
  const bool use_occ = n <= 32;
  __m512i occ = _mm512_setzero_si512();
  Pieces p;
  p.j = _mm512_set1_epi32(-1);
  p.r = p.g = p.b = p.a = p.lo = p.hi = p.qw = zero;
  p.has = 0;
  const int step = forward ? 1 : -1;
  for (int i = forward ? first : end - 1; i >= first && i < end; i += step) {
    if (p.has && !joins[forward ? i : i + 1]) {  // a new surface: lay the last one's pieces
      lay_over(p, p.has, t, occ, use_occ);
      p.j = _mm512_set1_epi32(-1);
      p.has = 0;
    }
    const float qi = q[i];
    if (!(std::fabs(qi) < kInf)) continue;
    const __m512 x = X_at(i);
    const __m512 left = joins[i] ? _mm512_mul_ps(vpoint5, _mm512_add_ps(X_at(std::max(i - 1, first)), x)) : _mm512_sub_ps(x, vhalf);
    const __m512 right = joins[i + 1] ? _mm512_mul_ps(vpoint5, _mm512_add_ps(x, X_at(std::min(i + 1, end - 1)))) : _mm512_add_ps(x, vhalf);
    const __m512 L = std_max(zero, left), R = std_min(vfn, right);
    const __mmask16 valid = active & _mm512_cmp_ps_mask(R, L, _CMP_GT_OQ);
    if (!valid) continue;  // folded over or off the line, in every lane
    const Premul c = unpack(s.color[i]);
    const __m512 cr = _mm512_set1_ps(c.r), cg = _mm512_set1_ps(c.g), cb = _mm512_set1_ps(c.b), ca = _mm512_set1_ps(c.a);
    const __m512 qca = _mm512_set1_ps(qi * c.a);
    const __m512i j0 = _mm512_cvttps_epi32(L);
    const __m512i j1 = _mm512_min_epi32(nm1, _mm512_sub_epi32(_mm512_cvttps_epi32(_mm512_roundscale_ps(R, _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC)), one));
    const __m512i span = _mm512_sub_epi32(j1, j0);
    const int k_end = _mm512_mask_reduce_max_epi32(valid, span);
    for (int k = 0; k <= k_end; ++k) {
      const __m512i vk = _mm512_set1_epi32(k);
      __mmask16 m = valid & _mm512_cmp_epi32_mask(vk, span, _MM_CMPINT_LE);
      const __m512i j = forward ? _mm512_add_epi32(j0, vk) : _mm512_sub_epi32(j1, vk);  // in the order of the traversal
      const __m512 fj = _mm512_cvtepi32_ps(j), fj1 = _mm512_cvtepi32_ps(_mm512_add_epi32(j, one));
      const __m512 l = _mm512_sub_ps(std_max(L, fj), fj), h = _mm512_sub_ps(std_min(R, fj1), fj);
      const __m512 o = _mm512_sub_ps(h, l);
      m &= _mm512_cmp_ps_mask(o, zero, _CMP_GT_OQ);
      if (!m) continue;
      const __mmask16 fresh = m & _mm512_cmp_epi32_mask(j, p.j, _MM_CMPINT_NE);
      if (fresh & p.has) lay_over(p, fresh & p.has, t, occ, use_occ);
      if (fresh) {  // p = Piece{j, {}, l, h, 0}
        p.j = _mm512_mask_mov_epi32(p.j, fresh, j);
        p.r = _mm512_mask_mov_ps(p.r, fresh, zero);
        p.g = _mm512_mask_mov_ps(p.g, fresh, zero);
        p.b = _mm512_mask_mov_ps(p.b, fresh, zero);
        p.a = _mm512_mask_mov_ps(p.a, fresh, zero);
        p.qw = _mm512_mask_mov_ps(p.qw, fresh, zero);
        p.lo = _mm512_mask_mov_ps(p.lo, fresh, l);
        p.hi = _mm512_mask_mov_ps(p.hi, fresh, h);
        p.has |= fresh;
      }
      p.r = _mm512_mask_add_ps(p.r, m, p.r, _mm512_mul_ps(cr, o));
      p.g = _mm512_mask_add_ps(p.g, m, p.g, _mm512_mul_ps(cg, o));
      p.b = _mm512_mask_add_ps(p.b, m, p.b, _mm512_mul_ps(cb, o));
      p.a = _mm512_mask_add_ps(p.a, m, p.a, _mm512_mul_ps(ca, o));
      p.qw = _mm512_mask_add_ps(p.qw, m, p.qw, _mm512_mul_ps(qca, o));
      p.lo = _mm512_mask_mov_ps(p.lo, m, std_min(p.lo, l));
      p.hi = _mm512_mask_mov_ps(p.hi, m, std_max(p.hi, h));
    }
  }
  if (p.has) lay_over(p, p.has, t, occ, use_occ);
}

// Pixel j of two lane-major targets: t, what is there, and u, what comes over or beside it;
// `brings`: the lanes where u has coverage, split into `only` (t has none) and `both`.
struct PixelPair {
  __m512 tr, tg, tb, ta, tq, ur, ug, ub, ua, uq;
  __mmask16 brings, only, both;
};
inline bool load_pair(const Target& t, const Target& u, int j, PixelPair& p) {
  const std::size_t o = std::size_t(j) * kLanes;
  const __m512 sliver = _mm512_set1_ps(kSliver);
  p.ua = _mm512_loadu_ps(u.a + o);
  p.brings = _mm512_cmp_ps_mask(p.ua, sliver, _CMP_GT_OQ);
  if (!p.brings) return false;
  p.ta = _mm512_loadu_ps(t.a + o);
  p.only = p.brings & ~_mm512_cmp_ps_mask(p.ta, sliver, _CMP_GT_OQ);
  p.both = p.brings & ~p.only;
  p.tr = _mm512_loadu_ps(t.r + o), p.tg = _mm512_loadu_ps(t.g + o), p.tb = _mm512_loadu_ps(t.b + o), p.tq = _mm512_loadu_ps(t.q + o);
  p.ur = _mm512_loadu_ps(u.r + o), p.ug = _mm512_loadu_ps(u.g + o), p.ub = _mm512_loadu_ps(u.b + o), p.uq = _mm512_loadu_ps(u.q + o);
  return true;
}

// area_warp_source (area_warp.cpp): front, then the back layer added where it brings coverage,
// the front's first where both would exceed full coverage. t2: scratch target.
void warp_source(const AreaSource& s, __m512 shift, __mmask16 lanes, int n, int f, float* X, const Target& t, const Target& t2) {
  const __mmask16 fwd = lanes & _mm512_cmp_ps_mask(shift, _mm512_setzero_ps(), _CMP_GE_OQ), bwd = lanes & ~fwd;
  warp_line(s.front, shift, fwd, true, n, f, X, t);
  warp_line(s.front, shift, bwd, false, n, f, X, t);
  if (!s.back.q || (s.back.end >= 0 && s.back.first >= s.back.end)) return;
  t2.clear(n);
  warp_line(s.back, shift, fwd, true, n, f, X, t2);
  warp_line(s.back, shift, bwd, false, n, f, X, t2);
  const __m512 one = _mm512_set1_ps(1.0f);
  PixelPair p;
  for (int j = 0; j < n; ++j) {
    if (!load_pair(t, t2, j, p)) continue;
    const std::size_t o = std::size_t(j) * kLanes;
    const __m512 k = std_min(one, _mm512_div_ps(_mm512_sub_ps(one, p.ta), p.ua));
    const __m512 add_a = _mm512_mul_ps(p.ua, k);
    const __m512 r = _mm512_mask_mov_ps(_mm512_add_ps(p.tr, _mm512_mul_ps(p.ur, k)), p.only, p.ur);
    const __m512 g = _mm512_mask_mov_ps(_mm512_add_ps(p.tg, _mm512_mul_ps(p.ug, k)), p.only, p.ug);
    const __m512 b = _mm512_mask_mov_ps(_mm512_add_ps(p.tb, _mm512_mul_ps(p.ub, k)), p.only, p.ub);
    const __m512 a = _mm512_mask_mov_ps(_mm512_add_ps(p.ta, add_a), p.only, p.ua);
    const __mmask16 take_q = p.only | (p.both & _mm512_cmp_ps_mask(add_a, p.ta, _CMP_GT_OQ));
    _mm512_mask_storeu_ps(t.r + o, p.brings, r);
    _mm512_mask_storeu_ps(t.g + o, p.brings, g);
    _mm512_mask_storeu_ps(t.b + o, p.brings, b);
    _mm512_mask_storeu_ps(t.a + o, p.brings, a);
    _mm512_mask_storeu_ps(t.q + o, take_q, p.uq);
  }
}

}  // namespace

void area_warp_views_isa(const AreaSource& a, const AreaSource& b, const float* shift_a, const float* shift_b,
                         const float* weight_b, int views, int n, int f, float join_dq, std::vector<float>& lanes,
                         float* const* out_q, Premul* const* out_color) {
  PX_ASSERT(a.front.q && a.front.color && a.front.joins && f >= 1 && views >= 1 && views <= kLanes);
  const std::size_t line = std::size_t(n) * kLanes;
  // The source lines' samples (f a target pixel, and their margin's): X holds their positions.
  std::size_t samples = std::size_t(n) * f;
  for (const AreaLine* l : {&a.front, &a.back, &b.front, &b.back})
    if (l->q) samples = std::max(samples, std::size_t(l->length > 0 ? l->length : n * f));
  lanes.resize(samples * kLanes + 3 * 7 * line);
  float* const X = lanes.data();
  const auto target = [&](int k) {
    float* base = X + samples * kLanes + std::size_t(k) * 7 * line;
    return Target{base, base + line, base + 2 * line, base + 3 * line, base + 4 * line, base + 5 * line, base + 6 * line};
  };
  const Target ta = target(0), tb = target(1), t2 = target(2);
  const __mmask16 used = __mmask16((1u << views) - 1u);
  const __m512 zero = _mm512_setzero_ps();
  ta.clear(n);
  warp_source(a, _mm512_maskz_loadu_ps(used, shift_a), used, n, f, X, ta, t2);
  if (b.front.q) {
    tb.clear(n);
    const __m512 wb = _mm512_maskz_loadu_ps(used, weight_b);
    warp_source(b, _mm512_maskz_loadu_ps(used, shift_b), used, n, f, X, tb, t2);
    // One surface seen by both: the colours blend towards the nearer source; otherwise the
    // nearer is laid over the farther (area_warp_lines).
    const __m512 one = _mm512_set1_ps(1.0f), dq = _mm512_set1_ps(join_dq);
    const __m512 wa = _mm512_sub_ps(one, wb);
    const __mmask16 b_only_source = _mm512_cmp_ps_mask(wb, one, _CMP_GE_OQ), a_only_source = _mm512_cmp_ps_mask(wb, zero, _CMP_LE_OQ);
    PixelPair pp;
    for (int j = 0; j < n; ++j) {
      if (!load_pair(ta, tb, j, pp)) continue;
      const std::size_t o = std::size_t(j) * kLanes;
      const __mmask16 has_b = pp.brings, only_b = pp.only, both = pp.both;
      const __m512 caa = pp.ta, car = pp.tr, cag = pp.tg, cab = pp.tb, qa = pp.tq;
      const __m512 cba = pp.ua, cbr = pp.ur, cbg = pp.ug, cbb = pp.ub, qb = pp.uq;
      const __mmask16 same = both & _mm512_cmp_ps_mask(_mm512_abs_ps(_mm512_sub_ps(qa, qb)), dq, _CMP_LE_OQ), other = both & ~same;
      // Blend (same surface).
      const __m512 cover = std_max(caa, cba);
      const __m512 norm = _mm512_add_ps(_mm512_mul_ps(wa, caa), _mm512_mul_ps(wb, cba));
      const __m512 k = _mm512_mask_div_ps(zero, _mm512_cmp_ps_mask(norm, zero, _CMP_GT_OQ), cover, norm);
      __m512 r = _mm512_mul_ps(_mm512_add_ps(_mm512_mul_ps(wa, car), _mm512_mul_ps(wb, cbr)), k);
      __m512 g = _mm512_mul_ps(_mm512_add_ps(_mm512_mul_ps(wa, cag), _mm512_mul_ps(wb, cbg)), k);
      __m512 bl = _mm512_mul_ps(_mm512_add_ps(_mm512_mul_ps(wa, cab), _mm512_mul_ps(wb, cbb)), k);
      __m512 al = cover;
      __m512 q = _mm512_add_ps(qa, _mm512_mul_ps(_mm512_sub_ps(qb, qa), wb));
      // Over (different surfaces): a is nearer where weight_b <= 0, or it is not b's alone and qa <= qb.
      const __mmask16 a_near = a_only_source | (~b_only_source & _mm512_cmp_ps_mask(qa, qb, _CMP_LE_OQ));
      const __m512 nr = _mm512_mask_mov_ps(cbr, a_near, car), ng = _mm512_mask_mov_ps(cbg, a_near, cag);
      const __m512 nb = _mm512_mask_mov_ps(cbb, a_near, cab), na = _mm512_mask_mov_ps(cba, a_near, caa);
      const __m512 fr = _mm512_mask_mov_ps(car, a_near, cbr), fg = _mm512_mask_mov_ps(cag, a_near, cbg);
      const __m512 fb = _mm512_mask_mov_ps(cab, a_near, cbb), fa = _mm512_mask_mov_ps(caa, a_near, cba);
      const __m512 nq = _mm512_mask_mov_ps(qb, a_near, qa), fq = _mm512_mask_mov_ps(qa, a_near, qb);
      const __m512 rest = _mm512_sub_ps(one, na);
      const __m512 under_a = _mm512_mul_ps(fa, rest);
      r = _mm512_mask_mov_ps(r, other, _mm512_add_ps(nr, _mm512_mul_ps(fr, rest)));
      g = _mm512_mask_mov_ps(g, other, _mm512_add_ps(ng, _mm512_mul_ps(fg, rest)));
      bl = _mm512_mask_mov_ps(bl, other, _mm512_add_ps(nb, _mm512_mul_ps(fb, rest)));
      al = _mm512_mask_mov_ps(al, other, _mm512_add_ps(na, under_a));
      q = _mm512_mask_mov_ps(q, other, _mm512_mask_mov_ps(fq, _mm512_cmp_ps_mask(na, under_a, _CMP_GE_OQ), nq));
      // b alone.
      r = _mm512_mask_mov_ps(r, only_b, cbr);
      g = _mm512_mask_mov_ps(g, only_b, cbg);
      bl = _mm512_mask_mov_ps(bl, only_b, cbb);
      al = _mm512_mask_mov_ps(al, only_b, cba);
      q = _mm512_mask_mov_ps(q, only_b, qb);
      _mm512_mask_storeu_ps(ta.r + o, has_b, r);
      _mm512_mask_storeu_ps(ta.g + o, has_b, g);
      _mm512_mask_storeu_ps(ta.b + o, has_b, bl);
      _mm512_mask_storeu_ps(ta.a + o, has_b, al);
      _mm512_mask_storeu_ps(ta.q + o, has_b, q);
    }
  }
  for (int v = 0; v < views; ++v) {
    float* oq = out_q[v];
    Premul* oc = out_color[v];
    for (int j = 0; j < n; ++j) {
      const std::size_t o = std::size_t(j) * kLanes + std::size_t(v);
      oq[j] = ta.q[o];
      oc[j] = {ta.r[o], ta.g[o], ta.b[o], ta.a[o]};
    }
  }
}

}  // namespace px::warp_isa::v4

#pragma GCC diagnostic pop
#pragma GCC pop_options
