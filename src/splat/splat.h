// CPU point splatting into one view of the camera array: colour + depth, nearest wins,
// anti-aliased by supersampling (each output pixel is the box average of S x S subsamples).
//
// Every camera of the array shares the ZPP as image plane and sits on the plane Z = D, so a
// point's magnification m and parallax depth q (display.h) are the same in every view and
// its position is linear in the camera slope: u(s_x) = u0 + s_x du. prepare_splat_points()
// does the per-point work once per frame; splat_points() is then two multiply-adds and a
// depth test per point and view.
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/image.h"
#include "core/point_cloud.h"
#include "display/display.h"

namespace px {

// View-independent, per-frame splat data (structure of arrays, one entry per point kept).
// Units: subpixels of the supersampled view (S * L_x x S * L_y), origin at the top-left.
struct SplatPoints {
  int supersample = 1;
  std::vector<float> u0, v0;  // position for camera slope 0 (subpixel coordinates)
  std::vector<float> du, dv;  // shift per unit camera slope: u = u0 + s_x du, v = v0 + s_y dv
  std::vector<float> rx, ry;  // splat half-extent (ellipse semi-axes), subpixels
  std::vector<float> q;       // parallax depth q = -Z D / (D - Z), metres; smaller is nearer
  std::vector<Rgba8> color;
  std::size_t culled = 0;     // points dropped: behind the near plane or non-finite

  std::size_t size() const { return u0.size(); }
};

// A rigid motion of display-space points and a scale of their splats, applied as the points
// are prepared: the camera moves, while the cloud and its level of detail stay as they are
// (the window's orbit, pan and depth keep one hierarchy for a still scan). A point p goes to
// R p + t (metres); radii are multiplied by splat_scale.
struct PointPose {
  std::array<double, 9> r{1, 0, 0, 0, 1, 0, 0, 0, 1};  // R, row-major
  std::array<double, 3> t{0, 0, 0};
  double splat_scale = 1.0;
  std::array<double, 3> apply(double x, double y, double z) const {
    return {r[0] * x + r[1] * y + r[2] * z + t[0], r[3] * x + r[4] * y + r[5] * z + t[1], r[6] * x + r[7] * y + r[8] * z + t[2]};
  }
  bool identity() const { return *this == PointPose{}; }
  friend bool operator==(const PointPose&, const PointPose&) = default;
};

// cloud: display-space positions (origin ignored: offsets are metres from the ZPP centre),
// with radius and color filled, seen under pose. supersample S >= 1. keep_indices: culled
// points stay in place (u0 = NaN, never splatted), so entry i is point i of the cloud.
SplatPoints prepare_splat_points(const PointCloud& cloud, const Display& d, int supersample, bool keep_indices = false,
                                 const PointPose& pose = {});

// The supersampled colour + depth target of one view (scratch owned by the caller).
// Each subsample is one 64-bit key: the depth q as an order-preserving uint32 in the high
// half, the colour in the low half, so "nearest wins" is a branch-free min() and one store.
// Equal depths keep the smaller colour value, so the result never depends on point order.
struct SplatTarget {
  Image<std::uint64_t> key;
  void reset(int w, int h, Rgba8 background);
};

// q <-> an unsigned key that sorts like the float (negative floats included).
inline std::uint32_t depth_key(float q) {
  const std::uint32_t u = std::bit_cast<std::uint32_t>(q);
  return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}
inline float key_depth(std::uint64_t key) {
  const std::uint32_t k = std::uint32_t(key >> 32);
  return std::bit_cast<float>((k & 0x80000000u) ? (k & 0x7fffffffu) : ~k);
}
inline Rgba8 key_color(std::uint64_t key) { return Rgba8(key); }

// Splats points [begin, end) as seen from the camera with slopes (sx, sy). A point covers
// the subpixel that contains it and every subpixel whose centre lies inside its ellipse;
// nearest (smallest q) wins; output does not depend on point order among equal depths.
// With a margin (subpixels), the target frames the view and the margin around it.
void splat_points(const SplatPoints& pts, std::size_t begin, std::size_t end, double sx, double sy,
                  SplatTarget& target, Margin margin = {});

// Box-filters the S x S subsamples of target into one view: out_color holds L_x * L_y
// pixels (uncovered subsamples count as the background of reset()).
void resolve_view(const SplatTarget& target, int supersample, std::span<Rgba8> out_color);

}  // namespace px
