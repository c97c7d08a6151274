#include "splat/splat.h"
#include "splat/view_points.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/status.h"

namespace px {

SplatPoints prepare_splat_points(const PointCloud& cloud, const Display& d, int supersample, bool keep_indices,
                                 const PointPose& pose) {
  PX_ASSERT(supersample >= 1);
  PX_ASSERT(cloud.color.size() == cloud.size() && cloud.radius.size() == cloud.size());
  SplatPoints p;
  p.supersample = supersample;
  const std::size_t n = cloud.size();
  for (auto* v : {&p.u0, &p.v0, &p.du, &p.dv, &p.rx, &p.ry, &p.q}) v->reserve(n);
  p.color.reserve(n);

  const double S = supersample;
  const double kx = d.lenses_x() * S / d.zpp_width_m();   // subpixels per metre on the ZPP
  const double ky = d.lenses_y() * S / d.zpp_height_m();
  // The view's centre, subpixels; a tile's views are their part of the wall's (display.h).
  const double cx = 0.5 * d.lenses_x() * S - d.tile_x_m() * kx, cy = 0.5 * d.lenses_y() * S + d.tile_y_m() * ky;
  const bool parallel = d.infinite_distance();
  const double D = d.viewing_distance_m;
  const auto cull = [&] {
    ++p.culled;
    if (!keep_indices) return;
    for (auto* v : {&p.u0, &p.v0, &p.du, &p.dv, &p.rx, &p.ry, &p.q}) v->push_back(std::numeric_limits<float>::quiet_NaN());
    p.color.push_back(0);
  };
  const bool posed = !pose.identity();
  for (std::size_t i = 0; i < n; ++i) {
    double X = cloud.x[i], Y = cloud.y[i], Z = cloud.z[i];
    if (posed) {  // (in double, once: the same as the unposed path for the identity)
      const std::array<double, 3> moved = pose.apply(X, Y, Z);
      X = moved[0], Y = moved[1], Z = moved[2];
    }
    const double radius = double(cloud.radius[i]) * pose.splat_scale;
    double m = 1.0;
    if (!parallel) {
      const double z = D - Z;
      if (!(z > kNearPlaneM)) { cull(); continue; }  // also rejects NaN
      m = D / z;
    }
    const double q = -Z * m;
    const float f[7] = {float(cx + X * m * kx), float(cy - Y * m * ky), float(q * kx), float(-q * ky),
                        float(radius * m * kx), float(radius * m * ky), float(q)};
    // Every value finite as a float, or the point is culled: a NaN or infinite coordinate or
    // radius, or one beyond float range in subpixels, would make a NaN position or an
    // unbounded splat (docs/robustness.md).
    if (!std::all_of(std::begin(f), std::end(f), [](float v) { return std::isfinite(v); })) { cull(); continue; }
    p.u0.push_back(f[0]);
    p.v0.push_back(f[1]);
    p.du.push_back(f[2]);
    p.dv.push_back(f[3]);
    p.rx.push_back(f[4]);
    p.ry.push_back(f[5]);
    p.q.push_back(f[6]);
    p.color.push_back(cloud.color[i]);
  }
  return p;
}

void SplatTarget::reset(int w, int h, Rgba8 background) {
  if (key.width != w || key.height != h) key = Image<std::uint64_t>(w, h);
  const std::uint64_t empty = (std::uint64_t(depth_key(std::numeric_limits<float>::infinity())) << 32) | background;
  std::fill(key.data.begin(), key.data.end(), empty);
}

void splat_points(const SplatPoints& pts, std::size_t begin, std::size_t end, double sx, double sy,
                  SplatTarget& target, Margin margin) {
  const int W = target.key.width, H = target.key.height;
  const float fsx = float(sx), fsy = float(sy);
  const float fW = float(W), fH = float(H);
  const float mx = float(margin.x), my = float(margin.y);
  std::uint64_t* keys = target.key.data.data();
  for (std::size_t i = begin; i < end; ++i) {
    const float U = pts.u0[i] + fsx * pts.du[i] + mx;
    const float V = pts.v0[i] + fsy * pts.dv[i] + my;
    const float rx = pts.rx[i], ry = pts.ry[i];
    if (!(U + rx >= 0.0f && V + ry >= 0.0f && U - rx < fW && V - ry < fH)) continue;
    const std::uint64_t key = (std::uint64_t(depth_key(pts.q[i])) << 32) | pts.color[i];
    const bool inside = U >= 0.0f && V >= 0.0f && U < fW && V < fH;
    if (rx < 0.5f && ry < 0.5f) {
      // Fast path: no subpixel centre but the containing one can lie inside the ellipse.
      if (!inside) continue;
      std::uint64_t& k = keys[std::size_t(int(V)) * W + std::size_t(int(U))];
      k = std::min(k, key);
      continue;
    }
    // Centres (x + 0.5, y + 0.5) inside the ellipse, clipped to the target, plus the
    // containing subpixel (so thin ellipses never vanish between centres).
    // Clipped in float before the conversion: an ellipse wider than the int range must cover
    // the target, not overflow (and wrap) the bounds.
    const int x0 = int(std::max(0.0f, std::ceil(U - rx - 0.5f)));
    const int x1 = int(std::min(fW - 1.0f, std::floor(U + rx - 0.5f)));
    const int y0 = int(std::max(0.0f, std::ceil(V - ry - 0.5f)));
    const int y1 = int(std::min(fH - 1.0f, std::floor(V + ry - 0.5f)));
    const float irx2 = 1.0f / (rx * rx), iry2 = 1.0f / (ry * ry);
    for (int y = y0; y <= y1; ++y) {
      const float dy = float(y) + 0.5f - V;
      const float rem = 1.0f - dy * dy * iry2;
      if (rem < 0.0f) continue;
      std::uint64_t* row = keys + std::size_t(y) * W;
      for (int x = x0; x <= x1; ++x) {
        const float dx = float(x) + 0.5f - U;
        if (dx * dx * irx2 <= rem) row[x] = std::min(row[x], key);
      }
    }
    if (inside) {
      std::uint64_t& k = keys[std::size_t(int(V)) * W + std::size_t(int(U))];
      k = std::min(k, key);
    }
  }
}

void resolve_view(const SplatTarget& target, int S, std::span<Rgba8> out_color) {
  const int w = target.key.width / S, h = target.key.height / S;
  PX_ASSERT(out_color.size() == std::size_t(w) * h);
  const unsigned n = unsigned(S * S), half = n / 2;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      unsigned r = 0, g = 0, b = 0;
      for (int sy = 0; sy < S; ++sy) {
        const std::uint64_t* k = &target.key.at(x * S, y * S + sy);
        for (int sx = 0; sx < S; ++sx) {
          const Rgba8 c = key_color(k[sx]);
          r += red(c); g += green(c); b += blue(c);
        }
      }
      out_color[std::size_t(y) * w + x] =
          pack_rgba(std::uint8_t((r + half) / n), std::uint8_t((g + half) / n), std::uint8_t((b + half) / n));
    }
  }
}

}  // namespace px

namespace px {

AllPoints::AllPoints(const SplatPoints& pts) : pts_(pts) {
  bool any = false;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const float q = pts.q[i];
    if (!std::isfinite(pts.u0[i])) continue;  // kept in place but culled
    range_ = any ? std::pair{std::min(range_.first, q), std::max(range_.second, q)} : std::pair{q, q};
    any = true;
  }
}

void AllPoints::select(double, double, Margin, ViewSelection& out) const {
  out.clear();
  out.pts = &pts_;
  if (pts_.size() > 0) out.ranges.emplace_back(0, pts_.size());
}

}  // namespace px
