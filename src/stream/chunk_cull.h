// Which of a stream's chunks a panel decodes: a version 3 chunk (frame_message.h) none of
// whose splats can land in any view of the panel's display is dropped before it is decoded
// (frame_codec.h ChunkFilter). For a tile of a wall (display.h Tile) its views are its part of
// the wall's, so each panel decodes about its share of the frame.
//
// A chunk's box comes in the frame's coordinates (origin + offsets, as the publisher sent
// it). The panel puts frames into its display by one placement (scene.h: what FramePlacer
// applies, the fit of the stream's first frame), so the box is placed the same way, its reach
// (the chunk's largest radius and the codec's rounding) scaled with it, and tested against
// the views at every slope of the grid (display/view_reach.h, the level of detail's own
// per-view culling) grown, for a warping method (guard_band), by the guard band its
// references carry (render/warp_plan.h reference_margin's rule: the frame's largest parallax
// across the grid, at most a quarter of the view each side, here from the frame's bounds),
// plus one pixel. What is dropped is thus outside every view the method renders, and every
// reference.
#pragma once

#include "display/display.h"
#include "scene/scene.h"
#include "stream/frame_codec.h"
#include "stream/frame_message.h"

namespace px {

class ChunkCuller {
 public:
  // guard_band: for a warping method's references (off: MVR, or --guard-band off).
  ChunkCuller(const Display& d, const Placement& placement, bool guard_band = true)
      : display_(d), placement_(placement), guard_band_(guard_band) {}
  // Whether some view can show a splat of the chunk; true for a chunk without a box
  // (versions 1 and 2).
  bool keep(const FrameHeader& chunk) const;
  ChunkFilter filter() const {
    return [c = *this](const FrameHeader& h) { return c.keep(h); };
  }

 private:
  Display display_;
  Placement placement_;
  bool guard_band_;
};

}  // namespace px
