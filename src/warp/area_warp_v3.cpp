// The area warp (area_warp.cpp) of up to 16 views, one AVX2 lane a view, eight views at a time
// (a column of 16: two passes), for x86-64-v3 (GCC's target pragma; area_warp.cpp picks it at
// run time where the CPU has AVX2 but not AVX-512, warp_internal.h).
//
// area_warp_v4.cpp's kernel with AVX2's means: no mask registers (a lane mask is a vector of
// all-ones lanes, as AVX2's compares give it, and blends take what the masked operations
// did), masked gathers, masked loads where a view's shift may lie past the last view, and
// stores lane by lane where a piece ends, as there (AVX2 has no scatter). The views of one
// grid column warp the same source lines, with the same joins and traversal; what differs per
// lane is where a sample lands and when a lane's piece is complete and laid over that lane's
// target pixel. The targets are lane-major (field[j * 8 + lane]).
//
// Every lane does the scalar kernel's IEEE operations in its order (no FMA, though x86-64-v3
// has it: -ffp-contract=off; min and max with the operands in the order that makes
// _mm256_min_ps and _mm256_max_ps return what std::min and std::max return), so the result
// is area_warp_lines' bit for bit (tests/warp/area_warp_test.cpp).
#include <immintrin.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>

#include "core/status.h"
#include "warp/warp_internal.h"

#pragma GCC push_options
#pragma GCC target("arch=x86-64-v3")

namespace px::warp_isa::v3 {
namespace {

constexpr int kLanes = 8;
static_assert(2 * kLanes == kAreaViews);
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kSliver = 1e-3f;  // as area_warp.cpp

// std::min(a, b) is (b < a) ? b : a, which _mm256_min_ps(b, a) returns (it returns its second
// operand unless the first is less); likewise std::max(a, b) = _mm256_max_ps(b, a).
inline __m256 std_min(__m256 a, __m256 b) { return _mm256_min_ps(b, a); }
inline __m256 std_max(__m256 a, __m256 b) { return _mm256_max_ps(b, a); }

// A lane mask: all ones in the lanes it holds. m ? b : a lane by lane, and the lanes as bits.
using Mask = __m256;
inline __m256 select(__m256 a, __m256 b, Mask m) { return _mm256_blendv_ps(a, b, m); }
inline __m256i select(__m256i a, __m256i b, Mask m) {
  return _mm256_castps_si256(_mm256_blendv_ps(_mm256_castsi256_ps(a), _mm256_castsi256_ps(b), m));
}
inline unsigned bits(Mask m) { return unsigned(_mm256_movemask_ps(m)); }
inline Mask both(Mask a, Mask b) { return _mm256_and_ps(a, b); }
inline Mask either(Mask a, Mask b) { return _mm256_or_ps(a, b); }
inline Mask but_not(Mask a, Mask b) { return _mm256_andnot_ps(b, a); }  // a & ~b
inline Mask as_mask(__m256i m) { return _mm256_castsi256_ps(m); }
inline Mask cmp_gt(__m256 a, __m256 b) { return _mm256_cmp_ps(a, b, _CMP_GT_OQ); }
inline Mask cmp_ge(__m256 a, __m256 b) { return _mm256_cmp_ps(a, b, _CMP_GE_OQ); }
inline Mask cmp_lt(__m256 a, __m256 b) { return _mm256_cmp_ps(a, b, _CMP_LT_OQ); }
inline Mask cmp_le(__m256 a, __m256 b) { return _mm256_cmp_ps(a, b, _CMP_LE_OQ); }
inline __m256i lane_index() { return _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7); }

// The largest of v's lanes in m (m not empty).
inline int max_in(__m256i v, Mask m) {
  const __m256i s = select(_mm256_set1_epi32(INT_MIN), v, m);
  __m128i x = _mm_max_epi32(_mm256_castsi256_si128(s), _mm256_extracti128_si256(s, 1));
  x = _mm_max_epi32(x, _mm_shuffle_epi32(x, _MM_SHUFFLE(1, 0, 3, 2)));
  x = _mm_max_epi32(x, _mm_shuffle_epi32(x, _MM_SHUFFLE(2, 3, 0, 1)));
  return _mm_cvtsi128_si32(x);
}

// One target line of n pixels, lane-major: pixel j of lane v at [j * 8 + v].
struct Target {
  float *q, *r, *g, *b, *a, *lo, *hi;
  void clear(int n) const {
    const __m256 inf = _mm256_set1_ps(kInf), zero = _mm256_setzero_ps();
    for (int j = 0; j < n; ++j) {
      const std::size_t o = std::size_t(j) * kLanes;
      _mm256_storeu_ps(q + o, inf);
      _mm256_storeu_ps(r + o, zero);
      _mm256_storeu_ps(g + o, zero);
      _mm256_storeu_ps(b + o, zero);
      _mm256_storeu_ps(a + o, zero);
      _mm256_storeu_ps(lo + o, zero);
      _mm256_storeu_ps(hi + o, zero);
    }
  }
};

// Each lane's piece: area_warp.cpp's Piece.
struct Pieces {
  __m256i j;  // -1: none
  __m256 r, g, b, a, lo, hi, qw;
  Mask has;  // lanes with j >= 0
};

// lay_over (area_warp.cpp) in the lanes of m. occ: each lane's pixels that hold something
// (bit j), where use_occ (lines of up to 32 pixels); else the pixel's extent tells (hi > lo).
inline void lay_over(const Pieces& p, Mask m, const Target& t, __m256i& occ, bool use_occ) {
  m = both(m, cmp_gt(p.a, _mm256_set1_ps(kSliver)));
  if (!bits(m)) return;
  const __m256i idx = _mm256_add_epi32(_mm256_slli_epi32(p.j, 3), lane_index());
  const __m256 zero = _mm256_setzero_ps();
  const __m256 q = _mm256_div_ps(p.qw, p.a);
  __m256 tlo = zero, thi = zero;
  Mask occupied;
  if (use_occ) {
    // (a count past 31, p.j = -1 in the lanes without a piece, shifts the bit out: 0)
    const __m256i bit = _mm256_sllv_epi32(_mm256_set1_epi32(1), p.j);
    const __m256i held = _mm256_and_si256(occ, bit);
    occupied = but_not(m, as_mask(_mm256_cmpeq_epi32(held, _mm256_setzero_si256())));
    occ = _mm256_or_si256(occ, _mm256_and_si256(bit, _mm256_castps_si256(m)));
    if (bits(occupied)) {
      tlo = _mm256_mask_i32gather_ps(zero, t.lo, idx, occupied, 4);
      thi = _mm256_mask_i32gather_ps(zero, t.hi, idx, occupied, 4);
    }
  } else {
    tlo = _mm256_mask_i32gather_ps(zero, t.lo, idx, m, 4);
    thi = _mm256_mask_i32gather_ps(zero, t.hi, idx, m, 4);
    occupied = both(m, cmp_gt(thi, tlo));
  }
  __m256 r = p.r, g = p.g, b = p.b, a = p.a, tq = q, lo = p.lo, hi = p.hi;
  if (bits(occupied)) {
    const __m256 one = _mm256_set1_ps(1.0f);
    const __m256 overlap = std_max(zero, _mm256_sub_ps(std_min(p.hi, thi), std_max(p.lo, tlo)));
    const __m256 density = std_min(one, _mm256_div_ps(p.a, std_max(_mm256_sub_ps(p.hi, p.lo), _mm256_set1_ps(1e-6f))));
    const __m256 keep = _mm256_sub_ps(one, _mm256_mul_ps(_mm256_div_ps(overlap, _mm256_sub_ps(thi, tlo)), density));
    const __m256 cr = _mm256_mask_i32gather_ps(zero, t.r, idx, occupied, 4);
    const __m256 cg = _mm256_mask_i32gather_ps(zero, t.g, idx, occupied, 4);
    const __m256 cb = _mm256_mask_i32gather_ps(zero, t.b, idx, occupied, 4);
    const __m256 ca = _mm256_mask_i32gather_ps(zero, t.a, idx, occupied, 4);
    const __m256 cq = _mm256_mask_i32gather_ps(zero, t.q, idx, occupied, 4);
    const __m256 kept_a = _mm256_mul_ps(ca, keep);
    r = select(r, _mm256_add_ps(_mm256_mul_ps(cr, keep), p.r), occupied);
    g = select(g, _mm256_add_ps(_mm256_mul_ps(cg, keep), p.g), occupied);
    b = select(b, _mm256_add_ps(_mm256_mul_ps(cb, keep), p.b), occupied);
    a = select(a, _mm256_add_ps(kept_a, p.a), occupied);
    // The depth of the surface that covers more; of the nearer where they cover about as much.
    const __m256 tie = _mm256_set1_ps(1e-3f);
    const Mask take = either(cmp_gt(p.a, _mm256_add_ps(kept_a, tie)),
                             both(cmp_ge(p.a, _mm256_sub_ps(kept_a, tie)), cmp_lt(q, cq)));
    tq = select(tq, cq, but_not(occupied, take));
    lo = select(lo, std_min(tlo, p.lo), occupied);
    hi = select(hi, std_max(thi, p.hi), occupied);
  }
  // Stored lane by lane (AVX2 has no scatter; on AVX-512 seven scatters measured slower than
  // this, area_warp_v4.cpp).
  alignas(32) float buf[7][kLanes];
  alignas(32) int jj[kLanes];
  _mm256_store_ps(buf[0], r);
  _mm256_store_ps(buf[1], g);
  _mm256_store_ps(buf[2], b);
  _mm256_store_ps(buf[3], a);
  _mm256_store_ps(buf[4], tq);
  _mm256_store_ps(buf[5], lo);
  _mm256_store_ps(buf[6], hi);
  _mm256_store_si256(reinterpret_cast<__m256i*>(jj), idx);
  for (unsigned left = bits(m); left; left &= left - 1) {
    const int l = __builtin_ctz(left), o = jj[l];
    t.r[o] = buf[0][l]; t.g[o] = buf[1][l]; t.b[o] = buf[2][l]; t.a[o] = buf[3][l];
    t.q[o] = buf[4][l]; t.lo[o] = buf[5][l]; t.hi[o] = buf[6][l];
  }
}

// area_warp_line (area_warp.cpp) in the lanes of `active`, which all traverse one way, into t
// (empty on entry for those lanes). X: scratch of 8 floats a source sample.
void warp_line(const AreaLine& s, __m256 shift, Mask active, bool forward, int n, int f, float* X, const Target& t) {
  const int first = s.first, end = s.end < 0 ? (s.length > 0 ? s.length : n * f) : s.end;
  if (first >= end || !bits(active)) return;
  const float inv_f = 1.0f / float(f), half = 0.5f * inv_f, fn = float(n);
  const float* const q = s.q;
  const std::uint8_t* const joins = s.joins;
  const __m256 lo_clamp = _mm256_set1_ps(-2.0f), hi_clamp = _mm256_set1_ps(fn + 2.0f);
  for (int i = first; i < end; ++i) {
    const float qi = std::fabs(q[i]) < kInf ? q[i] : 0.0f;
    const __m256 x = _mm256_add_ps(_mm256_set1_ps((float(i) + 0.5f) * inv_f - s.origin), _mm256_mul_ps(shift, _mm256_set1_ps(qi)));
    // std::clamp(x, lo, hi) = x < lo ? lo : hi < x ? hi : x
    _mm256_storeu_ps(X + std::size_t(i) * kLanes, std_max(lo_clamp, std_min(x, hi_clamp)));
  }
  const auto X_at = [&](int i) { return _mm256_loadu_ps(X + std::size_t(i) * kLanes); };
  const __m256 vhalf = _mm256_set1_ps(half), vpoint5 = _mm256_set1_ps(0.5f), zero = _mm256_setzero_ps(), vfn = _mm256_set1_ps(fn);
  const __m256i nm1 = _mm256_set1_epi32(n - 1), one = _mm256_set1_epi32(1);
  // Which pixels of each lane hold something (bit j; lines of up to 32 pixels, else the
  // state's own extent tells: empty where hi <= lo).
  const bool use_occ = n <= 32;
  __m256i occ = _mm256_setzero_si256();
  Pieces p;
  p.j = _mm256_set1_epi32(-1);
  p.r = p.g = p.b = p.a = p.lo = p.hi = p.qw = zero;
  p.has = zero;
  const int step = forward ? 1 : -1;
  for (int i = forward ? first : end - 1; i >= first && i < end; i += step) {
    if (bits(p.has) && !joins[forward ? i : i + 1]) {  // a new surface: lay the last one's pieces
      lay_over(p, p.has, t, occ, use_occ);
      p.j = _mm256_set1_epi32(-1);
      p.has = zero;
    }
    const float qi = q[i];
    if (!(std::fabs(qi) < kInf)) continue;
    const __m256 x = X_at(i);
    const __m256 left = joins[i] ? _mm256_mul_ps(vpoint5, _mm256_add_ps(X_at(std::max(i - 1, first)), x)) : _mm256_sub_ps(x, vhalf);
    const __m256 right = joins[i + 1] ? _mm256_mul_ps(vpoint5, _mm256_add_ps(x, X_at(std::min(i + 1, end - 1)))) : _mm256_add_ps(x, vhalf);
    const __m256 L = std_max(zero, left), R = std_min(vfn, right);
    const Mask valid = both(active, cmp_gt(R, L));
    if (!bits(valid)) continue;  // folded over or off the line, in every lane
    const Premul c = unpack(s.color[i]);
    const __m256 cr = _mm256_set1_ps(c.r), cg = _mm256_set1_ps(c.g), cb = _mm256_set1_ps(c.b), ca = _mm256_set1_ps(c.a);
    const __m256 qca = _mm256_set1_ps(qi * c.a);
    const __m256i j0 = _mm256_cvttps_epi32(L);
    const __m256i j1 = _mm256_min_epi32(nm1, _mm256_sub_epi32(_mm256_cvttps_epi32(_mm256_ceil_ps(R)), one));
    const __m256i span = _mm256_sub_epi32(j1, j0);
    const int k_end = max_in(span, valid);
    for (int k = 0; k <= k_end; ++k) {
      const __m256i vk = _mm256_set1_epi32(k);
      Mask m = but_not(valid, as_mask(_mm256_cmpgt_epi32(vk, span)));  // k <= span
      const __m256i j = forward ? _mm256_add_epi32(j0, vk) : _mm256_sub_epi32(j1, vk);  // in the order of the traversal
      const __m256 fj = _mm256_cvtepi32_ps(j), fj1 = _mm256_cvtepi32_ps(_mm256_add_epi32(j, one));
      const __m256 l = _mm256_sub_ps(std_max(L, fj), fj), h = _mm256_sub_ps(std_min(R, fj1), fj);
      const __m256 o = _mm256_sub_ps(h, l);
      m = both(m, cmp_gt(o, zero));
      if (!bits(m)) continue;
      const Mask fresh = but_not(m, as_mask(_mm256_cmpeq_epi32(j, p.j)));
      const Mask ends = both(fresh, p.has);
      if (bits(ends)) lay_over(p, ends, t, occ, use_occ);
      if (bits(fresh)) {  // p = Piece{j, {}, l, h, 0}
        p.j = select(p.j, j, fresh);
        p.r = select(p.r, zero, fresh);
        p.g = select(p.g, zero, fresh);
        p.b = select(p.b, zero, fresh);
        p.a = select(p.a, zero, fresh);
        p.qw = select(p.qw, zero, fresh);
        p.lo = select(p.lo, l, fresh);
        p.hi = select(p.hi, h, fresh);
        p.has = either(p.has, fresh);
      }
      p.r = select(p.r, _mm256_add_ps(p.r, _mm256_mul_ps(cr, o)), m);
      p.g = select(p.g, _mm256_add_ps(p.g, _mm256_mul_ps(cg, o)), m);
      p.b = select(p.b, _mm256_add_ps(p.b, _mm256_mul_ps(cb, o)), m);
      p.a = select(p.a, _mm256_add_ps(p.a, _mm256_mul_ps(ca, o)), m);
      p.qw = select(p.qw, _mm256_add_ps(p.qw, _mm256_mul_ps(qca, o)), m);
      p.lo = select(p.lo, std_min(p.lo, l), m);
      p.hi = select(p.hi, std_max(p.hi, h), m);
    }
  }
  if (bits(p.has)) lay_over(p, p.has, t, occ, use_occ);
}

// Pixel j of two lane-major targets: t, what is there, and u, what comes over or beside it;
// `brings`: the lanes where u has coverage, split into `only` (t has none) and `both`.
struct PixelPair {
  __m256 tr, tg, tb, ta, tq, ur, ug, ub, ua, uq;
  Mask brings, only, both;
};
inline bool load_pair(const Target& t, const Target& u, int j, PixelPair& p) {
  const std::size_t o = std::size_t(j) * kLanes;
  const __m256 sliver = _mm256_set1_ps(kSliver);
  p.ua = _mm256_loadu_ps(u.a + o);
  p.brings = cmp_gt(p.ua, sliver);
  if (!bits(p.brings)) return false;
  p.ta = _mm256_loadu_ps(t.a + o);
  p.only = but_not(p.brings, cmp_gt(p.ta, sliver));
  p.both = but_not(p.brings, p.only);
  p.tr = _mm256_loadu_ps(t.r + o), p.tg = _mm256_loadu_ps(t.g + o), p.tb = _mm256_loadu_ps(t.b + o), p.tq = _mm256_loadu_ps(t.q + o);
  p.ur = _mm256_loadu_ps(u.r + o), p.ug = _mm256_loadu_ps(u.g + o), p.ub = _mm256_loadu_ps(u.b + o), p.uq = _mm256_loadu_ps(u.q + o);
  return true;
}

// area_warp_source (area_warp.cpp): front, then the back layer added where it brings coverage,
// the front's first where both would exceed full coverage. t2: scratch target.
void warp_source(const AreaSource& s, __m256 shift, Mask lanes, int n, int f, float* X, const Target& t, const Target& t2) {
  const Mask fwd = both(lanes, cmp_ge(shift, _mm256_setzero_ps())), bwd = but_not(lanes, fwd);
  warp_line(s.front, shift, fwd, true, n, f, X, t);
  warp_line(s.front, shift, bwd, false, n, f, X, t);
  if (!s.back.q || (s.back.end >= 0 && s.back.first >= s.back.end)) return;
  t2.clear(n);
  warp_line(s.back, shift, fwd, true, n, f, X, t2);
  warp_line(s.back, shift, bwd, false, n, f, X, t2);
  const __m256 one = _mm256_set1_ps(1.0f);
  PixelPair p;
  for (int j = 0; j < n; ++j) {
    if (!load_pair(t, t2, j, p)) continue;
    const std::size_t o = std::size_t(j) * kLanes;
    const __m256 k = std_min(one, _mm256_div_ps(_mm256_sub_ps(one, p.ta), p.ua));
    const __m256 add_a = _mm256_mul_ps(p.ua, k);
    const __m256 r = select(_mm256_add_ps(p.tr, _mm256_mul_ps(p.ur, k)), p.ur, p.only);
    const __m256 g = select(_mm256_add_ps(p.tg, _mm256_mul_ps(p.ug, k)), p.ug, p.only);
    const __m256 b = select(_mm256_add_ps(p.tb, _mm256_mul_ps(p.ub, k)), p.ub, p.only);
    const __m256 a = select(_mm256_add_ps(p.ta, add_a), p.ua, p.only);
    const Mask take_q = either(p.only, both(p.both, cmp_gt(add_a, p.ta)));
    _mm256_storeu_ps(t.r + o, select(p.tr, r, p.brings));
    _mm256_storeu_ps(t.g + o, select(p.tg, g, p.brings));
    _mm256_storeu_ps(t.b + o, select(p.tb, b, p.brings));
    _mm256_storeu_ps(t.a + o, select(p.ta, a, p.brings));
    _mm256_storeu_ps(t.q + o, select(p.tq, p.uq, take_q));
  }
}

// Views v < views (1..8) of area_warp_views_isa (below), their shifts and weights from
// shift_a[v], shift_b[v] and weight_b[v] (the last two read only with b.front.q), into the
// targets ta (the result), tb and t2 (scratch).
void warp_views(const AreaSource& a, const AreaSource& b, const float* shift_a, const float* shift_b, const float* weight_b,
                int views, int n, int f, float join_dq, float* X, const Target& ta, const Target& tb, const Target& t2,
                float* const* out_q, Premul* const* out_color) {
  const __m256i used_i = _mm256_cmpgt_epi32(_mm256_set1_epi32(views), lane_index());
  const Mask used = as_mask(used_i);
  const __m256 zero = _mm256_setzero_ps();
  ta.clear(n);
  warp_source(a, _mm256_maskload_ps(shift_a, used_i), used, n, f, X, ta, t2);
  if (b.front.q) {
    tb.clear(n);
    const __m256 wb = _mm256_maskload_ps(weight_b, used_i);
    warp_source(b, _mm256_maskload_ps(shift_b, used_i), used, n, f, X, tb, t2);
    // One surface seen by both: the colours blend towards the nearer source; otherwise the
    // nearer is laid over the farther (area_warp_lines).
    const __m256 one = _mm256_set1_ps(1.0f), dq = _mm256_set1_ps(join_dq), sign = _mm256_set1_ps(-0.0f);
    const __m256 wa = _mm256_sub_ps(one, wb);
    const Mask b_only_source = cmp_ge(wb, one), a_only_source = cmp_le(wb, zero);
    PixelPair pp;
    for (int j = 0; j < n; ++j) {
      if (!load_pair(ta, tb, j, pp)) continue;
      const std::size_t o = std::size_t(j) * kLanes;
      const __m256 caa = pp.ta, car = pp.tr, cag = pp.tg, cab = pp.tb, qa = pp.tq;
      const __m256 cba = pp.ua, cbr = pp.ur, cbg = pp.ug, cbb = pp.ub, qb = pp.uq;
      const Mask same = both(pp.both, cmp_le(_mm256_andnot_ps(sign, _mm256_sub_ps(qa, qb)), dq)), other = but_not(pp.both, same);
      // Blend (same surface).
      const __m256 cover = std_max(caa, cba);
      const __m256 norm = _mm256_add_ps(_mm256_mul_ps(wa, caa), _mm256_mul_ps(wb, cba));
      const __m256 k = select(zero, _mm256_div_ps(cover, norm), cmp_gt(norm, zero));
      __m256 r = _mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(wa, car), _mm256_mul_ps(wb, cbr)), k);
      __m256 g = _mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(wa, cag), _mm256_mul_ps(wb, cbg)), k);
      __m256 bl = _mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(wa, cab), _mm256_mul_ps(wb, cbb)), k);
      __m256 al = cover;
      __m256 q = _mm256_add_ps(qa, _mm256_mul_ps(_mm256_sub_ps(qb, qa), wb));
      // Over (different surfaces): a is nearer where weight_b <= 0, or it is not b's alone and qa <= qb.
      const Mask a_near = either(a_only_source, but_not(cmp_le(qa, qb), b_only_source));
      const __m256 nr = select(cbr, car, a_near), ng = select(cbg, cag, a_near);
      const __m256 nb = select(cbb, cab, a_near), na = select(cba, caa, a_near);
      const __m256 fr = select(car, cbr, a_near), fg = select(cag, cbg, a_near);
      const __m256 fb = select(cab, cbb, a_near), fa = select(caa, cba, a_near);
      const __m256 nq = select(qb, qa, a_near), fq = select(qa, qb, a_near);
      const __m256 rest = _mm256_sub_ps(one, na);
      const __m256 under_a = _mm256_mul_ps(fa, rest);
      r = select(r, _mm256_add_ps(nr, _mm256_mul_ps(fr, rest)), other);
      g = select(g, _mm256_add_ps(ng, _mm256_mul_ps(fg, rest)), other);
      bl = select(bl, _mm256_add_ps(nb, _mm256_mul_ps(fb, rest)), other);
      al = select(al, _mm256_add_ps(na, under_a), other);
      q = select(q, select(fq, nq, cmp_ge(na, under_a)), other);
      // b alone.
      r = select(r, cbr, pp.only);
      g = select(g, cbg, pp.only);
      bl = select(bl, cbb, pp.only);
      al = select(al, cba, pp.only);
      q = select(q, qb, pp.only);
      _mm256_storeu_ps(ta.r + o, select(car, r, pp.brings));
      _mm256_storeu_ps(ta.g + o, select(cag, g, pp.brings));
      _mm256_storeu_ps(ta.b + o, select(cab, bl, pp.brings));
      _mm256_storeu_ps(ta.a + o, select(caa, al, pp.brings));
      _mm256_storeu_ps(ta.q + o, select(qa, q, pp.brings));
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

}  // namespace

void area_warp_views_isa(const AreaSource& a, const AreaSource& b, const float* shift_a, const float* shift_b,
                         const float* weight_b, int views, int n, int f, float join_dq, std::vector<float>& lanes,
                         float* const* out_q, Premul* const* out_color) {
  PX_ASSERT(a.front.q && a.front.color && a.front.joins && f >= 1 && views >= 1 && views <= kAreaViews);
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
  for (int v0 = 0; v0 < views; v0 += kLanes) {  // eight views a pass
    const bool two = b.front.q != nullptr;
    warp_views(a, b, shift_a + v0, two ? shift_b + v0 : nullptr, two ? weight_b + v0 : nullptr, std::min(kLanes, views - v0), n,
               f, join_dq, X, ta, tb, t2, out_q + v0, out_color + v0);
  }
}

}  // namespace px::warp_isa::v3

#pragma GCC pop_options
