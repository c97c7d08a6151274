#include "warp/area_warp.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/status.h"
#include "warp/warp.h"
#include "warp/warp_internal.h"

namespace px {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
// Coverage below this is rounding (a pixel edge grazing a surface): nothing, everywhere, so
// that it defines no depth and hides nothing.
constexpr float kSliver = 1e-3f;

// One surface's share of one target pixel: its premultiplied colour summed over the
// intervals it covers there, the extent [lo, hi) of those intervals (pixel coordinates,
// 0-1) and its coverage-weighted depth.
struct Piece {
  int j = -1;
  Premul c;
  float lo = 0, hi = 0, qw = 0;
};

// Lays piece p over pixel p.j: the part of what is there that p's extent overlaps is hidden
// (what is there is taken as spread evenly over its own extent).
inline void lay_over(const Piece& p, float* tq, Premul* tc, float* lo, float* hi) {
  if (!(p.c.a > kSliver)) return;
  const int j = p.j;
  const float q = p.qw / p.c.a;
  if (!(hi[j] > lo[j])) {
    tc[j] = p.c;
    tq[j] = q;
    lo[j] = p.lo;
    hi[j] = p.hi;
    return;
  }
  // p covers its extent only partly where its samples do (an edge pixel's layer): it hides
  // that share of what lies under it.
  const float overlap = std::max(0.0f, std::min(p.hi, hi[j]) - std::max(p.lo, lo[j]));
  const float density = std::min(1.0f, p.c.a / std::max(p.hi - p.lo, 1e-6f));
  const float keep = 1.0f - overlap / (hi[j] - lo[j]) * density;
  Premul& c = tc[j];
  const float kept_a = c.a * keep;
  c = {c.r * keep + p.c.r, c.g * keep + p.c.g, c.b * keep + p.c.b, kept_a + p.c.a};
  // The depth of the surface that covers more; of the nearer where they cover about as much
  // (a pixel split in halves: which is "more" would be rounding).
  constexpr float kTie = 1e-3f;
  if (p.c.a > kept_a + kTie || (p.c.a >= kept_a - kTie && q < tq[j])) tq[j] = q;
  lo[j] = std::min(lo[j], p.lo);
  hi[j] = std::max(hi[j], p.hi);
}

// Warps one line into (tq, tc), which start empty: every sample's interval added to the
// pixels it overlaps, one piece per surface and pixel, laid over what is there.
void area_warp_line(const AreaLine& s, float shift, int n, int f, AreaScratch& scratch, float* tq, Premul* tc) {
  const int length = s.length > 0 ? s.length : n * f;
  const int first = s.first, end = s.end < 0 ? length : s.end;  // its finite samples lie in [first, end)
  if (first >= end) return;
  scratch.lo.assign(std::size_t(n), 0.0f);
  scratch.hi.assign(std::size_t(n), 0.0f);
  scratch.x.resize(std::size_t(length));
  scratch.l.resize(scratch.x.size());
  scratch.r.resize(scratch.x.size());
  float* const X = scratch.x.data();
  float* const Lb = scratch.l.data();
  float* const Rb = scratch.r.data();
  float* const lo = scratch.lo.data();
  float* const hi = scratch.hi.data();
  const float inv_f = 1.0f / float(f), half = 0.5f * inv_f, fn = float(n);
  const float* const q = s.q;
  const std::uint8_t* const joins = s.joins;
  // Warped positions (clamped: a far surface's shift can exceed any range; off the line is
  // all the rest needs to know), then each sample's interval: to the midpoints with the
  // samples it is joined to, else half a sample each side; clipped to the line (loops that
  // vectorize).
  for (int i = first; i < end; ++i) {
    const float qi = std::fabs(q[i]) < kInf ? q[i] : 0.0f;  // non-finite samples are skipped below
    X[i] = std::clamp(((float(i) + 0.5f) * inv_f - s.origin) + shift * qi, -2.0f, fn + 2.0f);
  }
  for (int i = first; i < end; ++i) {
    const float x = X[i];
    const float left = joins[i] ? 0.5f * (X[std::max(i - 1, first)] + x) : x - half;
    const float right = joins[i + 1] ? 0.5f * (x + X[std::min(i + 1, end - 1)]) : x + half;
    Lb[i] = std::max(0.0f, left);
    Rb[i] = std::min(fn, right);
  }
  const bool forward = shift >= 0.0f;
  const int step = forward ? 1 : -1;
  Piece p;
  for (int i = forward ? first : end - 1; i >= first && i < end; i += step) {
    if (p.j >= 0 && !joins[forward ? i : i + 1]) {  // a new surface: lay the last one's piece
      lay_over(p, tq, tc, lo, hi);
      p.j = -1;
    }
    const float qi = q[i];
    if (!(std::fabs(qi) < kInf)) continue;
    const float L = Lb[i], R = Rb[i];
    if (!(R > L)) continue;  // folded over (hidden by its own surface) or off the line
    const Premul c = unpack(s.color[i]);
    const int j0 = int(L), j1 = std::min(n - 1, int(std::ceil(R)) - 1);  // (one pixel, mostly)
    for (int k = 0; k <= j1 - j0; ++k) {
      const int j = forward ? j0 + k : j1 - k;  // pixels in the order of the traversal
      const float l = std::max(L, float(j)) - float(j), h = std::min(R, float(j + 1)) - float(j);
      const float o = h - l;
      if (!(o > 0.0f)) continue;
      if (j != p.j) {
        if (p.j >= 0) lay_over(p, tq, tc, lo, hi);
        p = Piece{j, {}, l, h, 0.0f};
      }
      p.c = {p.c.r + c.r * o, p.c.g + c.g * o, p.c.b + c.b * o, p.c.a + c.a * o};
      p.qw += qi * c.a * o;
      p.lo = std::min(p.lo, l);
      p.hi = std::max(p.hi, h);
    }
  }
  if (p.j >= 0) lay_over(p, tq, tc, lo, hi);
}

inline Premul scaled(const Premul& c, float k) { return {c.r * k, c.g * k, c.b * k, c.a * k}; }

// (cn, qn) laid over (cf, qf): the result and its depth (the one covering more).
inline void over(Premul cn, float qn, Premul cf, float qf, Premul& out, float& out_q) {
  const Premul under = scaled(cf, 1.0f - cn.a);
  out = {cn.r + under.r, cn.g + under.g, cn.b + under.b, cn.a + under.a};
  out_q = cn.a >= under.a ? qn : qf;
}

// One source, both its layers, into (tq, tc). The layers of a pixel lie side by side
// across the line (an edge along it), so what both bring to a target pixel adds up, the
// front's first where that would exceed full coverage.
void area_warp_source(const AreaSource& s, int n, int f, AreaScratch& scratch, float* tq, Premul* tc) {
  area_warp_line(s.front, s.shift, n, f, scratch, tq, tc);
  if (!s.back.q || (s.back.end >= 0 && s.back.first >= s.back.end)) return;  // (most lines have no edge pixel)
  scratch.q2.assign(std::size_t(n), kInf);
  scratch.c2.assign(std::size_t(n), Premul{});
  area_warp_line(s.back, s.shift, n, f, scratch, scratch.q2.data(), scratch.c2.data());
  for (int j = 0; j < n; ++j) {
    const Premul cb = scratch.c2[j];
    if (!(cb.a > kSliver)) continue;
    const Premul cf = tc[j];
    if (!(cf.a > kSliver)) { tc[j] = cb; tq[j] = scratch.q2[j]; continue; }
    const float k = std::min(1.0f, (1.0f - cf.a) / cb.a);
    const Premul add = scaled(cb, k);
    tc[j] = {cf.r + add.r, cf.g + add.g, cf.b + add.b, cf.a + add.a};
    if (add.a > cf.a) tq[j] = scratch.q2[j];
  }
}

}  // namespace

AreaLine CoverageImage::line(int l) const {
  return {q_line(l), c_line(l), joins.data() + std::size_t(l) * (std::size_t(length) + 1), finite[std::size_t(l) * 2],
          finite[std::size_t(l) * 2 + 1], length};
}

void prepare_lines(CoverageImage& img, float join_dq) {
  const std::size_t stride = std::size_t(img.length) + 1;
  img.joins.resize(std::size_t(img.lines) * stride);
  img.finite.resize(std::size_t(img.lines) * 2);
  for (int l = 0; l < img.lines; ++l) {
    const float* q = img.q_line(l);
    mark_joins(q, img.length, join_dq, img.joins.data() + std::size_t(l) * stride);
    int first = 0, end = img.length;
    while (first < end && !(std::fabs(q[first]) < kInf)) ++first;
    while (end > first && !(std::fabs(q[end - 1]) < kInf)) --end;
    img.finite[std::size_t(l) * 2] = first;
    img.finite[std::size_t(l) * 2 + 1] = end;
  }
}

void transpose(const CoverageImage& src, CoverageImage& dst) {
  dst.resize(src.length, src.lines);
  for (int l = 0; l < src.lines; ++l)
    for (int k = 0; k < src.length; ++k) {
      const std::size_t from = std::size_t(l) * src.length + k, to = std::size_t(k) * dst.length + l;
      dst.q[to] = src.q[from];
      dst.color[to] = src.color[from];
    }
}

void area_warp_lines(const AreaSource& a, const AreaSource& b, float weight_b, int n, int f, float join_dq,
                     AreaScratch& scratch, float* out_q, Premul* out_color) {
  PX_ASSERT(a.front.q && a.front.color && a.front.joins && f >= 1);
  std::fill(out_q, out_q + n, kInf);
  std::fill(out_color, out_color + n, Premul{});
  area_warp_source(a, n, f, scratch, out_q, out_color);
  if (!b.front.q) return;
  scratch.qb.assign(std::size_t(n), kInf);
  scratch.cb.assign(std::size_t(n), Premul{});
  area_warp_source(b, n, f, scratch, scratch.qb.data(), scratch.cb.data());
  // One surface seen by both: the colours blend towards the nearer source (weights by
  // coverage), covering what either covers. Otherwise the nearer is laid over the farther.
  const float wa = 1.0f - weight_b, wb = weight_b;
  for (int j = 0; j < n; ++j) {
    const Premul ca = out_color[j], cb = scratch.cb[j];
    const float qa = out_q[j], qb = scratch.qb[j];
    if (!(cb.a > kSliver)) continue;
    if (!(ca.a > kSliver)) { out_color[j] = cb; out_q[j] = qb; continue; }
    if (std::fabs(qa - qb) <= join_dq) {
      const float ka = wa, kb = wb;  // premultiplied: weights by coverage as well
      const float cover = std::max(ca.a, cb.a);
      const float norm = ka * ca.a + kb * cb.a;
      const float k = norm > 0.0f ? cover / norm : 0.0f;
      out_color[j] = {(ka * ca.r + kb * cb.r) * k, (ka * ca.g + kb * cb.g) * k, (ka * ca.b + kb * cb.b) * k, cover};
      out_q[j] = qa + (qb - qa) * weight_b;
      continue;
    }
    // (a target at a source is that source wherever it has a sample)
    const bool a_near = weight_b <= 0.0f ? true : weight_b >= 1.0f ? false : qa <= qb;
    if (a_near) over(ca, qa, cb, qb, out_color[j], out_q[j]);
    else over(cb, qb, ca, qa, out_color[j], out_q[j]);
  }
}

namespace warp_isa::base {

void area_warp_views_isa(const AreaSource& a, const AreaSource& b, const float* shift_a, const float* shift_b,
                         const float* weight_b, int views, int n, int f, float join_dq, AreaScratch& scratch,
                         float* const* out_q, Premul* const* out_color) {
  for (int v = 0; v < views; ++v) {  // the plain fallback: one view after another
    AreaSource sa = a, sb = b;
    sa.shift = shift_a[v];
    if (b.front.q) sb.shift = shift_b[v];
    area_warp_lines(sa, sb, b.front.q ? weight_b[v] : 0.0f, n, f, join_dq, scratch, out_q[v], out_color[v]);
  }
}

}  // namespace warp_isa::base

void area_warp_views(const AreaSource& a, const AreaSource& b, const float* shift_a, const float* shift_b, const float* weight_b,
                     int views, int n, int f, float join_dq, AreaViewsScratch& scratch, float* const* out_q,
                     Premul* const* out_color) {
  PX_ASSERT(views >= 1 && views <= kAreaViews);
#if PX_WARP_HAVE_V4
  if (warp_isa::have_v4())
    return warp_isa::v4::area_warp_views_isa(a, b, shift_a, shift_b, weight_b, views, n, f, join_dq, scratch.lanes, out_q, out_color);
#endif
#if PX_WARP_HAVE_V3
  if (warp_isa::have_v3())
    return warp_isa::v3::area_warp_views_isa(a, b, shift_a, shift_b, weight_b, views, n, f, join_dq, scratch.lanes, out_q, out_color);
#endif
  warp_isa::base::area_warp_views_isa(a, b, shift_a, shift_b, weight_b, views, n, f, join_dq, scratch.scalar, out_q, out_color);
}

void split_layers(const float* q, const Premul* color, int n_pixels, int f, float join_dq, float* front_q,
                  PackedPremul* front_c, float* back_q, PackedPremul* back_c) {
  const float inv_f = 1.0f / float(f);
  for (int j = 0; j < n_pixels; ++j) {
    const float* gq = q + std::size_t(j) * f;
    const Premul* gc = color + std::size_t(j) * f;
    float qmin = kInf;
    for (int k = 0; k < f; ++k)
      if (gc[k].a > kSliver) qmin = std::min(qmin, gq[k]);
    Premul fc, bc;
    float fqw = 0, bqw = 0;
    for (int k = 0; k < f; ++k) {
      const Premul c = gc[k];
      if (!(c.a > kSliver)) continue;
      const bool front = gq[k] <= qmin + join_dq;
      Premul& t = front ? fc : bc;
      t = {t.r + c.r, t.g + c.g, t.b + c.b, t.a + c.a};
      (front ? fqw : bqw) += gq[k] * c.a;
    }
    // (a layer that rounds to no coverage is none)
    const PackedPremul fp = pack(scaled(fc, inv_f)), bp = pack(scaled(bc, inv_f));
    front_c[j] = fp >> 24 ? fp : 0;
    front_q[j] = fp >> 24 ? fqw / fc.a : kInf;
    back_c[j] = bp >> 24 ? bp : 0;
    back_q[j] = bp >> 24 ? bqw / bc.a : kInf;
  }
}

}  // namespace px
