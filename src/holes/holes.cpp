#include "holes/holes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "core/status.h"

namespace px {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// The pixel k of reference ref on the ray of target subpixel (x, y) of a view at slopes
// (sx, sy) at depth q: u_ref = u - (s - s_ref) q k (v likewise, sign flipped because rows
// grow downwards while s_y falls), in the reference's image (its margin included); false
// where the ray leaves it.
bool ray_pixel(const ReferenceView& ref, const HoleFillContext& ctx, double sx, double sy, int x, int y, float q, std::size_t& k) {
  const float xr = float(x) + 0.5f - float(sx - ref.sx) * q * ctx.kx + float(ref.margin.x);
  const float yr = float(y) + 0.5f + float(sy - ref.sy) * q * ctx.ky + float(ref.margin.y);
  if (!(xr >= 0.0f && yr >= 0.0f && xr < float(ref.image.length) && yr < float(ref.image.lines))) return false;
  k = std::size_t(int(yr)) * ref.image.length + std::size_t(int(xr));
  return true;
}

// Colour of target subpixel (x, y) of a view at slopes (sx, sy) if its surface has depth q
// and some reference sees that surface.
bool fetch_from(std::span<const ReferenceView> refs, std::span<const int> order, const HoleFillContext& ctx, double sx,
                double sy, int x, int y, float q, float tol, Rgba8& out) {
  for (int r : order) {
    if (std::size_t(r) >= refs.size()) continue;
    const ReferenceView& ref = refs[std::size_t(r)];
    std::size_t k;
    if (!ray_pixel(ref, ctx, sx, sy, x, y, q, k)) continue;
    if (std::fabs(ref.image.q[k] - q) <= tol) { out = ref.image.color[k]; return true; }
  }
  return false;
}

// Colour of target subpixel (x, y) of a view at slopes (sx, sy) if its surface has depth q
// and a reference sees that surface: u_ref = u - (s - s_ref) q k (v likewise, sign
// flipped because rows grow downwards while s_y falls).
bool fetch(const HoleFillContext& ctx, std::span<const int> order, double sx, double sy, int x, int y, float q, float tol,
           Rgba8& out, bool use_previous = false) {
  return fetch_from(ctx.refs, order, ctx, sx, sy, x, y, q, tol, out) ||
         (use_previous && fetch_from(ctx.prev_refs, order, ctx, sx, sy, x, y, q, tol, out));
}

// Whether a reference sees past depth q along the ray of target subpixel (x, y): the first
// reference (nearest first) whose pixel on that ray lies in its frame and holds something
// farther than q + tol. Then no surface at q lies on the ray (a gap between two parts of a
// surface, not a crack in it): seen_q and seen_c get what that reference shows there.
bool sees_beyond(const HoleFillContext& ctx, std::span<const int> order, double sx, double sy, int x, int y, float q,
                 float tol, float& seen_q, Rgba8& seen_c) {
  for (int r : order) {
    if (std::size_t(r) >= ctx.refs.size()) continue;
    const ReferenceView& ref = ctx.refs[std::size_t(r)];
    std::size_t k;
    if (!ray_pixel(ref, ctx, sx, sy, x, y, q, k)) continue;
    if (ref.image.q[k] > q + tol) {
      seen_q = ref.image.q[k];
      seen_c = ref.image.color[k];
      return true;
    }
  }
  return false;
}

// The previous frame's depth at view pixel (px, py): itself, or the mean of its non-hole
// neighbours where it was a hole; NaN when neither is usable.
float previous_depth(std::span<const float> prev, int w, int h, int px_x, int px_y) {
  const float p = prev[std::size_t(px_y) * w + px_x];
  if (!std::isnan(p)) return p;
  double sum = 0;
  int n = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const int x = px_x + dx, y = px_y + dy;
      if ((dx == 0 && dy == 0) || x < 0 || y < 0 || x >= w || y >= h) continue;
      const float v = prev[std::size_t(y) * w + x];
      if (std::isfinite(v)) { sum += v; ++n; }
    }
  return n ? float(sum / n) : std::numeric_limits<float>::quiet_NaN();
}

}  // namespace

std::size_t nearest_references(std::span<const ReferenceView> refs, double sx, double sy, std::array<int, 4>& order) {
  order = {0, 1, 2, 3};
  const std::size_t n = std::min<std::size_t>(4, refs.size());
  std::sort(order.begin(), order.begin() + std::ptrdiff_t(n), [&](int a, int b) {
    const auto dist = [&](int r) { return std::hypot(refs[std::size_t(r)].sx - sx, refs[std::size_t(r)].sy - sy); };
    return dist(a) < dist(b);
  });
  return n;
}

HoleStats fill_holes(LineImage& t, double sx, double sy, int S, std::span<const float> prev, int view_w, int view_h,
                     const HoleFillContext& ctx, HoleScratch& scratch) {
  std::vector<std::uint8_t>& hole_mask = scratch.mask;
  const int W = t.lines, H = t.length;  // column-major: line = column x, sample = row y
  hole_mask.resize(t.q.size());
  // References nearest to this view first (the previous frame's references sit at the same
  // slopes, so one order serves both).
  std::array<int, 4> order_buf;
  const std::span<int> order(order_buf.data(), nearest_references(ctx.refs, sx, sy, order_buf));
  auto at = [&](int x, int y) { return std::size_t(x) * H + std::size_t(y); };
  // (raw pointers: through the vectors every byte stored would reload their bounds)
  std::uint8_t* const mask = hole_mask.data();
  const float* const tq = t.q.data();
  const std::size_t size = t.q.size();
  unsigned n_holes = 0;
  for (std::size_t k = 0; k < size; ++k) {
    const std::uint8_t h = !(tq[k] < kInf);
    mask[k] = h;
    n_holes += h;
  }
  if (n_holes == 0) return {};

  // The farthest surface bounding each hole along its column (contiguous: the target is
  // column-major), so that gaps the vertical pass opened are judged by what lies above and
  // below them, not only beside them.
  std::vector<float>& vq = scratch.vertical_q;
  std::vector<Rgba8>& vc = scratch.vertical_c;
  std::vector<std::uint8_t>& venc = scratch.vertical_one_surface;
  // Only hole entries are written and read: no clearing.
  vq.resize(t.q.size());
  vc.resize(t.q.size());
  venc.resize(t.q.size());
  // Two bounds on one surface: the gap is a crack or a hole in that surface, not a view
  // between two surfaces.
  const float same = 4 * ctx.depth_tol;
  auto one_surface = [&](float a, float b) { return a > -kInf && b > -kInf && a < ctx.q_background && b < ctx.q_background && std::fabs(a - b) <= same; };
  // Rows with a hole, so that the row pass (strided in this layout) visits only those.
  std::vector<std::uint8_t>& row_has_hole = scratch.row_has_hole;
  row_has_hole.assign(std::size_t(H), 0);
  std::uint8_t* const rows_with_holes = row_has_hole.data();
  for (int x = 0; x < W; ++x) {
    const std::uint8_t* const column = mask + at(x, 0);
    for (int y = 0; y < H;) {
      if (!column[y]) { ++y; continue; }
      const int y0 = y;
      while (y < H && column[y]) rows_with_holes[y++] = 1;
      const float qu = y0 > 0 ? t.q[at(x, y0 - 1)] : -kInf, qd = y < H ? t.q[at(x, y)] : -kInf;
      const bool up_far = qu >= qd;
      const float qf = up_far ? qu : qd;
      const Rgba8 cf = up_far ? (y0 > 0 ? t.color[at(x, y0 - 1)] : ctx.background) : (y < H ? t.color[at(x, y)] : ctx.background);
      const bool enc = one_surface(qu, qd);
      for (int yy = y0; yy < y; ++yy) { vq[at(x, yy)] = qf; vc[at(x, yy)] = cf; venc[at(x, yy)] = enc; }
    }
  }

  HoleStats st;
  for (int y = 0; y < H; ++y) {
    if (!row_has_hole[std::size_t(y)]) continue;
    for (int x = 0; x < W;) {
      if (!hole_mask[at(x, y)]) { ++x; continue; }
      const int x0 = x;
      while (x < W && hole_mask[at(x, y)]) ++x;
      const int x1 = x;
      // The surfaces bounding the gap along the row (the image edge, -inf, bounds nothing).
      const float ql = x0 > 0 ? t.q[at(x0 - 1, y)] : -kInf, qr = x1 < W ? t.q[at(x1, y)] : -kInf;
      const bool left_far = ql >= qr;
      const float q_row = left_far ? ql : qr;
      const Rgba8 c_row = left_far ? (x0 > 0 ? t.color[at(x0 - 1, y)] : ctx.background)
                                   : (x1 < W ? t.color[at(x1, y)] : ctx.background);
      for (int xx = x0; xx < x1; ++xx) {
        const std::size_t k = at(xx, y);
        ++st.holes;
        if (!prev.empty()) {
          const float p = previous_depth(prev, view_w, view_h, xx / S, y / S);
          if (p == kInf) { t.q[k] = ctx.q_background; t.color[k] = ctx.background; ++st.background; continue; }
          Rgba8 c;
          if (std::isfinite(p) && fetch(ctx, order, sx, sy, xx, y, p, ctx.depth_tol, c, true)) {
            t.q[k] = p; t.color[k] = c; ++st.from_previous; continue;
          }
        }
        // The farthest of the four bounding surfaces (row and column); at or behind the
        // background plane, or nothing but image edges: background.
        const bool vertical_far = vq[k] > q_row;
        const float q_side = vertical_far ? vq[k] : q_row;
        const Rgba8 c_side = vertical_far ? vc[k] : c_row;
        const bool enclosed = vertical_far ? venc[k] != 0 : one_surface(ql, qr);
        if (!(q_side < ctx.q_background) || q_side == -kInf) { t.q[k] = ctx.q_background; t.color[k] = ctx.background; ++st.background; continue; }
        // The bounding surface's depth is a guess for this pixel: a looser tolerance. If no
        // reference sees that surface along this ray, copy its colour only when the gap lies
        // inside that one surface (bounded by it on both sides, and no reference sees the
        // background plane along the ray); a gap between two surfaces is background.
        Rgba8 c;
        if (fetch(ctx, order, sx, sy, xx, y, q_side, 4 * ctx.depth_tol, c)) {
          ++st.from_side;
        } else if (!enclosed || fetch(ctx, order, sx, sy, xx, y, ctx.q_background, 0.0f, c)) {
          t.q[k] = ctx.q_background; t.color[k] = ctx.background; ++st.background; continue;
        } else if (float q_far; sees_beyond(ctx, order, sx, sy, xx, y, q_side, 4 * ctx.depth_tol, q_far, c)) {
          // A reference sees past the surface along the ray: a gap between two parts of it
          // (the dragon's coils), which shows what lies behind, not a crack.
          if (!(q_far < ctx.q_background)) { t.q[k] = ctx.q_background; t.color[k] = ctx.background; ++st.background; continue; }
          fetch(ctx, order, sx, sy, xx, y, q_far, 4 * ctx.depth_tol, c);  // (else what that reference showed)
          t.q[k] = q_far;
          t.color[k] = c;
          ++st.from_side;
          continue;
        } else {
          c = c_side;
          ++st.copied;
        }
        t.q[k] = q_side;
        t.color[k] = c;
      }
    }
  }
  return st;
}

}  // namespace px
