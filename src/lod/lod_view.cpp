#include "lod/lod_view.h"

#include <algorithm>
#include <cmath>

namespace px {

struct LodViewPoints::ChunkReach {
  float u0_min, u0_max, du_min, du_max;  // u(s) = u0 + s du over the chunk's corners
  float v0_min, v0_max, dv_min, dv_max;
  float m_max;                           // largest magnification (nearest corner)
  bool behind;                           // wholly behind the near plane
};

struct LodViewPoints::Prepared {
  std::once_flag once;
  SplatPoints pts;
};

LodViewPoints::LodViewPoints(const Lod& lod, const Display& d, int supersample, const LodSelection& settings,
                             const PointPose& pose)
    : lod_(lod), display_(d), supersample_(supersample), settings_(settings), pose_(pose) {
  view_px_per_m_ = d.lenses_x() / d.zpp_width_m();
  const double S = supersample;
  const double kx = d.lenses_x() * S / d.zpp_width_m(), ky = d.lenses_y() * S / d.zpp_height_m();
  const double cx = 0.5 * d.lenses_x() * S - d.tile_x_m() * kx, cy = 0.5 * d.lenses_y() * S + d.tile_y_m() * ky;  // (splat.cpp's)
  const bool parallel = d.infinite_distance();
  const double D = d.viewing_distance_m;
  reach_.resize(lod.chunk_count());
  const bool posed = !pose.identity();
  bool any = false;
  for (std::size_t k = 0; k < lod.chunk_count(); ++k) {
    const Bounds& b = lod.chunk_bounds[k];
    ChunkReach r{};
    r.u0_min = r.v0_min = r.du_min = r.dv_min = INFINITY;
    r.u0_max = r.v0_max = r.du_max = r.dv_max = -INFINITY;
    r.m_max = 0.0f;
    int in_front = 0;
    // The chunk's box under the pose: its eight corners moved (a rigid motion keeps it a
    // convex box, and u, v, du and dv, linear-fractional in the position, take their extremes
    // at its corners).
    for (int c = 0; c < 8; ++c) {
      const double x = (c & 1) ? b.max[0] : b.min[0], y = (c & 2) ? b.max[1] : b.min[1], z = (c & 4) ? b.max[2] : b.min[2];
      const std::array<double, 3> p = posed ? pose.apply(x, y, z) : std::array<double, 3>{x, y, z};
      const double X = p[0], Y = p[1];
      double Z = p[2];
      double m = 1.0;
      if (!parallel) {
        // Corners behind the near plane are moved onto it: what lies behind is culled.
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
      const std::pair<float, float> qq{float(q), float(q)};
      range_ = any ? std::pair{std::min(range_.first, qq.first), std::max(range_.second, qq.second)} : qq;
      any = true;
    }
    r.behind = !parallel && in_front == 0;
    reach_[k] = r;
  }
  radius_px_.resize(lod.levels.size());
  for (std::size_t l = 0; l < lod.levels.size(); ++l) {
    radius_px_[l].resize(lod.chunk_count());
    for (std::size_t k = 0; k < lod.chunk_count(); ++k)
      radius_px_[l][k] = float(lod.levels[l].chunk_max_radius[k] * reach_[k].m_max * std::max(kx, ky) * pose.splat_scale) + 1.0f;
  }
  prepared_.resize(lod.levels.size());
  for (auto& p : prepared_) p = std::make_unique<Prepared>();
}

LodViewPoints::~LodViewPoints() = default;

bool LodViewPoints::visible(std::size_t k, int level, float sx, float sy, Margin margin) const {
  const ChunkReach& r = reach_[k];
  if (r.behind) return false;
  const float rad = radius_px_[std::size_t(level)][k];
  const float W = float(display_.lenses_x() * supersample_), H = float(display_.lenses_y() * supersample_);
  const float u_lo = r.u0_min + std::min(sx * r.du_min, sx * r.du_max) - rad;
  const float u_hi = r.u0_max + std::max(sx * r.du_min, sx * r.du_max) + rad;
  const float v_lo = r.v0_min + std::min(sy * r.dv_min, sy * r.dv_max) - rad;
  const float v_hi = r.v0_max + std::max(sy * r.dv_min, sy * r.dv_max) + rad;
  const float mx = float(margin.x), my = float(margin.y);
  return u_hi >= -mx && v_hi >= -my && u_lo < W + mx && v_lo < H + my;
}

LodViewPoints::Choice LodViewPoints::choose(double sx, double sy, Margin margin) const {
  const float fsx = float(sx), fsy = float(sy);
  const int levels = int(lod_.levels.size());
  // Nearest visible chunk (culled with the finest level's radii: geometry only).
  float m_max = 0.0f;
  for (std::size_t k = 0; k < lod_.chunk_count(); ++k)
    if (visible(k, 0, fsx, fsy, margin)) m_max = std::max(m_max, reach_[k].m_max);
  Choice c;
  if (m_max == 0.0f) return c;  // nothing in view
  for (int l = levels - 1; l >= 0; --l) {
    const double cell = lod_.levels[std::size_t(l)].cell;
    if (cell * m_max * view_px_per_m_ <= settings_.tolerance_px || l == 0) { c.level = l; break; }
  }
  const auto count = [&](int l) {
    const LodLevel& lv = lod_.levels[std::size_t(l)];
    std::size_t n = 0;
    for (std::size_t k = 0; k < lod_.chunk_count(); ++k)
      if (visible(k, l, fsx, fsy, margin)) n += lv.chunk_begin[k + 1] - lv.chunk_begin[k];
    return n;
  };
  c.points = count(c.level);
  while (settings_.budget > 0 && c.points > settings_.budget && c.level + 1 < levels) c.points = count(++c.level);
  return c;
}

const SplatPoints& LodViewPoints::prepared(int level) const {
  Prepared& p = *prepared_[std::size_t(level)];
  std::call_once(p.once, [&] {
    p.pts = prepare_splat_points(lod_.levels[std::size_t(level)].points, display_, supersample_, /*keep_indices=*/true, pose_);
  });
  return p.pts;
}

void LodViewPoints::select(double sx, double sy, Margin margin, ViewSelection& out) const {
  select_ranges(sx, sy, margin, out);
  if (!out.ranges.empty()) out.pts = &prepared(out.level);  // (nothing in view: no level needs preparing)
}

void LodViewPoints::select_ranges(double sx, double sy, Margin margin, ViewSelection& out) const {
  out.clear();
  const Choice c = choose(sx, sy, margin);
  out.level = c.level;
  if (c.points == 0) return;
  const LodLevel& lv = lod_.levels[std::size_t(c.level)];
  for (std::size_t k = 0; k < lod_.chunk_count(); ++k) {
    if (!visible(k, c.level, float(sx), float(sy), margin)) continue;
    const std::size_t b = lv.chunk_begin[k], e = lv.chunk_begin[k + 1];
    if (!out.ranges.empty() && out.ranges.back().second == b) out.ranges.back().second = e;
    else out.ranges.emplace_back(b, e);
  }
}

LodPolicy lod_policy(const LodSelection& view, std::optional<LodMethod> method, bool animated) {
  LodPolicy o;
  o.enabled = view.tolerance_px > 0;
  o.view = view;
  o.method = method ? *method : animated ? LodMethod::Sort : LodMethod::Octree;
  o.per_frame = animated || o.method == LodMethod::Hash;
  o.method_asked = method.has_value();
  return o;
}

bool needs_point_radii(const PointCloud& cloud, const Display& d, double tolerance_px) {
  if (cloud.size() < 2) return true;
  const double finest = finest_useful_cell(cloud, d, tolerance_px);
  return occupancy_spacing(cloud, 8.0 * finest) > kSparseSpacing * finest;
}

float finest_useful_cell(const PointCloud& cloud, const Display& d, double tolerance_px) {
  return finest_useful_cell(double(bounds(cloud).max[2]), d, tolerance_px);
}

float finest_useful_cell(double nearest_z, const Display& d, double tolerance_px) {
  double m_max = 1.0;
  if (!d.infinite_distance()) {
    const double z_max = std::min(nearest_z, d.viewing_distance_m - kNearPlaneM);
    m_max = d.viewing_distance_m / (d.viewing_distance_m - z_max);
  }
  const double view_px_per_m = d.lenses_x() / d.zpp_width_m();
  return float(tolerance_px / (m_max * view_px_per_m));
}

}  // namespace px
