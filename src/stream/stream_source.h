// The network stream as one more frame source (source/frame_source.h): load(f) is the newest
// frame the subscriber decoded since the last load, so a renderer that falls behind skips
// frames instead of lagging. When the stream stalls, corrupts or stops, the last good frame
// is rendered again (counted as a stall) after waiting stall_timeout for a newer one.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "source/frame_source.h"
#include "stream/chunk_cull.h"
#include "stream/subscriber.h"

namespace px {

struct StreamSourceOptions {
  std::string endpoint;          // --connect tcp://HOST:PORT
  double connect_timeout_s = 10; // --connect-timeout: the first frame must come within it
  double stall_timeout_s = 1;    // later frames: how long to wait for a newer one
  SubscriberOptions subscriber;  // --max-frame-mb, --curve-keys
};

class StreamSource final : public FrameSource {
 public:
  StreamSource(std::unique_ptr<Subscriber> subscriber, const StreamSourceOptions& options, const ColorPolicy& policy);
  std::size_t frame_count() const override { return 0; }
  bool animated() const override { return true; }
  std::string describe() const override { return "stream " + options_.endpoint; }
  // Timed as "receive" (the wait for a frame), "decode" (only when the last good frame is
  // decoded again) and "attributes". The error: no frame at all within connect_timeout.
  StatusOr<PointCloud> load(std::size_t f, StageTimer& timer) override;
  // The publisher's send time of the last frame loaded (a stall's is its frame's).
  double time_s(std::size_t) const override { return double(last_send_us_) / 1e6; }

  // From the next frame loaded on, the chunks outside every view of `d` (a panel's display,
  // or a wall's tile) are not decoded (chunk_cull.h): that frame is placed as FramePlacer
  // places a stream's first frame (compute_placement with `fit`), and the frames after it are
  // culled against the views by that placement. For a renderer whose views are the display's
  // as it stands (no camera pose) and a FramePlacer on `d` and `fit` that places by the first
  // frame it loads; not where the frames are turned to another up axis (--up: nothing dropped).
  // guard_band: the renderer's references carry one (a warping method: chunk_cull.h).
  void drop_chunks_outside(const Display& d, FitMode fit, bool guard_band = true);
  bool dropping() const { return culler_.has_value(); }  // chunks are being dropped

  // The subscriber's, with the frames a stall decoded again (the last good frame, with the
  // chunk filter as it then stands) added to its chunks and points decoded and skipped.
  StreamStats stats() const;
  std::uint64_t stalls() const { return stalls_; }  // loads that got the last good frame again
  bool encrypted() const { return options_.subscriber.curve.has_value(); }  // a CURVE client

 private:
  std::unique_ptr<Subscriber> subscriber_;
  StreamSourceOptions options_;
  std::uint64_t generation_ = 0;
  std::shared_ptr<const std::vector<std::vector<char>>> last_;  // the last good frame's messages
  std::uint64_t stalls_ = 0;
  // The stalls' frames decoded again: their chunks and points decoded and skipped, and their
  // points (stats()).
  std::uint64_t again_chunks_decoded_ = 0, again_chunks_skipped_ = 0, again_points_decoded_ = 0, again_points_skipped_ = 0,
                again_points_ = 0;
  std::int64_t last_send_us_ = 0;
  struct DropFor {
    Display display;
    FitMode fit;
    bool guard_band;
  };
  std::optional<DropFor> drop_for_;  // drop_chunks_outside's, until a frame is placed
  std::optional<ChunkCuller> culler_;
};

// Connects (in the background: this never waits) and returns the source; an error for a
// malformed endpoint or option.
StatusOr<std::unique_ptr<StreamSource>> open_stream_source(const StreamSourceOptions& options, const ColorPolicy& policy = {});

}  // namespace px
