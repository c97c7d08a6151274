// Which points each view splats. A renderer asks, per camera, for ranges of one prepared
// point set: all of them (AllPoints), or a level of detail culled to the view
// (LodViewPoints, lod/lod_view.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "splat/splat.h"

namespace px {

struct ViewSelection {
  const SplatPoints* pts = nullptr;
  std::vector<std::pair<std::size_t, std::size_t>> ranges;  // [begin, end), ascending, disjoint
  int level = 0;  // LOD level (0: full resolution)
  std::size_t points() const {
    std::size_t n = 0;
    for (const auto& [b, e] : ranges) n += e - b;
    return n;
  }
  void clear() { pts = nullptr; ranges.clear(); level = 0; }
};

class ViewPoints {
 public:
  virtual ~ViewPoints() = default;
  virtual int supersample() const = 0;
  // The points the camera with slopes (sx, sy) splats into its frame and a margin around it
  // (subpixels). Thread-safe.
  virtual void select(double sx, double sy, Margin margin, ViewSelection& out) const = 0;
  // Range of parallax depth q over every point (the same in every view).
  virtual std::pair<float, float> depth_range() const = 0;
};

// Every point, in every view.
class AllPoints final : public ViewPoints {
 public:
  explicit AllPoints(const SplatPoints& pts);
  int supersample() const override { return pts_.supersample; }
  void select(double sx, double sy, Margin margin, ViewSelection& out) const override;
  std::pair<float, float> depth_range() const override { return range_; }

 private:
  const SplatPoints& pts_;
  std::pair<float, float> range_{0.0f, 0.0f};
};

}  // namespace px
