#include "stream/chunk_cull.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "display/view_reach.h"

namespace px {

namespace {

// The guard band a warping method's references carry (display/view_reach.h grid_parallax_px,
// render/warp_plan.h's rule), here at the largest parallax depth of the frame's bounds
// (placed), which hold every point a renderer can be given of it.
std::pair<float, float> guard_band(const Display& d, double z_min, double z_max) {
  const auto depth = [&](double z) {
    if (d.infinite_distance()) return -z;
    const double D = d.viewing_distance_m;
    z = std::min(z, D - kNearPlaneM);
    return -z * D / (D - z);
  };
  const std::array<int, 2> m = grid_parallax_px(d, std::max(std::fabs(depth(z_min)), std::fabs(depth(z_max))));
  return {float(m[0]), float(m[1])};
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
