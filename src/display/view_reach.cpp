#include "display/view_reach.h"

#include <algorithm>
#include <cmath>

namespace px {

BoxReach box_reach(const Display& d, int supersample, const std::array<std::array<double, 3>, 8>& corners) {
  const double S = supersample;
  const double kx = d.lenses_x() * S / d.zpp_width_m(), ky = d.lenses_y() * S / d.zpp_height_m();
  const double cx = 0.5 * d.lenses_x() * S - d.tile_x_m() * kx, cy = 0.5 * d.lenses_y() * S + d.tile_y_m() * ky;  // (splat.cpp's)
  const bool parallel = d.infinite_distance();
  const double D = d.viewing_distance_m;
  BoxReach r{};
  r.u0_min = r.v0_min = r.du_min = r.dv_min = r.q_min = INFINITY;
  r.u0_max = r.v0_max = r.du_max = r.dv_max = r.q_max = -INFINITY;
  r.m_max = 0.0f;
  int in_front = 0;
  for (const std::array<double, 3>& p : corners) {
    const double X = p[0], Y = p[1];
    double Z = p[2];
    double m = 1.0;
    if (!parallel) {
      if (D - Z > kNearPlaneM) ++in_front;
      Z = std::min(Z, D - kNearPlaneM);
      m = D / (D - Z);
    }
    const double q = -Z * m;
    const float u0 = float(cx + X * m * kx), v0 = float(cy - Y * m * ky);
    const float du = float(q * kx), dv = float(-q * ky);
    r.u0_min = std::min(r.u0_min, u0); r.u0_max = std::max(r.u0_max, u0);
    r.v0_min = std::min(r.v0_min, v0); r.v0_max = std::max(r.v0_max, v0);
    r.du_min = std::min(r.du_min, du); r.du_max = std::max(r.du_max, du);
    r.dv_min = std::min(r.dv_min, dv); r.dv_max = std::max(r.dv_max, dv);
    r.m_max = std::max(r.m_max, float(m));
    r.q_min = std::min(r.q_min, float(q)); r.q_max = std::max(r.q_max, float(q));
  }
  r.behind = !parallel && in_front == 0;
  return r;
}

namespace {

struct Span {
  float lo, hi;
};
// The footprint's extent along one axis at slope s, widened by rad.
Span footprint(float o_min, float o_max, float d_min, float d_max, float s, float rad) {
  return {o_min + std::min(s * d_min, s * d_max) - rad, o_max + std::max(s * d_min, s * d_max) + rad};
}

}  // namespace

bool reaches_view(const BoxReach& r, const Display& d, int supersample, float sx, float sy, float rad, float mx, float my) {
  if (r.behind) return false;
  const float W = float(d.lenses_x() * supersample), H = float(d.lenses_y() * supersample);
  const Span u = footprint(r.u0_min, r.u0_max, r.du_min, r.du_max, sx, rad);
  const Span v = footprint(r.v0_min, r.v0_max, r.dv_min, r.dv_max, sy, rad);
  return u.hi >= -mx && v.hi >= -my && u.lo < W + mx && v.lo < H + my;
}

bool reaches_any_view(const BoxReach& r, const Display& d, int supersample, float rad, float mx, float my) {
  if (r.behind) return false;
  const float W = float(d.lenses_x() * supersample), H = float(d.lenses_y() * supersample);
  // lo(s) is concave and hi(s) convex in s (a min and a max of lines): their extremes over
  // the slopes' range are at its ends.
  const auto any = [&](float o_min, float o_max, float d_min, float d_max, float s0, float s1, float size, float margin) {
    const Span a = footprint(o_min, o_max, d_min, d_max, s0, rad), b = footprint(o_min, o_max, d_min, d_max, s1, rad);
    return std::max(a.hi, b.hi) >= -margin && std::min(a.lo, b.lo) < size + margin;
  };
  return any(r.u0_min, r.u0_max, r.du_min, r.du_max, float(d.slope_x(0)), float(d.slope_x(d.views_x() - 1)), W, mx) &&
         any(r.v0_min, r.v0_max, r.dv_min, r.dv_max, float(d.slope_y(0)), float(d.slope_y(d.views_y() - 1)), H, my);
}

std::array<int, 2> grid_parallax_px(const Display& d, double q) {
  const auto margin = [&](double baseline, double px_per_m, int view) {
    const double shift = std::fabs(q) * baseline * px_per_m;
    return std::isfinite(shift) ? int(std::min(std::ceil(shift), double(view / 4))) : view / 4;
  };
  return {margin(std::fabs(d.slope_x(d.views_x() - 1) - d.slope_x(0)), d.lenses_x() / d.zpp_width_m(), d.lenses_x()),
          margin(std::fabs(d.slope_y(d.views_y() - 1) - d.slope_y(0)), d.lenses_y() / d.zpp_height_m(), d.lenses_y())};
}

}  // namespace px
