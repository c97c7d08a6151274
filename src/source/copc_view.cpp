#include "source/copc_view.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "io/file_io.h"
#include "io/http_file.h"
#include "lod/lod.h"

namespace px {
namespace {

// A key's place in display space: its cube's extent over every view, in view pixels.
struct NodeReach {
  bool visible = false;
  double m_max = 0.0;  // the largest magnification of its corners (its nearest point)
};

class DisplayCull {
 public:
  DisplayCull(const Display& d, const Placement& p, Axis up, const PointPose& pose) : d_(d), p_(p), up_(up), pose_(pose) {
    kx_ = d.lenses_x() / d.zpp_width_m();
    ky_ = d.lenses_y() / d.zpp_height_m();
    cx_ = 0.5 * d.lenses_x() - d.tile_x_m() * kx_;
    cy_ = 0.5 * d.lenses_y() + d.tile_y_m() * ky_;
    s_lo_ = std::min(d.slope_x(0), d.slope_x(d.views_x() - 1));
    s_hi_ = std::max(d.slope_x(0), d.slope_x(d.views_x() - 1));
    t_lo_ = std::min(d.slope_y(0), d.slope_y(d.views_y() - 1));
    t_hi_ = std::max(d.slope_y(0), d.slope_y(d.views_y() - 1));
  }
  double px_per_m() const { return kx_; }  // view pixels a metre at the ZPP
  double scale() const { return p_.scale; }

  // The cube [lo, hi] (file coordinates), widened by radius_px view pixels and a quarter view.
  NodeReach reach(const std::array<double, 3>& lo, const std::array<double, 3>& hi, double radius_m) const {
    const auto [tlo, thi] = turned_bounds(lo, hi, up_);
    const bool parallel = d_.infinite_distance();
    const double D = d_.viewing_distance_m;
    double u_lo = INFINITY, u_hi = -INFINITY, v_lo = INFINITY, v_hi = -INFINITY;
    NodeReach r;
    int in_front = 0;
    for (int c = 0; c < 8; ++c) {
      // The corner placed, then moved by the pose (as prepare_splat_points moves the points).
      const std::array<double, 3> at = pose_.apply((((c & 1) ? thi[0] : tlo[0]) - p_.centre[0]) * p_.scale,
                                                   (((c & 2) ? thi[1] : tlo[1]) - p_.centre[1]) * p_.scale,
                                                   (((c & 4) ? thi[2] : tlo[2]) - p_.centre[2]) * p_.scale);
      const double X = at[0], Y = at[1];
      double Z = at[2], m = 1.0;
      if (!parallel) {
        if (D - Z > kNearPlaneM) ++in_front;
        Z = std::min(Z, D - kNearPlaneM);
        m = D / (D - Z);
      }
      const double q = -Z * m;
      const double u0 = cx_ + X * m * kx_, v0 = cy_ - Y * m * ky_;
      const double du = q * kx_, dv = -q * ky_;
      u_lo = std::min({u_lo, u0 + s_lo_ * du, u0 + s_hi_ * du});
      u_hi = std::max({u_hi, u0 + s_lo_ * du, u0 + s_hi_ * du});
      v_lo = std::min({v_lo, v0 + t_lo_ * dv, v0 + t_hi_ * dv});
      v_hi = std::max({v_hi, v0 + t_lo_ * dv, v0 + t_hi_ * dv});
      r.m_max = std::max(r.m_max, m);
    }
    if (!parallel && in_front == 0) return r;  // behind every camera
    const double W = d_.lenses_x(), H = d_.lenses_y();
    const double rad = radius_m * p_.scale * pose_.splat_scale * r.m_max * std::max(kx_, ky_);
    const double mx = 0.25 * W + rad, my = 0.25 * H + rad;
    r.visible = u_hi >= -mx && v_hi >= -my && u_lo < W + mx && v_lo < H + my;
    return r;
  }

 private:
  Display d_;
  Placement p_;
  Axis up_;
  PointPose pose_;
  double kx_ = 0, ky_ = 0, cx_ = 0, cy_ = 0, s_lo_ = 0, s_hi_ = 0, t_lo_ = 0, t_hi_ = 0;
};

}  // namespace

std::pair<std::array<double, 3>, std::array<double, 3>> turned_bounds(const std::array<double, 3>& min, const std::array<double, 3>& max,
                                                                     Axis up) {
  if (up == Axis::Z) return {{min[0], min[2], -max[1]}, {max[0], max[2], -min[1]}};  // (x, y, z) -> (x, z, -y)
  if (up == Axis::X) return {{-max[1], min[0], min[2]}, {-min[1], max[0], max[2]}};  // (x, y, z) -> (-y, x, z)
  return {min, max};
}

namespace {

StatusOr<CopcShown> read_shown(std::span<const char> file, const std::string& name, const Display& d, FitMode fit, Axis up,
                               double tolerance_px, CopcFetch fetch) {
  PX_ASSIGN_OR_RETURN(CopcReader r, CopcReader::open(file, name, std::move(fetch)));
  CopcShown out;
  out.min = r.header().min;
  out.max = r.header().max;
  const auto [tmin, tmax] = turned_bounds(out.min, out.max, up);
  PX_ASSIGN_OR_RETURN(const std::vector<CopcShownNode> shown, select_copc_shown(r, d, compute_placement(tmin, tmax, d, fit), up, tolerance_px));
  std::vector<CopcNode> nodes;
  for (const CopcShownNode& n : shown) nodes.push_back(n.node);
  PX_ASSIGN_OR_RETURN(out.cloud, r.read(nodes));
  CopcReadStats& s = out.stats;
  s.nodes_read = nodes.size();
  s.nodes = r.decoder().chunks().size();
  s.points_read = out.cloud.size();
  s.points = std::size_t(r.header().count);
  s.pages_read = r.pages_read();
  s.depth = int(r.deepest_level());
  for (const CopcNode& n : nodes) s.depth_read = std::max(s.depth_read, int(n.key.level));
  s.spacing = r.info().spacing;
  out.info = r.info();
  out.nodes = std::move(nodes);
  return out;
}

}  // namespace

StatusOr<std::vector<CopcShownNode>> select_copc_shown(CopcReader& r, const Display& d, const Placement& placement, Axis up,
                                                       double tolerance_px, const PointPose& pose) {
  const DisplayCull cull(d, placement, up, pose);
  const double edge0 = 2.0 * r.info().halfsize;
  // A node's sample spacing: its grid's, or where its points are too few to fill that grid
  // (a sparse scan), theirs as a surface crossing its cube (lod.h's occupancy rule).
  auto spacing = [&](const CopcKey& k, std::uint32_t points) {
    return std::max(r.spacing(k.level), kOccupancySpacing * std::ldexp(edge0, -k.level) / std::sqrt(double(std::max(points, 1u))));
  };
  std::unordered_map<std::uint64_t, double> nearness;  // a wanted key's largest magnification, by its packed key
  auto packed = [](const CopcKey& k) {
    return (std::uint64_t(k.level) << 57) ^ (std::uint64_t(k.x) << 38) ^ (std::uint64_t(k.y) << 19) ^ std::uint64_t(k.z);
  };
  auto want = [&](const CopcKey& k) {
    const auto [lo, hi] = r.cube(k);
    const NodeReach reach = cull.reach(lo, hi, kLodRadiusPerCell * r.spacing(k.level));
    if (!reach.visible) return false;
    // The parent's sample is coarser than the tolerance at this child's nearest point.
    const CopcKey parent{k.level - 1, k.x >> 1, k.y >> 1, k.z >> 1};
    if (!(spacing(parent, r.points(parent)) * cull.scale() * reach.m_max * cull.px_per_m() > tolerance_px)) return false;
    nearness[packed(k)] = reach.m_max;
    return true;
  };
  PX_ASSIGN_OR_RETURN(const std::vector<CopcNode> nodes, r.select(want));
  std::vector<CopcShownNode> out;
  out.reserve(nodes.size());
  for (const CopcNode& n : nodes) {
    const auto it = nearness.find(packed(n.key));
    out.push_back({n, it == nearness.end() ? INFINITY : it->second});  // (the root, always read: nearest of all)
  }
  return out;
}

std::vector<CopcShownNode> within_points(std::vector<CopcShownNode> nodes, std::uint64_t max_points) {
  std::stable_sort(nodes.begin(), nodes.end(), [](const CopcShownNode& a, const CopcShownNode& b) {
    return a.node.key.level != b.node.key.level ? a.node.key.level < b.node.key.level : a.magnification > b.magnification;
  });
  std::uint64_t points = 0;
  std::size_t kept = 0;
  while (kept < nodes.size() && points + nodes[kept].node.points <= max_points) points += nodes[kept++].node.points;
  nodes.resize(kept);
  return nodes;
}

StatusOr<CopcShown> read_copc_shown(std::span<const char> file, const std::string& name, const Display& d, FitMode fit, Axis up,
                                    double tolerance_px) {
  return read_shown(file, name, d, fit, up, tolerance_px, {});
}

StatusOr<std::optional<CopcShown>> read_copc_shown(const std::string& path, const Display& d, FitMode fit, Axis up,
                                                   double tolerance_px) {
  if (is_http_url(path)) {
    PX_ASSIGN_OR_RETURN(std::unique_ptr<HttpFile> remote, HttpFile::open(path));
    if (!is_copc(remote->bytes())) return std::optional<CopcShown>();  // (the first request holds the info VLR's place)
    PX_ASSIGN_OR_RETURN(CopcShown shown, read_shown(remote->bytes(), path, d, fit, up, tolerance_px,
                                                    [&](std::span<const ByteRange> ranges) { return remote->fetch(ranges); }));
    shown.stats.bytes_fetched = remote->stats().bytes_received;
    shown.stats.file_bytes = remote->size();
    return std::optional<CopcShown>(std::move(shown));
  }
  PX_ASSIGN_OR_RETURN(MappedFile file, MappedFile::open(path));
  if (!is_copc(file.bytes())) return std::optional<CopcShown>();
  StatusOr<CopcShown> shown = read_shown(file.bytes(), path, d, fit, up, tolerance_px, {});
  PX_RETURN_IF_ERROR(file.intact());
  PX_RETURN_IF_ERROR(shown.status());
  return std::optional<CopcShown>(std::move(shown).value());
}

}  // namespace px
