// A point cloud frame as stream messages (frame_message.h) and back.
//
// Version 1: the whole frame in one message, a Draco point cloud (io/draco.h: sequential
// coding, so point order is kept) with position, RGB colour and the splat radius. The panel
// still reads it; `serve --record` and `--pre-encoded` write and send it.
//
// Versions 2 and 3: the frame split into chunks, spatial blocks (split_frame: the cells of a 16^3
// grid over the frame's bounding cube, the level of detail's chunks, in Morton order, cut
// into runs of about chunk_points), each chunk one message, encoded in parallel and decoded
// in parallel. A chunk's payload is one of two codecs:
// - Draco: the chunk's points as version 1 encodes a frame, quantised to the bits that give
//   at most the frame's step (the frame's largest extent / (2^quant_bits - 1)) over the
//   chunk's own extent.
// - zstd: positions quantised to the frame's step in the chunk's frame (from the chunk's
//   bounding box's low corner), delta-coded along the chunk's order (point to point, each
//   axis on its own, zigzag varints), colour (R, G and B planes) and the radius (quantised
//   to radius_bits over its range) delta-coded bytewise, all compressed by zstd. The
//   payload, little-endian:
//      0  chunk_min    3 x f32  the quantisation origin, offsets from the frame's origin
//     12  step         f32      the position step, metres (> 0)
//     16  radius_min   f32      the smallest radius (>= 0)
//     20  radius_step  f32      the radius step (>= 0; 0: every radius is radius_min)
//     24  raw_bytes    u32      the size of what zstd decompresses to (7 to 19 a point)
//     28  zstd_bytes   u32      the zstd frame's size, at 32; zero bytes may follow it (only
//                               so that a chunk never declares more than
//                               kMaxPointsPerPayloadByte points a byte)
//   Decompressed: x, y and z's deltas (n varints each, the first from 0), then R, G, B and
//   the radius (n bytes each, each the difference mod 256 from the point before).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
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
  // Versions 2 and 3 only (encode_chunks).
  PayloadCodec codec = PayloadCodec::Zstd;  // --codec
  int zstd_level = 1;                       // --zstd-level: zstd's -7 (fastest) .. 19
  std::size_t chunk_points = 65536;         // --chunk-points: about this many points a chunk
};

// cloud: non-empty, with colour and radius (a frame source's frame); at most kMaxFramePoints.
// The message is make_frame_message's (version 1, Draco), sent now (send_time_us) as `sequence`.
StatusOr<std::vector<char>> encode_frame(const PointCloud& cloud, std::uint64_t sequence, const FrameEncoding& e);

// A frame's points in chunk order: chunk k is [begin[k], begin[k + 1]) of points, a run of
// the cells of a 16^3 grid over the frame's bounding cube in Morton order (a cell's points
// keep their order), cut at cell boundaries into runs of about chunk_points (at least 1,
// at most kMaxChunks chunks; a cell is never split, so a chunk may hold more).
struct FrameChunks {
  PointCloud points;
  std::vector<std::uint32_t> begin;  // chunks + 1 entries, from 0 to points.size()
  std::size_t size() const { return begin.size() - 1; }
};
FrameChunks split_frame(const PointCloud& cloud, std::size_t chunk_points);
// The same into `out`, whose memory (and this thread's scratch) is kept from frame to frame:
// nothing is allocated once the frames stop growing (the publisher's steady frames).
void split_frame(const PointCloud& cloud, std::size_t chunk_points, FrameChunks& out);

// The chunks as version 3 messages, one a chunk in chunk order, encoded in parallel with
// e.codec and sent now as `sequence`, each with its points' box and its reach (its largest
// radius plus the frame's step). chunks: non-empty ones, with colour and radius.
// The frame's send time (send_time_us, every chunk's) is when its first chunk is sent (its
// message made), as version 1's is when its one message is: a panel's latency runs from the
// frame's first message out, as before, the rest of its encode included.
using FrameMessages = std::vector<std::vector<char>>;
StatusOr<FrameMessages> encode_chunks(const FrameChunks& chunks, std::uint64_t sequence, const FrameEncoding& e);
// The same, each chunk's message handed to `sink` as soon as that chunk is encoded (the
// publisher sends it while the other chunks encode): from the encoding threads, one call at
// a time, in the order the chunks finish (not chunk order). The message is the thread's
// scratch, valid only during the call. The first error (the sink's or an encoder's) stops
// the frame and is returned; the chunks already handed over stay sent. With the zstd codec
// nothing is allocated once the chunks stop growing.
using ChunkSink = std::function<Status(std::span<const char> message)>;
Status encode_chunks(const FrameChunks& chunks, std::uint64_t sequence, const FrameEncoding& e, const ChunkSink& sink);

// Which chunks of a version 3 frame to decode, from each chunk's checked header (its box and
// reach): false skips it, its payload neither decoded nor checked beyond its header and CRC.
// Chunks of versions 1 and 2, which carry no box, are always decoded.
using ChunkFilter = std::function<bool(const FrameHeader& chunk)>;

// A frame's messages back into the frame: each checked (parse_frame_message; max_payload_bytes
// bounds the payloads together, --max-frame-mb), then a version 1 message alone, or the
// chunk_count chunks of one version 2 or 3 frame (in any order: the same version, sequence,
// send time and frame fields, each index once, their points summing to frame_points) decoded
// in parallel (but those `keep` skips), each payload's own header checked against
// point_count before anything is decoded. The cloud has colour and radius as sent
// (has_file_color); a chunked frame's points are in chunk order, its origin the header's.
// header: the first chunk's, point_count and payload_bytes the frame's (every chunk's, the
// skipped ones too); the cloud holds only the decoded chunks' points. A frame with chunks
// skipped is complete: what was skipped lies outside whatever `keep` stands for.
struct DecodedFrame {
  FrameHeader header;
  PointCloud cloud;
  std::size_t chunks_decoded = 0, chunks_skipped = 0;
  std::size_t points_skipped = 0;  // the skipped chunks' (cloud.size() are the decoded ones)
};
StatusOr<DecodedFrame> decode_frame(std::span<const std::vector<char>> messages, std::size_t max_payload_bytes,
                                    const ChunkFilter& keep = nullptr);
// One message: a version 1 frame, or a chunked frame of one chunk.
StatusOr<DecodedFrame> decode_frame(std::span<const char> message, std::size_t max_payload_bytes,
                                    const ChunkFilter& keep = nullptr);

// One chunk of a version 2 or 3 frame (parse_frame_message's view of it) decoded on its own:
// its point_count points as offsets from the frame's origin (the cloud's origin), with colour
// and radius. For a panel that decodes each chunk as it arrives (subscriber.h): the frame's
// chunks are checked against each other by the caller (frame_assembler.h), not here.
StatusOr<PointCloud> decode_chunk(const FrameView& chunk);
// The same into points [at, at + point_count) of `out`, whose arrays hold them already.
Status decode_chunk(const FrameView& chunk, PointCloud& out, std::size_t at);

// The quantisation step a frame of these bounds gets at quant_bits (the largest extent over
// 2^quant_bits - 1, as Draco's), for both codecs.
double frame_step(const Bounds& b, int quant_bits);

}  // namespace px
