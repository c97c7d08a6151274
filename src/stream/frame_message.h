// The stream's frame message: one ZeroMQ message per frame, a fixed 40-byte header and the
// frame's Draco payload behind it. Each message is self-contained (a late joiner renders the
// next one it gets) and checked on its own.
//
// The header, every field little-endian, at these byte offsets:
//    0  magic          4 bytes  "PXF1"
//    4  version        u16      kFrameVersion (1); a reader rejects any other
//    6  header_bytes   u16      40: where the payload starts
//    8  sequence       u64      0, 1, 2, ... per publisher run: a gap is a dropped frame,
//                               a smaller number a restarted publisher
//   16  send_time_us   i64      the publisher's clock (system_clock, microseconds since the
//                               Unix epoch) when it sent the frame: latency across machines
//                               is only as good as their clock sync
//   24  point_count    u32      the frame's points (Draco's header must say the same)
//   28  payload_bytes  u32      the bytes after the header (the message is exactly
//                               header_bytes + payload_bytes long)
//   32  flags          u32      0 (reserved; a reader rejects other bits)
//   36  crc32          u32      CRC-32 (zlib's, ISO 3309) over bytes 0..35 and the payload
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/status.h"

namespace px {

inline constexpr char kFrameMagic[4] = {'P', 'X', 'F', '1'};
inline constexpr std::uint16_t kFrameVersion = 1;
inline constexpr std::size_t kFrameHeaderBytes = 40;
// The most points a frame may declare (the default scene's largest size).
inline constexpr std::uint32_t kMaxFramePoints = 50000000;
// The most points per payload byte a frame may declare: Draco's sequential coder spends at
// least a few bits per point on real data; 32 points a byte (a quarter bit each) leaves room
// for degenerate clouds and bounds what a lying header can make the decoder allocate.
inline constexpr std::uint64_t kMaxPointsPerPayloadByte = 32;

struct FrameHeader {
  std::uint64_t sequence = 0;
  std::int64_t send_time_us = 0;
  std::uint32_t point_count = 0;
  std::uint32_t payload_bytes = 0;
};

// The header followed by the payload, with its CRC: one message. payload.size() must fit u32.
std::vector<char> make_frame_message(FrameHeader header, std::span<const char> payload);

// A message's header and payload (a view into `message`), after checking, in this order:
// length (at least a header), magic, version, header_bytes, flags, payload_bytes against
// the message's length and against max_payload_bytes, the CRC, and point_count against
// kMaxFramePoints and the payload's size. Nothing is allocated. Errors name the field.
struct FrameView {
  FrameHeader header;
  std::span<const char> payload;
};
StatusOr<FrameView> parse_frame_message(std::span<const char> message, std::size_t max_payload_bytes);

// zlib's CRC-32 of the bytes, continuing from `crc` (0 to start).
std::uint32_t crc32_of(std::span<const char> bytes, std::uint32_t crc = 0);

// The current time as send_time_us counts it.
std::int64_t now_us();

}  // namespace px
