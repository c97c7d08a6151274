// The stream's frame messages. Version 1: one ZeroMQ message per frame, a fixed 40-byte
// header and the frame's Draco payload behind it. Version 2: a frame split into chunks
// (spatial blocks of its points), one message each, every one with a 100-byte header of its
// own and its payload in one of two codecs (frame_codec.h). Version 3 (what the publisher
// sends): version 2 with each chunk's own bounding box and reach (128 bytes), so that a panel
// can skip the chunks outside its views (chunk_cull.h) without decoding them. Each message is
// checked on its own; each frame is self-contained (a late joiner renders the next whole
// frame it gets).
//
// Version 1's header, every field little-endian, at these byte offsets:
//    0  magic          4 bytes  "PXF1"
//    4  version        u16      1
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
//
// Version 2's header (a chunk): bytes 0..35 as version 1's, but version 2, header_bytes 100
// and point_count the chunk's points; then
//   36  chunk_index    u16      0 .. chunk_count - 1
//   38  chunk_count    u16      the frame's chunks, 1 .. kMaxChunks
//   40  frame_points   u32      the frame's points: the sum of its chunks' point_count
//   44  codec          u8       1 Draco, 2 zstd (PayloadCodec)
//   45  reserved       3 bytes  0
//   48  origin         3 x f64  the frame's origin (metres): a point is origin + its offsets
//   72  bounds_min     3 x f32  the frame's bounding box, offsets from origin; its z range is
//   84  bounds_max     3 x f32  the frame's depth range
//   96  crc32          u32      CRC-32 over bytes 0..95 and the payload
// Version 3's header: bytes 0..95 as version 2's, but version 3 and header_bytes 128; then
//   96  chunk_min      3 x f32  the chunk's points' bounding box, offsets from origin: inside
//  108  chunk_max      3 x f32  the frame's bounds (min <= max)
//  120  chunk_reach    f32      metres (finite, >= 0): every decoded point's splat (its centre
//                               and radius) lies within the box grown by this on every side
//                               (the chunk's largest radius plus the frame's quantisation step)
//  124  crc32          u32      CRC-32 over bytes 0..123 and the payload
// Every chunk carries the frame's fields (frame_points, chunk_count, origin, bounds), so
// the first to arrive, chunk 0 or any other, tells the panel the frame's place and size
// before any point; the chunks of one frame must agree on them, on the version and on
// send_time_us. A version 1 reader checks the version before anything after it and rejects
// a version 2 message in one line ("format version 2 (this reader knows 1)"); a version 2
// reader rejects 3 alike ("format version 3 (this reader knows 1 and 2)").
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/point_cloud.h"
#include "core/status.h"

namespace px {

inline constexpr char kFrameMagic[4] = {'P', 'X', 'F', '1'};
inline constexpr std::uint16_t kFrameVersion = 1;   // make_frame_message's
inline constexpr std::uint16_t kChunkVersion = 3;   // make_chunk_message's
inline constexpr std::uint16_t kChunkVersion2 = 2;  // chunks without their own bounds (still read)
inline constexpr std::size_t kFrameHeaderBytes = 40;
inline constexpr std::size_t kChunkHeaderBytes = 128;
inline constexpr std::size_t kChunkHeaderBytesV2 = 100;
inline constexpr std::size_t kMaxHeaderBytes = kChunkHeaderBytes;
// The most chunks a frame may have: the level of detail's chunk count (lod.h, 16^3).
inline constexpr std::uint16_t kMaxChunks = 4096;
// The most points a frame may declare (the default scene's largest size).
inline constexpr std::uint32_t kMaxFramePoints = 50000000;
// The most points per payload byte a frame may declare: Draco's sequential coder spends at
// least a few bits per point on real data; 32 points a byte (a quarter bit each) leaves room
// for degenerate clouds and bounds what a lying header can make the decoder allocate.
inline constexpr std::uint64_t kMaxPointsPerPayloadByte = 32;

// A version 2 or 3 chunk's payload.
enum class PayloadCodec : std::uint8_t { Draco = 1, Zstd = 2 };
const char* codec_name(PayloadCodec c);  // "draco", "zstd"

struct FrameHeader {
  std::uint16_t version = kFrameVersion;
  std::uint64_t sequence = 0;
  std::int64_t send_time_us = 0;
  std::uint32_t point_count = 0;  // this message's points (version 1: the frame's)
  std::uint32_t payload_bytes = 0;
  // Versions 2 and 3 only (a version 1 message reads as chunk 0 of 1, Draco, frame_points =
  // point_count, no bounds).
  std::uint16_t chunk_index = 0, chunk_count = 1;
  std::uint32_t frame_points = 0;
  PayloadCodec codec = PayloadCodec::Draco;
  std::array<double, 3> origin{0, 0, 0};
  Bounds bounds;
  // Version 3 only: the chunk's own box (offsets from origin) and reach, metres.
  Bounds chunk_bounds;
  float chunk_reach = 0.0f;
  bool has_chunk_bounds() const { return version >= kChunkVersion; }
};

// The header followed by the payload, with its CRC: one message. payload.size() must fit u32.
// make_frame_message writes version 1 (the later versions' fields are ignored),
// make_chunk_message version 3, or version 2 (no chunk bounds) where header.version is 2 (a
// version 2 recording served again).
std::vector<char> make_frame_message(FrameHeader header, std::span<const char> payload);
std::vector<char> make_chunk_message(FrameHeader header, std::span<const char> payload);
// make_chunk_message's message into `out` (resized: its memory kept from message to message).
void make_chunk_message(FrameHeader header, std::span<const char> payload, std::vector<char>& out);

// A message's header and payload (a view into `message`), version 1, 2 or 3, after checking,
// in this order: length (at least a header of its version), magic, version, header_bytes,
// flags, payload_bytes against the message's length and against max_payload_bytes, the CRC,
// and point_count against kMaxFramePoints and the payload's size; for versions 2 and 3 then
// the codec and reserved bytes, chunk_count (1..kMaxChunks), chunk_index, frame_points (at
// least point_count, at most kMaxFramePoints), and origin and bounds (finite, min <= max);
// for version 3 the chunk's box (finite, min <= max, inside the frame's bounds) and reach
// (finite, >= 0). Nothing is allocated. Errors name the field.
struct FrameView {
  FrameHeader header;
  std::span<const char> payload;
};
StatusOr<FrameView> parse_frame_message(std::span<const char> message, std::size_t max_payload_bytes);

// Little-endian fields, as the headers and payloads store them: the low `bytes` (1..8) of v
// at p, and back.
void put_le(char* p, std::uint64_t v, int bytes);
std::uint64_t get_le(const char* p, int bytes);

// zlib's CRC-32 of the bytes, continuing from `crc` (0 to start).
std::uint32_t crc32_of(std::span<const char> bytes, std::uint32_t crc = 0);

// The current time as send_time_us counts it.
std::int64_t now_us();

}  // namespace px
