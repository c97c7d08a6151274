// What a frame's stages hand back as they go, on either backend: progress, and each finished
// view's colours.
#pragma once

#include <cstddef>
#include <functional>
#include <span>

#include "core/point_cloud.h"
#include "core/progress.h"
#include "display/display.h"

namespace px {

// Progress (core/progress.h) here counts the views finished so far: called from the CPU's
// rendering threads, or by a backend on the calling thread.
// Receives each finished view (L_x * L_y colours, row-major). Called from the CPU's worker
// threads, for different views concurrently, or by a backend on the calling thread.
using ColorSink = std::function<void(ViewId, std::span<const Rgba8> color)>;

}  // namespace px
