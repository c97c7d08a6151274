#include "stream/serve.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include "lod/lod_view.h"

namespace px {
DisplayLevel display_level(const PointCloud& placed, const DisplayAware& aware, LodBuilder& builder) {
  DisplayLevel out;
  out.cell = finest_useful_cell(placed, aware.display, aware.tolerance_px);
  LodBuildOptions o;
  o.method = LodMethod::Sort;  // the per-frame builder, as the renderer picks it for a stream
  o.finest_cell = out.cell;
  o.keep_input = false;        // only the voxel levels: the finest is what the display shows
  const Lod& lod = builder.build(placed, o);
  out.points = lod.levels.front().points;
  // Draco's step is the largest extent / (2^bits - 1): a step of cell_fraction cells.
  const std::array<float, 3> e = bounds(out.points).extent();
  const double range = std::max({double(e[0]), double(e[1]), double(e[2])});
  const double steps = range / (double(lod.levels.front().cell) * aware.cell_fraction);
  out.quant_bits = std::clamp(int(std::ceil(std::log2(steps + 1.0))), 1, 30);
  return out;
}

Status serve(FramePlacer& frames, Publisher& publisher, const ServeOptions& options,
             const std::function<void(const ServeProgress&)>& progress, const std::atomic<bool>& stop) {
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  const auto period = options.fps > 0 ? std::chrono::duration<double>(1.0 / options.fps) : std::chrono::duration<double>(0);
  LodBuilder builder;
  ServeProgress p;
  for (std::size_t f = 0; (options.frames == 0 || f < options.frames) && !stop.load(); ++f) {
    // Frame f is due at start + f periods; one that is late goes at once (no catching up).
    std::this_thread::sleep_until(start + std::chrono::duration_cast<clock::duration>(period * double(f)));
    auto t = clock::now();
    PX_ASSIGN_OR_RETURN(PlacedFrame* frame, frames.frame(f));
    p.make_ms = ms_since(t);
    const PointCloud* cloud = frame->cloud;
    FrameEncoding e = options.encoding;
    DisplayLevel level;
    p.reduce_ms = 0;
    if (options.display_aware) {
      t = clock::now();
      level = display_level(*cloud, *options.display_aware, builder);
      p.reduce_ms = ms_since(t);
      cloud = &level.points;
      e.quant_bits = level.quant_bits;
    }
    t = clock::now();
    PX_ASSIGN_OR_RETURN(const std::vector<char> message, encode_frame(*cloud, f, e));
    p.encode_ms = ms_since(t);
    PX_RETURN_IF_ERROR(publisher.send(message));
    p.sent = f + 1;
    p.seconds = ms_since(start) / 1000.0;
    p.points = frame->cloud->size();
    p.points_sent = cloud->size();
    p.message_bytes = message.size();
    p.quant_bits = e.quant_bits;
    if (progress) progress(p);
  }
  return ok_status();
}

}  // namespace px
