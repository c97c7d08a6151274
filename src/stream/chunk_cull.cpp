#include "stream/chunk_cull.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "display/view_reach.h"

namespace px {

namespace {

// The guard band a warping method's references carry (render/warp_plan.h reference_margin,
// the same rule): as far as a point at the frame's largest parallax depth moves across the
// grid, at most a quarter of the view, in view pixels; here from the frame's bounds (placed),
// which hold every point a renderer can be given of it.
std::pair<float, float> guard_band(const Display& d, double z_min, double z_max) {
  const auto depth = [&](double z) {
    if (d.infinite_distance()) return -z;
    const double D = d.viewing_distance_m;
    z = std::min(z, D - kNearPlaneM);
    return -z * D / (D - z);
  };
  const double q = std::max(std::fabs(depth(z_min)), std::fabs(depth(z_max)));
  const auto margin = [&](double baseline, double px_per_m, int view) {
    const double shift = q * baseline * px_per_m;
    return float(std::isfinite(shift) ? std::min(std::ceil(shift), double(view / 4)) : double(view / 4));
  };
  return {margin(std::fabs(d.slope_x(d.views_x() - 1) - d.slope_x(0)), d.lenses_x() / d.zpp_width_m(), d.lenses_x()),
          margin(std::fabs(d.slope_y(d.views_y() - 1) - d.slope_y(0)), d.lenses_y() / d.zpp_height_m(), d.lenses_y())};
}

}  // namespace

bool ChunkCuller::keep(const FrameHeader& h) const {
  if (!h.has_chunk_bounds()) return true;
  const Display& d = display_;
  const Placement& p = placement_;
  // Placed as apply_placement places points: (origin + offset - centre) x scale.
  std::array<std::array<double, 3>, 8> corners;
  for (int c = 0; c < 8; ++c)
    for (std::size_t a = 0; a < 3; ++a) {
      const float v = (c >> a) & 1 ? h.chunk_bounds.max[a] : h.chunk_bounds.min[a];
      corners[std::size_t(c)][a] = (double(v) + (h.origin[a] - p.centre[a])) * p.scale;
    }
  const BoxReach r = box_reach(d, 1, corners);  // view pixels
  const double kx = d.lenses_x() / d.zpp_width_m(), ky = d.lenses_y() / d.zpp_height_m();
  const float rad = float(double(h.chunk_reach) * p.scale * double(r.m_max) * std::max(kx, ky)) + 1.0f;
  const double z0 = (double(h.bounds.min[2]) + (h.origin[2] - p.centre[2])) * p.scale;
  const double z1 = (double(h.bounds.max[2]) + (h.origin[2] - p.centre[2])) * p.scale;
  const auto [mx, my] = guard_band_ ? guard_band(d, z0, z1) : std::pair{0.0f, 0.0f};
  return reaches_any_view(r, d, 1, rad, mx + 1.0f, my + 1.0f);
}

}  // namespace px
