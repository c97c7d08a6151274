#include "stream/frame_assembler.h"

namespace px {

FrameAssembler::Added FrameAssembler::add(const FrameHeader& h, std::span<const char> message) {
  Added a;
  if (!frame_ || h.sequence != frame_->sequence) {
    a.started = true;
    a.abandoned = frame_.has_value();  // a frame is kept here only while it is unfinished
    frame_.reset();
    chunks_.clear();
    have_ = payload_bytes_ = 0;
    points_ = 0;
    bad_ = false;
    if (h.version == kFrameVersion || h.chunk_count == 1) {
      a.whole = FrameMessages{std::vector<char>(message.begin(), message.end())};
      return a;
    }
    frame_ = h;
    chunks_.resize(h.chunk_count);
  }
  const FrameHeader& f = *frame_;
  const std::string chunk = "frame " + std::to_string(h.sequence) + " chunk " + std::to_string(h.chunk_index);
  if (bad_) {
    a.refused = chunk + ": its frame already has a refused chunk";
    return a;
  }
  if (h.version != f.version || h.send_time_us != f.send_time_us || h.chunk_count != f.chunk_count ||
      h.frame_points != f.frame_points || h.codec != f.codec || h.origin != f.origin || h.bounds.min != f.bounds.min ||
      h.bounds.max != f.bounds.max)
    a.refused = chunk + ": does not agree with the frame's first chunk";
  else if (!chunks_[h.chunk_index].empty()) a.refused = chunk + ": twice";
  else if (payload_bytes_ + h.payload_bytes > max_frame_bytes_)
    a.refused =
        chunk + ": the frame's chunks are over the limit of " + std::to_string(max_frame_bytes_) + " bytes (--max-frame-mb)";
  if (!a.refused.empty()) {
    bad_ = true;
    return a;
  }
  chunks_[h.chunk_index].assign(message.begin(), message.end());
  ++have_;
  payload_bytes_ += h.payload_bytes;
  points_ += h.point_count;
  if (have_ < f.chunk_count) return a;
  if (points_ != f.frame_points) {
    a.refused = chunk + ": the frame's chunks hold " + std::to_string(points_) + " points, frame_points says " +
                std::to_string(f.frame_points);
    bad_ = true;
    return a;
  }
  a.whole = std::move(chunks_);
  frame_.reset();
  chunks_ = {};
  return a;
}

}  // namespace px
