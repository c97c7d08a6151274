// Scans larger than memory (`render --lod-cache DIR`): a still binary PLY's level of detail
// built out of core and kept on disk.
//
// The build reads the file a block of points at a time (io/ply.h read_ply_blocks; the mapped
// pages are handed back as it goes) in three passes: the bounds (and whether the colour
// varies), then every finest cell's front and point count, then the cells' sums
// (lod.h StreamingLodBuilder). Memory is one block and the cells of the levels the display
// shows, whatever the file's size: the finest level is the display's finest useful cell
// (lod_view.h), so level 0 is never built and no point needs a radius of its own.
//
// The hierarchy is written to DIR/<file name>-<key hash>.pxlod (the key: the file's path,
// the display, the tolerance, the fit, the up axis and the colour mode), whole or not at all
// (a temporary file renamed). The header holds the file's size and modification time: a
// later run with the same key reads the cache (memory-mapped, checked, the levels copied
// out) instead of the file, unless the file changed, which rebuilds it. docs/large-scans.md
// describes the format.
#pragma once

#include <array>
#include <cstddef>
#include <string>

#include "core/progress.h"
#include "core/stage_timer.h"
#include "core/status.h"
#include "display/display.h"
#include "lod/lod.h"
#include "scene/color.h"
#include "scene/scene.h"

namespace px {

struct LargeScanOptions {
  std::string cache_dir;
  FitMode fit = FitMode::Auto;
  ColorPolicy policy;  // rgb (the file's colour) only: auto must find colour that varies
  double tolerance_px = kLodTolerancePx;
  std::size_t block_points = std::size_t(1) << 20;
  // Called now and then with a pass's name, the points it has done and the file's total.
  StageProgress progress;
};

struct LargeScan {
  Lod lod;
  std::size_t points = 0, dropped = 0;  // read from the file (dropped: NaN or infinite)
  Placement placement;
  ColorUse color;
  bool from_cache = false;
  std::string cache_path;
  std::string cache_note;  // why the cache was not used, when it was not ("" when it was, or new)
  StageTimer stages;       // "bounds", "cells", "sums", "cache write" (a build); "cache read"
};

// The level of detail of `path` for display d: read from the cache, or built out of core and
// cached. Errors: the file's (unreadable, malformed, ASCII PLY, not PLY), one whose colour
// mode is not rgb, one sampled too sparsely for a level of detail (lod_view.h
// needs_point_radii's rule: render it without --lod-cache), and an unwritable cache folder.
// A damaged cache file is rebuilt (cache_note says so).
StatusOr<LargeScan> open_large_scan(const std::string& path, const Display& d, const LargeScanOptions& options);

}  // namespace px
