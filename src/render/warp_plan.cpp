#include "render/warp_plan.h"

#include <algorithm>
#include <cmath>

#include "display/view_reach.h"

namespace px {
namespace {

// Neighbouring samples belong to one surface when their depths differ by at most this
// many pixel footprints (a surface inclined up to ~72 degrees to the panel); the same
// bound decides when two references see the same surface.
constexpr float kSurfaceSlope = 3.0f;

}  // namespace

bool uses_area_warp(const RenderSettings& s) {
  return warps(s.method) && s.quality == WarpQuality::Fast && s.supersample > 1 && s.method != Method::MdibrPaper;
}

WarpGeometry warp_geometry(const ViewPoints& points, const Display& d, int S) {
  WarpGeometry g;
  g.W = d.lenses_x() * S;
  g.H = d.lenses_y() * S;
  g.kx = float(g.W / d.zpp_width_m());
  g.ky = float(g.H / d.zpp_height_m());
  // A subpixel's footprint on the ZPP, metres: the unit of the surface-joining bound.
  g.join = kSurfaceSlope * float(std::max(d.zpp_width_m() / g.W, d.zpp_height_m() / g.H));
  const auto [qmin, qmax] = points.depth_range();
  g.q_background = qmax + std::max(0.1f * (qmax - qmin), 4.0f * g.join);
  return g;
}

Margin reference_margin(const ViewPoints& points, const Display& d) {
  const auto [qmin, qmax] = points.depth_range();
  // The farthest any point moves across the grid, view pixels (each axis), capped.
  const std::array<int, 2> m = grid_parallax_px(d, std::max(std::fabs(double(qmin)), std::fabs(double(qmax))));
  return {m[0], m[1]};
}

PassSources pass_sources(double s, double s_a, bool has_b, double s_b, float k, bool vertical) {
  // v moves by -(s_y - s_y,src) q k_y: the negation is exact, so float(-(x k)) = -float(x k).
  const float sign = vertical ? -1.0f : 1.0f;
  PassSources p;
  p.shift_a = sign * float((s - s_a) * k);
  if (has_b) {
    p.shift_b = sign * float((s - s_b) * k);
    p.weight_b = s_b != s_a ? float((s - s_a) / (s_b - s_a)) : 0.0f;
  }
  return p;
}

WarpPlan plan_warp(const ViewPoints& points, const Display& d, const RenderSettings& s) {
  PX_ASSERT(warps(s.method));
  PX_ASSERT(points.supersample() == s.supersample);
  WarpPlan p;
  p.method = s.method;
  p.area = uses_area_warp(s);
  p.single = s.method == Method::Dibr;
  p.paper = s.method == Method::MdibrPaper;
  p.fill_holes = s.method != Method::MdibrNoHoles;
  p.R = s.supersample;
  p.S = p.area ? 1 : p.R;
  p.g = warp_geometry(points, d, p.S);
  p.join_fine = p.g.join / float(p.R);
  // dibr's one reference is the centre view: it needs no band.
  p.guard = s.guard_band && !p.single ? reference_margin(points, d) : Margin{};
  p.margin = {p.guard.x * p.S, p.guard.y * p.S};
  p.splat_margin = {p.guard.x * p.R, p.guard.y * p.R};
  const int Lx = d.lenses_x(), Ly = d.lenses_y();
  p.splat_w = (Lx + 2 * p.guard.x) * p.R;
  p.splat_h = (Ly + 2 * p.guard.y) * p.R;
  p.ref_w = p.g.W + 2 * p.margin.x;
  p.ref_h = p.g.H + 2 * p.margin.y;
  p.row_w = Lx * p.R;
  p.kx_rows = p.area ? p.g.kx * float(p.R) : p.g.kx;
  p.n_refs = reference_count(s.method);
  for (std::size_t i = 0; i < p.n_refs; ++i) {
    const ViewId corner = d.corner(kCorners[i]);
    p.refs[i] = p.single ? WarpReference{} : WarpReference{d.slope_x(corner.a), d.slope_y(corner.b)};
  }
  p.sy_top = p.single ? 0.0 : d.slope_y(d.corner(Corner::TopLeft).b);
  p.sy_bottom = p.single ? 0.0 : d.slope_y(d.corner(Corner::BottomLeft).b);
  return p;
}

PassSources WarpPlan::horizontal(double sx, bool top) const {
  if (single) return pass_sources(sx, refs[0].sx, false, 0.0, kx_rows, false);
  const WarpReference& a = refs[index_of(top ? Corner::TopLeft : Corner::BottomLeft)];
  const WarpReference& b = refs[index_of(top ? Corner::TopRight : Corner::BottomRight)];
  return pass_sources(sx, a.sx, true, b.sx, kx_rows, false);
}

PassSources WarpPlan::vertical(double sy) const { return pass_sources(sy, sy_top, !single, sy_bottom, g.ky, true); }

void ViewColumns::assign(std::span<const ViewId> views, int nx) {
  for (auto& c : columns) c.second.clear();
  slot.assign(std::size_t(nx), -1);
  std::size_t used = 0;
  for (ViewId v : views) slot[std::size_t(v.a)] = 0;
  for (int a = 0; a < nx; ++a) {
    if (slot[std::size_t(a)] < 0) continue;
    if (used == columns.size()) columns.emplace_back();
    columns[used].first = a;
    slot[std::size_t(a)] = int(used++);
  }
  columns.resize(used);
  for (ViewId v : views) columns[std::size_t(slot[std::size_t(v.a)])].second.push_back(v.b);
}

}  // namespace px
