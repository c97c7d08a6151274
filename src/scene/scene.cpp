#include "scene/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "scene/neighbors.h"

namespace px {

namespace {

// Fill 80% of the ZPP width or height (the wall's, for a tile), whichever binds; a flat or degenerate extent does not
// bind, and a single point keeps its size. A cloud with depth only (a line along the view
// axis) fills 80% of the smaller side with its depth instead: at scale 1 it could reach
// through the near plane.
double fit_scale(const std::array<double, 3>& e, const Display& d) {
  double s = std::numeric_limits<double>::infinity();
  if (e[0] > 0) s = std::min(s, 0.8 * d.wall_width_m() / e[0]);
  if (e[1] > 0) s = std::min(s, 0.8 * d.wall_height_m() / e[1]);
  if (std::isinf(s) && e[2] > 0) s = 0.8 * std::min(d.wall_width_m(), d.wall_height_m()) / e[2];
  return std::isinf(s) ? 1.0 : s;
}

}  // namespace

Placement compute_placement(const PointCloud& cloud, const Display& d, FitMode mode) {
  Placement p;
  if (cloud.size() == 0) return p;
  if (mode == FitMode::None) return p;  // centre 0, scale 1: file coordinates are metres
  const Bounds b = bounds(cloud);
  const auto e = b.extent();
  p.scale = fit_scale({double(e[0]), double(e[1]), double(e[2])}, d);
  for (int k = 0; k < 3; ++k) p.centre[k] = cloud.origin[k] + 0.5 * (double(b.min[k]) + double(b.max[k]));
  return p;
}

Placement compute_placement(const std::array<double, 3>& min, const std::array<double, 3>& max, const Display& d, FitMode mode) {
  Placement p;
  if (mode == FitMode::None) return p;
  p.scale = fit_scale({max[0] - min[0], max[1] - min[1], max[2] - min[2]}, d);
  for (int k = 0; k < 3; ++k) p.centre[k] = 0.5 * (min[k] + max[k]);
  return p;
}

void turn_about_vertical(const PointCloud& in, double deg, PointCloud& out) {
  const float c = float(std::cos(deg * M_PI / 180.0)), s = float(std::sin(deg * M_PI / 180.0));
  if (out.size() != in.size()) out = in;
  for (std::size_t i = 0; i < in.size(); ++i) {
    out.x[i] = c * in.x[i] + s * in.z[i];
    out.z[i] = -s * in.x[i] + c * in.z[i];
  }
}

void apply_placement(PointCloud& cloud, const Placement& p) {
  // display = (origin + offset - centre) * scale, with origin - centre taken in double first:
  // a georeferenced origin cancels before anything is rounded to float.
  std::vector<float>* axes[3] = {&cloud.x, &cloud.y, &cloud.z};
  for (int k = 0; k < 3; ++k) {
    const double shift = cloud.origin[k] - p.centre[k];
    for (float& v : *axes[k]) v = float((double(v) + shift) * p.scale);
  }
  for (float& r : cloud.radius) r = float(r * p.scale);
  cloud.origin = {0, 0, 0};
  cloud.quantization.reset();  // the file's coordinates' (core/point_cloud.h)
}

Placement fit_to_display(PointCloud& cloud, const Display& d, FitMode mode) {
  const Placement p = compute_placement(cloud, d, mode);
  apply_placement(cloud, p);
  return p;
}

void shade_by_shape(PointCloud& cloud, const std::vector<std::array<float, 3>>& normals) {
  // A five-stop ramp (viridis-like), bottom to top, so height reads at a glance.
  static constexpr float kRamp[5][3] = {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  const float l[3] = {-0.35f / 1.0062f, 0.5f / 1.0062f, 0.8f / 1.0062f};  // unit light direction
  const Bounds b = bounds(cloud);
  const float h = b.max[1] > b.min[1] ? b.max[1] - b.min[1] : 1.0f;
  cloud.color.resize(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float t = std::clamp((cloud.y[i] - b.min[1]) / h, 0.0f, 1.0f) * 4.0f;
    const int k = std::min(3, int(t));
    const float f = t - float(k);
    const auto& n = normals[i];
    const float lambert = std::max(0.0f, n[0] * l[0] + n[1] * l[1] + n[2] * l[2]);
    const float shade = 0.2f + 0.8f * lambert;
    std::uint8_t rgb[3];
    for (int ch = 0; ch < 3; ++ch)
      rgb[ch] = std::uint8_t(std::lround(std::clamp(shade * (kRamp[k][ch] + f * (kRamp[k + 1][ch] - kRamp[k][ch])), 0.0f, 255.0f)));
    cloud.color[i] = pack_rgba(rgb[0], rgb[1], rgb[2]);
  }
}

void complete_attributes(PointCloud& cloud) {
  const bool need_radius = cloud.radius.size() != cloud.size();
  const bool need_color = cloud.color.size() != cloud.size();
  if (!need_radius && !need_color) return;
  if (cloud.size() < 2) {
    if (need_radius) cloud.radius.assign(cloud.size(), 0.0f);
    if (need_color) cloud.color.assign(cloud.size(), pack_rgba(200, 200, 200));
    return;
  }
  Neighborhoods nb = estimate_neighborhoods(cloud, kSpacingNeighbors, need_color);
  if (need_radius) {
    cloud.radius.resize(cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) cloud.radius[i] = kRadiusPerSpacing * nb.spacing[i];
  }
  if (need_color) shade_by_shape(cloud, nb.normal);
}

}  // namespace px
