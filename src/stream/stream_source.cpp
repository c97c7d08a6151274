#include "stream/stream_source.h"

#include <cmath>
#include <cstdio>

#include "stream/frame_codec.h"

namespace px {
namespace {

std::chrono::milliseconds to_ms(double s) { return std::chrono::milliseconds(std::int64_t(std::ceil(s * 1000.0))); }

std::string seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%g s", s);
  return b;
}

}  // namespace

StreamSource::StreamSource(std::unique_ptr<Subscriber> subscriber, const StreamSourceOptions& options, const ColorPolicy& policy)
    : FrameSource(policy), subscriber_(std::move(subscriber)), options_(options) {}

StatusOr<PointCloud> StreamSource::load(std::size_t, StageTimer& timer) {
  const bool first = !last_;
  const double wait_s = first ? options_.connect_timeout_s : options_.stall_timeout_s;
  std::optional<Subscriber::Frame> f =
      timer.time("receive", [&] { return subscriber_->take_newer(generation_, to_ms(wait_s)); });
  PointCloud cloud;
  if (f) {
    generation_ = f->generation;
    last_send_us_ = f->header.send_time_us;
    last_ = std::move(f->messages);
    cloud = std::move(f->cloud);
  } else if (first) {
    const StreamStats s = subscriber_->stats();
    const bool keys = options_.subscriber.curve.has_value();
    // With keys, a connection that never delivers is most often a key the publisher does
    // not take (or a server.pub that is not its): say so, whatever libzmq reported.
    const std::string auth = keys ? "; authentication may be the cause: is the client's server.pub the publisher's, and this "
                                    "client's key in its clients/?"
                                  : "";
    const std::string failed_auth = keys ? auth : "; does the publisher encrypt (CURVE keys)?";
    std::string why =
        s.corrupt > 0      ? std::to_string(s.corrupt) + " message(s) rejected, the last: " + s.last_error
        : s.incomplete > 0 ? std::to_string(s.incomplete) + " frame(s) incomplete (a chunk missing)"
        : s.handshake_failures > 0
            ? std::to_string(s.handshake_failures) + " handshake(s) failed, the last: " + s.last_handshake_error + failed_auth
        : s.connects > 0 && s.received > 0
            ? "connected, " + std::to_string(s.received) + " whole frame(s) received but none decoded"
        : s.connects > 0 && s.messages > 0 ? "connected, " + std::to_string(s.messages) + " message(s) but no whole frame"
        : s.connects > 0                   ? "connected, but nothing was sent" + auth
                                           : "no publisher answered";
    return Status::error(options_.endpoint + ": no frame within " + seconds(wait_s) + " (" + why + ")");
  } else {
    // Stalled: the last good frame again, decoded from its messages (a frame's decoded points
    // are handed on, not kept: the messages are a tenth of their size).
    ++stalls_;
    StatusOr<DecodedFrame> again = timer.time("decode", [&] {
      return decode_frame(*last_, options_.subscriber.max_frame_bytes, culler_ ? culler_->filter() : ChunkFilter());
    });
    if (!again.ok()) return again.status();  // it decoded before: a bug, but still a message
    again_chunks_decoded_ += again.value().chunks_decoded;
    again_chunks_skipped_ += again.value().chunks_skipped;
    again_points_decoded_ += again.value().cloud.size();
    again_points_skipped_ += again.value().points_skipped;
    again_points_ += again.value().header.point_count;
    cloud = std::move(again.value().cloud);
  }
  PX_RETURN_IF_ERROR(complete(cloud, describe(), timer));
  if (drop_for_) {
    // This frame places the stream (FramePlacer's first): the chunks of the next are culled by it.
    if (color_use().up == Axis::Y) {
      const DropFor& d = *drop_for_;
      culler_.emplace(d.display, compute_placement(cloud, d.display, d.fit), d.guard_band);
      subscriber_->set_chunk_filter(culler_->filter());
    }
    drop_for_.reset();
  }
  return cloud;
}

StreamStats StreamSource::stats() const {
  StreamStats s = subscriber_->stats();
  s.chunks_decoded += again_chunks_decoded_;
  s.chunks_skipped += again_chunks_skipped_;
  s.points_decoded += again_points_decoded_;
  s.points_skipped += again_points_skipped_;
  s.points += again_points_;  // (so points_decoded + points_skipped == points still)
  return s;
}

void StreamSource::drop_chunks_outside(const Display& d, FitMode fit, bool guard_band) {
  drop_for_ = DropFor{d, fit, guard_band};
  culler_.reset();
  subscriber_->set_chunk_filter(nullptr);
}

StatusOr<std::unique_ptr<StreamSource>> open_stream_source(const StreamSourceOptions& options, const ColorPolicy& policy) {
  if (!(options.connect_timeout_s > 0)) return Status::error("the connect timeout must be positive");
  PX_ASSIGN_OR_RETURN(std::unique_ptr<Subscriber> sub, Subscriber::connect(options.endpoint, options.subscriber));
  return std::make_unique<StreamSource>(std::move(sub), options, policy);
}

}  // namespace px
