// Timing whole frames of a stream (`parallax bench`): frame and stage times after a warm-up,
// resident memory after every frame, and the floor this machine sets for moving the bytes a
// frame must touch, measured in the same run (docs/performance.md).
#pragma once

#include <cstddef>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/status.h"
#include "render/frame_renderer.h"
#include "source/frame_source.h"

namespace px {

// The resident set after every timed frame: first, last, max, and one sample every `every`
// frames (at most about 100 samples however many frames), to show it does not grow.
struct RssTrack {
  int every = 1;
  double first = 0, last = 0, max = 0;
  std::vector<double> samples;
};

// The floor: the least time one frame can take on this machine, as plain memory copies of the
// bytes it must touch once each: the EIA written, the references read, the splatted points
// read. Median of several runs, single-threaded (a copy of this size is limited by memory
// bandwidth, which one core nearly saturates here; measured, not assumed: the two-thread
// figure is kept too).
struct Floor {
  double ms = 0, ms_two_threads = 0;
  std::size_t eia_bytes = 0, reference_bytes = 0, point_bytes = 0;
};

struct BenchResult {
  std::vector<double> frame_ms;                         // each timed frame, source stages included
  std::map<std::string, std::vector<double>> stage_ms;  // each stage's time in each timed frame
  // Each timed frame's stages summed by where they ran with a backend (a GL frame;
  // device_stage, frame_backend.h): the device's on its own clock, the host's (the source,
  // the level of detail, the pose, the selection, the upload, the backend's tables) on the
  // host's clock around each. (On the CPU every stage is the host's and device_ms is zeros.)
  std::vector<double> device_ms, host_ms;
  // Each timed frame's CPU time on the host's own threads (HostCpuClock: the frame's thread and
  // TBB's workers, not a driver's threads, no wait): the host's own work, which on a device whose
  // driver runs the shaders on the host's cores (llvmpipe) host_ms cannot tell from the waits.
  std::vector<double> host_cpu_ms;
  std::size_t points = 0, points_splatted = 0;          // the last rendered frame's
  std::optional<PrrStats> prr;                          // the last rendered frame's, PRR's (a backend's read once, after the frames)
  // A COPC file whose nodes follow the pose (FrameSource::posed): what the first and the
  // last frame rendered of it, the sets of nodes swapped in after the first (frames whose
  // points changed) and the most nodes and points one frame rendered.
  std::optional<CopcReadStats> copc_first, copc_last;
  std::size_t copc_swaps = 0, copc_nodes_max = 0, copc_points_max = 0;
  std::vector<double> copc_load_ms;  // the loader's time for each set swapped in
  std::vector<double> copc_swap_ms;  // the timed frames that swapped a set in (placed and given a level of detail again)
  RssTrack rss;
  double peak_rss_mb = 0;             // the frames' own peak, before the floor's buffers
  double peak_rss_mb_with_floor = 0;  // after them
  Floor floor;
};

// Renders warmup + frames frames of `frames` with `renderer`, timing each from the source's
// frame to the finished EIA. A still frame after the first (nothing changed) is not rendered
// again: that is the shortcut a still scene on a still display takes. progress: after every
// frame (its number from 1, the total, its milliseconds). pose (optional): the camera's pose
// at frame f (splat.h PointPose: a still cloud seen turning, its level of detail kept), every
// frame rendered under it, and told to a source whose points follow it (FramePlacer::posed:
// a COPC file read on a loader thread, whose newer nodes the frame after they arrive loads).
// The animated default scene is moved on the renderer's device where its backend does that
// (FramePlacer::move_on_device).
StatusOr<BenchResult> bench_frames(FramePlacer& frames, FrameRenderer& renderer, int warmup, int timed,
                                   const std::function<void(int, int, double)>& progress = {},
                                   const std::function<PointPose(int)>& pose = {});

Floor measure_floor(std::size_t eia_bytes, std::size_t reference_bytes, std::size_t point_bytes);
std::string cpu_model();  // /proc/cpuinfo's model name, or "unknown"

}  // namespace px
