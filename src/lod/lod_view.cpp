#include "lod/lod_view.h"

#include <algorithm>
#include <cmath>

#include "display/view_reach.h"

namespace px {

// A chunk's reach in the views (display/view_reach.h: the same as a panel's stream chunks').
struct LodViewPoints::ChunkReach : BoxReach {};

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
  reach_.resize(lod.chunk_count());
  const bool posed = !pose.identity();
  for (std::size_t k = 0; k < lod.chunk_count(); ++k) {
    const Bounds& b = lod.chunk_bounds[k];
    // The chunk's box under the pose: its eight corners moved.
    std::array<std::array<double, 3>, 8> corners;
    for (int c = 0; c < 8; ++c) {
      const double x = (c & 1) ? b.max[0] : b.min[0], y = (c & 2) ? b.max[1] : b.min[1], z = (c & 4) ? b.max[2] : b.min[2];
      corners[std::size_t(c)] = posed ? pose.apply(x, y, z) : std::array<double, 3>{x, y, z};
    }
    reach_[k] = ChunkReach{box_reach(d, supersample, corners)};
    const ChunkReach& r = reach_[k];
    range_ = k > 0 ? std::pair{std::min(range_.first, r.q_min), std::max(range_.second, r.q_max)} : std::pair{r.q_min, r.q_max};
  }
  if (lod.device_depth_range) range_ = lod.device_depth_range(d, pose);  // (its chunks' bounds on the device)
  radius_px_.resize(lod.levels.size());
  for (std::size_t l = 0; l < lod.levels.size(); ++l) {
    if (lod.levels[l].chunk_max_radius.size() != lod.chunk_count()) continue;  // (its tables on a device: has_tables())
    radius_px_[l].resize(lod.chunk_count());
    for (std::size_t k = 0; k < lod.chunk_count(); ++k)
      radius_px_[l][k] = float(lod.levels[l].chunk_max_radius[k] * reach_[k].m_max * std::max(kx, ky) * pose.splat_scale) + 1.0f;
  }
  prepared_.resize(lod.levels.size());
  for (auto& p : prepared_) p = std::make_unique<Prepared>();
}

LodViewPoints::~LodViewPoints() = default;

bool LodViewPoints::visible(std::size_t k, int level, float sx, float sy, Margin margin) const {
  return reaches_view(reach_[k], display_, supersample_, sx, sy, radius_px_[std::size_t(level)][k], float(margin.x), float(margin.y));
}

bool LodViewPoints::has_tables() const {
  if (lod_.device_depth_range) return false;
  for (const auto& r : radius_px_)
    if (r.size() != lod_.chunk_count()) return false;
  return true;
}

LodViewPoints::Choice LodViewPoints::choose(double sx, double sy, Margin margin) const {
  PX_ASSERT(has_tables());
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
  return finest_cell_rule(d, tolerance_px).cell(nearest_z);
}

FinestCellRule finest_cell_rule(const Display& d, double tolerance_px) {
  FinestCellRule r;
  r.tolerance_px = tolerance_px;
  r.view_px_per_m = d.lenses_x() / d.zpp_width_m();
  r.infinite = d.infinite_distance();
  if (!r.infinite) {
    r.distance_m = d.viewing_distance_m;
    r.nearest_m = d.viewing_distance_m - kNearPlaneM;
  }
  return r;
}

// (shaders/lod_keys.comp GRID repeats this in double, from the same fields.)
float FinestCellRule::cell(double nearest_z) const {
  double m_max = 1.0;
  if (!infinite) {
    const double z_max = std::min(nearest_z, nearest_m);
    m_max = distance_m / (distance_m - z_max);
  }
  return float(tolerance_px / (m_max * view_px_per_m));
}

LodBuildOptions lod_build_options(const PointCloud& cloud, const Display& d, const LodPolicy& lod, const Bounds* known) {
  LodBuildOptions build;
  build.method = lod.method;
  build.bounds = known;
  const auto finest = [&] {
    return known ? finest_useful_cell(double(known->max[2]), d, lod.view.tolerance_px)
                 : finest_useful_cell(cloud, d, lod.view.tolerance_px);
  };
  if (cloud.radius.empty()) {
    // No radii (FramePlacer::defer_radii): only the levels the display shows, their radii from
    // the cells; a still cloud's auto builder is the sort by chunks (no copy of the points).
    if (!lod.method_asked) build.method = LodMethod::Sort;
    build.finest_cell = finest();
    build.keep_input = false;
  } else if (lod.per_frame || lod.method == LodMethod::Hash) {
    build.finest_cell = finest();
    build.keep_input = false;
  }
  return build;
}

}  // namespace px
