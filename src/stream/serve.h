// Serving a stream (`parallax serve`): each frame of a FramePlacer (frames placed in the
// display; a still file turned, a sequence looping, the default scene animating) encoded
// (frame_codec.h) and published, paced to a frame rate.
//
// Display-aware: with a display, only the level of detail that display can show is sent:
// the voxel level whose cells are finest_useful_cell (lod/lod_view.h, the coarsest level
// every view would choose at the scene's nearest point) and positions quantized to
// `cell_fraction` of that cell, so the bytes follow what the panel shows, not what the
// scanner captured.
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <optional>

#include "display/display.h"
#include "lod/lod.h"
#include "source/frame_source.h"
#include "stream/frame_codec.h"
#include "stream/publisher.h"

namespace px {

struct DisplayAware {
  Display display;
  double tolerance_px = 0.125;  // the renderer's default level-of-detail tolerance
  double cell_fraction = 0.25;  // quantization step, in cells
};

struct ServeOptions {
  std::size_t frames = 0;  // 0: until stopped
  double fps = 30;         // 0: as fast as frames are made
  FrameEncoding encoding;  // quant_bits is replaced by the display-aware one when there is one
  std::optional<DisplayAware> display_aware;
};

// After every frame sent.
struct ServeProgress {
  std::size_t sent = 0;
  double seconds = 0;             // since the first frame
  std::size_t points = 0;         // the last frame's points in the display
  std::size_t points_sent = 0;    // and as sent (fewer with a display-aware level)
  std::size_t message_bytes = 0;  // the last message
  int quant_bits = 0;             // the last frame's
  double make_ms = 0, reduce_ms = 0, encode_ms = 0;  // the last frame's: source, level of detail, Draco
  double bytes_per_point() const { return points_sent ? double(message_bytes - kFrameHeaderBytes) / double(points_sent) : 0; }
};

// The level of detail a display can show of a placed cloud, and the quantization bits for a
// step of cell_fraction of its cell over the cloud's largest extent. builder keeps its memory
// from frame to frame.
struct DisplayLevel {
  PointCloud points;
  float cell = 0;
  int quant_bits = 0;
};
DisplayLevel display_level(const PointCloud& placed, const DisplayAware& aware, LodBuilder& builder);

// Serves until options.frames are sent or *stop becomes true. An error when a frame cannot
// be made or encoded, or the socket fails.
Status serve(FramePlacer& frames, Publisher& publisher, const ServeOptions& options,
             const std::function<void(const ServeProgress&)>& progress, const std::atomic<bool>& stop);

}  // namespace px
