// Where a box's points can land in a display's views, as a function of the camera slope: how
// the level of detail culls its chunks per view (lod/lod_view.h) and how a panel drops the
// stream's chunks that none of its views shows (stream/chunk_cull.h), one computation.
//
// Every camera shares the ZPP as its image plane, so a point (X, Y, Z) lands in the view at
// slope s at u = u0 + s du, v = v0 + s_y dv (subpixels at `supersample` from this panel's
// view's top-left corner: a tile's part of the wall's view), with u0 = cx + X m kx and
// du = q kx (m = D / (D - Z), q = -Z m: display.h project). Both are linear-fractional in the
// position, so over a box they take their extremes at its corners, and the box's footprint
// at slope s spans [u0_min + min(s du_min, s du_max), u0_max + max(s du_min, s du_max)].
#pragma once

#include <array>
#include <utility>

#include "display/display.h"

namespace px {

struct BoxReach {
  float u0_min, u0_max, du_min, du_max;  // u(s) = u0 + s du over the box's corners
  float v0_min, v0_max, dv_min, dv_max;
  float m_max;                           // largest magnification (nearest corner)
  float q_min, q_max;                    // the corners' parallax depths (q, display.h)
  bool behind;                           // wholly behind the near plane
};

// The reach of a box given by its eight corners in display space (moved as they are to be
// seen: a rigid motion keeps the box convex). Corners behind the near plane are moved onto
// it, so that what lies behind is culled.
BoxReach box_reach(const Display& d, int supersample, const std::array<std::array<double, 3>, 8>& corners);

// Whether the box, its splats reaching `rad` subpixels beyond it, touches the view at slope
// (sx, sy) grown by (mx, my) subpixels on each side.
bool reaches_view(const BoxReach& r, const Display& d, int supersample, float sx, float sy, float rad, float mx, float my);

// Whether it touches any view of the display's grid: conservatively, the view at any slope
// from the first view's to the last's on each axis (the footprints of a continuous range of
// slopes join into one interval per axis, bounded at the range's ends).
bool reaches_any_view(const BoxReach& r, const Display& d, int supersample, float rad, float mx, float my);

// How far a point at parallax depth q (display.h project) moves between the grid's first and
// last views, in view pixels on each axis, rounded up and at most a quarter of the view: the
// guard band a warping method's references carry (render/warp_plan.h reference_margin, with q
// the frame's largest |q|), and so what a panel keeps of a stream for them (stream/chunk_cull.h).
std::array<int, 2> grid_parallax_px(const Display& d, double q);

}  // namespace px
