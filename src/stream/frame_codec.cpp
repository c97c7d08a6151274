#include "stream/frame_codec.h"

#include <string>

#include "io/draco.h"

namespace px {

StatusOr<std::vector<char>> encode_frame(const PointCloud& cloud, std::uint64_t sequence, const FrameEncoding& e) {
  if (cloud.size() > kMaxFramePoints)
    return Status::error("frame " + std::to_string(sequence) + ": " + std::to_string(cloud.size()) +
                         " points is over a frame's limit of " + std::to_string(kMaxFramePoints));
  DracoEncoding d;
  d.quant_bits = e.quant_bits;
  d.speed = e.speed;
  d.radius = true;
  d.radius_bits = e.radius_bits;
  PX_ASSIGN_OR_RETURN(const std::vector<char> payload, encode_draco(cloud, d, "frame " + std::to_string(sequence)));
  FrameHeader h;
  h.sequence = sequence;
  h.send_time_us = now_us();
  h.point_count = std::uint32_t(cloud.size());
  return make_frame_message(h, payload);
}

StatusOr<DecodedFrame> decode_frame(std::span<const char> message, std::size_t max_payload_bytes) {
  PX_ASSIGN_OR_RETURN(const FrameView v, parse_frame_message(message, max_payload_bytes));
  const std::string name = "frame " + std::to_string(v.header.sequence);
  PX_ASSIGN_OR_RETURN(PointCloud cloud, parse_draco(v.payload, name, v.header.point_count));
  if (cloud.size() + cloud.dropped != v.header.point_count)
    return Status::error(name + ": decoded " + std::to_string(cloud.size() + cloud.dropped) + " points, header says " +
                         std::to_string(v.header.point_count));
  return DecodedFrame{v.header, std::move(cloud)};
}

}  // namespace px
