// The elemental image array: every view's pixels interleaved under the lenses
// (paper eq. 5-7; docs/geometry.md sec. 5).
//
// EIA pixel (i, j), rows from the top:
//   lens  l = i / r_x,   view column a = r_x - 1 - (i mod r_x)   (a lens inverts its image)
//   lens  m = j / r_y,   view row    b = r_y - 1 - (j mod r_y)
//   EIA(i, j) = V(a, b)(l, m)
// Pixels right of / below the last whole lens (i >= L_x r_x) belong to no view: background.
//
// 2 x 2 lenses of 3 x 3 pixels; the pixel under lens (l, m) at offset (k, n) shows
// view (2 - k, 2 - n) at pixel (l, m):
//   i:   0     1     2   | 3     4     5
//   a:   2     1     0   | 2     1     0
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "core/image.h"
#include "core/point_cloud.h"
#include "display/display.h"

namespace px {

// All views of the grid, each L_x x L_y pixels, stored view after view:
// pixel (l, m) of view v is color[(v.index(nx) * L_y + m) * L_x + l].
struct ViewSet {
  int view_w = 0, view_h = 0, nx = 0, ny = 0;
  std::vector<Rgba8> color;

  ViewSet() = default;
  explicit ViewSet(const Display& d, Rgba8 fill = 0)
      : view_w(d.lenses_x()), view_h(d.lenses_y()), nx(d.views_x()), ny(d.views_y()),
        color(std::size_t(view_w) * view_h * nx * ny, fill) {}
  std::size_t view_pixels() const { return std::size_t(view_w) * view_h; }
  std::span<Rgba8> view(ViewId v) { return {color.data() + v.index(nx) * view_pixels(), view_pixels()}; }
  std::span<const Rgba8> view(ViewId v) const { return {color.data() + v.index(nx) * view_pixels(), view_pixels()}; }
};

// Writes view v (L_x * L_y pixels, row-major) into its pixels of eia (panel-sized).
// Views write disjoint EIA pixels, so all views may be interleaved concurrently.
void interleave_view(const Display& d, ViewId v, std::span<const Rgba8> view, Image<Rgba8>& eia);

// The whole EIA from all views; pixels under no whole lens get background.
Image<Rgba8> interleave(const Display& d, const ViewSet& views, Rgba8 background);

// Reads view v back out of an EIA: what a viewer at viewpoint v sees through the lenses.
// out must hold L_x * L_y pixels.
void extract_view(const Display& d, const Image<Rgba8>& eia, ViewId v, std::span<Rgba8> out);

}  // namespace px
