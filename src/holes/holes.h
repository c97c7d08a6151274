// Hole filling for warped views (paper Fig. 5; docs/mdibr.md sec. 1, step 4, and sec. 2).
//
// A hole is a target subpixel that no reference sample reached. For each hole:
//  1. previous frame: take the depth this view had there at frame f-1 (if the previous
//     frame was a hole there too, the mean depth of its non-hole neighbours), backward-warp
//     the pixel with that depth into each reference (nearest first), this frame's and then
//     the previous frame's (where an object that has since moved did not hide it), and
//     take the colour where a reference sees that depth; a pixel that showed no surface
//     gets background;
//  2. first frame (or nothing usable in the previous one): the gap is a disocclusion, so
//     it belongs to the farthest of the surfaces that bound it along its row and its
//     column (the two warping passes open gaps in both directions); take that
//     depth and backward-warp as above; when no reference sees it, a gap bounded by that
//     one surface on both sides is a crack in it (that side's colour is copied) unless a
//     reference sees past the surface along the ray: then it is a gap between two parts of
//     the surface (a dragon's coils) and shows what that reference sees behind; a gap
//     bounded by background (or only by the image edges) is background.
// "Background" is a plane just behind the scene (q = q_background) that the warp carries
// like any surface, so gaps between objects in front of nothing stay background.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "core/point_cloud.h"
#include "warp/warp.h"

namespace px {

struct HoleFillContext {
  std::span<const ReferenceView> refs;       // this frame's
  std::span<const ReferenceView> prev_refs;  // the previous frame's (empty on a first frame)
  float kx = 0, ky = 0;  // subpixels per metre on the ZPP, x and y
  float depth_tol = 0;   // a reference "sees" depth q where its depth is within this
  float q_background = std::numeric_limits<float>::infinity();  // the background plane's q
  Rgba8 background = 0;
};

struct HoleStats {
  std::size_t holes = 0, from_previous = 0, from_side = 0, background = 0, copied = 0;
  void add(const HoleStats& o) {
    holes += o.holes; from_previous += o.from_previous; from_side += o.from_side;
    background += o.background; copied += o.copied;
  }
};

// Per-thread scratch for fill_holes, reused across views (allocates only when it grows).
struct HoleScratch {
  std::vector<std::uint8_t> mask;  // after the call: 1 where a hole was filled
  std::vector<float> vertical_q;   // farthest bound of each hole along its column
  std::vector<Rgba8> vertical_c;
  std::vector<std::uint8_t> vertical_one_surface;
  std::vector<std::uint8_t> row_has_hole;
};

// The order fill_holes tries the references in for a view at slopes (sx, sy): nearest first
// (ties in index order). Returns how many of order's entries are used (at most 4).
std::size_t nearest_references(std::span<const ReferenceView> refs, double sx, double sy, std::array<int, 4>& order);

// target: the view (camera slopes sx, sy) column-major (lines = columns), S subpixels per
// view pixel. prev_depth: this view's depth at frame f-1 (view_w x view_h pixels, +inf where
// it showed no surface, NaN where it was a hole), or empty on a first frame.
// scratch.mask (target-sized) is set to 1 where a hole was filled.
HoleStats fill_holes(LineImage& target, double sx, double sy, int S, std::span<const float> prev_depth,
                     int view_w, int view_h, const HoleFillContext& ctx, HoleScratch& scratch);

}  // namespace px
