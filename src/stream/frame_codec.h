// A point cloud frame as a stream message (frame_message.h) and back: the payload is a
// Draco point cloud (io/draco.h: sequential coding, so point order is kept) with position,
// RGB colour and the splat radius.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/point_cloud.h"
#include "core/status.h"
#include "stream/frame_message.h"

namespace px {

// The encoder's settings, chosen by measurement (docs/streaming.md "Speed against error",
// 200k points of the default scene on the paper display): 12 bits renders an EIA of SSIM
// 0.995 against the unquantized frame (11: 0.990, 14: 0.999) at 22.5 bits a point; speed 10
// encodes fastest and its frames are only 0.5% larger than speed 0's.
struct FrameEncoding {
  int quant_bits = 12;   // POSITION bits over the frame's largest extent, 1..30
  int speed = 10;        // libdraco's 0 (smallest) .. 10 (fastest)
  int radius_bits = 8;   // the radius, over its range
};

// cloud: non-empty, with colour and radius (a frame source's frame); at most kMaxFramePoints.
// The message is make_frame_message's, sent now (send_time_us) as `sequence`.
StatusOr<std::vector<char>> encode_frame(const PointCloud& cloud, std::uint64_t sequence, const FrameEncoding& e);

// A message back into a frame: parse_frame_message's checks, then Draco's header checked
// against point_count before anything is decoded, then the points. max_payload_bytes bounds
// the payload (--max-frame-mb). The cloud has colour and radius as sent (has_file_color).
struct DecodedFrame {
  FrameHeader header;
  PointCloud cloud;
};
StatusOr<DecodedFrame> decode_frame(std::span<const char> message, std::size_t max_payload_bytes);

}  // namespace px
