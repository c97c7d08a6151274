// A version 2 or 3 frame's chunks (frame_message.h) gathered, as they arrive, into whole frames:
// what the subscriber's receiving thread does with each message that passed its checks.
//
// One frame is assembled at a time (a publisher sends a frame's chunks one after another,
// and ZeroMQ keeps one connection's messages in order): a chunk of another sequence starts
// a new frame, and the one being assembled, if any of its chunks is missing or was refused,
// is given up and counted incomplete. A chunk that does not agree with the frame's first
// chunk (version, chunk_count, frame_points, codec, origin, bounds, send time), comes twice, or takes
// the frame's payloads over max_frame_bytes is refused (counted corrupt by the caller) and
// makes its frame incomplete, as does a whole frame whose chunks' points do not sum to
// frame_points. A version 1 message, or a chunked frame of one chunk, is whole at once.
// Memory: at most one frame's messages (at most max_frame_bytes of payloads).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "stream/frame_codec.h"
#include "stream/frame_message.h"

namespace px {

class FrameAssembler {
 public:
  explicit FrameAssembler(std::size_t max_frame_bytes) : max_frame_bytes_(max_frame_bytes) {}

  struct Added {
    bool started = false;                // the message began a frame (count its sequence)
    bool abandoned = false;              // ... and the frame assembled before it was given up: incomplete
    std::string refused;                 // not empty: why the message was refused (its frame is incomplete)
    std::optional<FrameMessages> whole;  // the frame this message completed, its chunks in chunk order
  };
  // header: parse_frame_message's for `message`.
  Added add(const FrameHeader& header, std::span<const char> message);

 private:
  std::size_t max_frame_bytes_;
  std::optional<FrameHeader> frame_;  // the first chunk's, of the frame being assembled
  std::vector<std::vector<char>> chunks_;
  std::size_t have_ = 0, payload_bytes_ = 0;
  std::uint64_t points_ = 0;
  bool bad_ = false;  // a chunk was refused: the frame can only be given up
};

}  // namespace px
