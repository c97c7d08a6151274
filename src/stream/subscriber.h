// The receiving end of a stream: a ZeroMQ SUB socket read by a thread of its own, beside
// whatever consumes the frames (a renderer). That thread drains every message queued, checks
// each (frame_message.h: header and CRC; bad ones are counted and dropped), gathers a version
// 2 frame's chunks (frame_assembler.h: a frame with a chunk missing or refused is counted
// incomplete and never shown, so the panel keeps the last complete frame) and hands the
// newest whole frame to a decoding thread (its chunks decoded in parallel, frame_codec.h;
// when that thread is idle as a chunked frame begins, its chunks are decoded on TBB's
// threads as they arrive, and the decoding thread only waits for the last and joins them),
// which puts it, decoded, in a one-frame slot: the
// latest frame wins, a slow consumer skips stale frames instead of queueing them, receiving
// goes on while a frame decodes (so no stale frames wait in ZeroMQ's queue or the TCP buffers
// behind it), and memory stays bounded (ZeroMQ's receive queue of kReceiveHighWaterMark
// messages of at most max_frame_bytes each, ZMQ_MAXMSGSIZE, plus one message being checked,
// one frame's messages being assembled, one waiting for the decoder, one being decoded, one
// frame decoded and the last good frame's messages; a frame's payloads together are at most
// max_frame_bytes).
//
// The socket reconnects by itself: a publisher that stops and starts again on the same
// endpoint is picked up (its sequence starting over counts as a restart, not a gap).
//
// With CURVE keys (curve_keys.h) the socket is a CURVE client of a publisher with
// --curve-keys: the link is encrypted, and the handshake fails (counted, and retried once a
// second) where the server's public key is not the publisher's, this client's key is not
// authorized there, or only one side uses CURVE.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/point_cloud.h"
#include "core/status.h"
#include "stream/curve_keys.h"
#include "stream/frame_codec.h"
#include "stream/frame_message.h"

namespace px {

struct SubscriberOptions {
  std::size_t max_frame_bytes = std::size_t(256) << 20;  // --max-frame-mb: a frame's payload limit
  std::optional<CurveClientKeys> curve;                   // --curve-keys DIR: a CURVE client
};

// What the subscriber saw, since it connected.
struct StreamStats {
  std::uint64_t messages = 0;    // every message taken off the socket (a chunked frame's: one a chunk)
  std::uint64_t received = 0;    // good whole frames (decoded, or superseded by a newer one before decoding)
  std::uint64_t decoded = 0;     // frames decoded into the slot
  std::uint64_t corrupt = 0;     // messages rejected (header, CRC, a chunk its frame refused, the payload)
  std::uint64_t incomplete = 0;  // frames begun but not shown: a chunk missing, refused or undecodable
  std::uint64_t dropped = 0;     // frames never seen: gaps in the sequence numbers
  std::uint64_t superseded = 0;  // good frames a newer one replaced before the consumer took them
  std::uint64_t taken = 0;       // frames the consumer took
  std::uint64_t restarts = 0;    // the sequence went back: a publisher restarted
  std::uint64_t connects = 0, disconnects = 0;  // TCP connections to the publisher made and lost
  std::uint64_t handshakes = 0;                 // ZMTP handshakes completed (with CURVE: authenticated)
  std::uint64_t handshake_failures = 0;         // refused, or failed (keys, a CURVE mismatch)
  std::string last_handshake_error;             // why the last one failed
  std::uint64_t payload_bytes = 0, points = 0;  // summed over decoded frames (every chunk's)
  // Also summed over decoded frames: the chunks decoded and those the chunk filter skipped
  // (set_chunk_filter), and their points. (StreamSource::stats adds the frames a stall
  // decoded again, to these and to `points`: a panel's report counts every chunk it decoded or dropped.)
  std::uint64_t chunks_decoded = 0, chunks_skipped = 0, points_decoded = 0, points_skipped = 0;
  // Chunks decoded while their frame was still arriving (its chunks are decoded as they come
  // whenever the decoder is idle as the frame begins; otherwise it is decoded once whole).
  std::uint64_t chunks_early = 0;
  std::uint64_t last_sequence = 0;               // the last decoded frame's
  // Per decoded frame, the last kMaxSamples of them (a ring, so a stream that runs for days
  // stays bounded): send time to decoded (the publisher's clock), and the decode itself.
  std::vector<double> latency_ms;
  std::vector<double> decode_ms;
  static constexpr std::size_t kMaxSamples = 65536;
  std::int64_t first_us = 0, last_us = 0;  // when the first and last good frames were decoded
  std::string last_error;          // the last rejected message's reason
};

class Subscriber {
 public:
  // endpoint: the publisher's, "tcp://HOST:PORT" or ipc://. Connecting never waits: ZeroMQ
  // connects (and reconnects) in the background; the error is a malformed endpoint.
  static StatusOr<std::unique_ptr<Subscriber>> connect(const std::string& endpoint, const SubscriberOptions& options = {});
  ~Subscriber();  // stops the thread and closes the socket without lingering
  Subscriber(const Subscriber&) = delete;
  Subscriber& operator=(const Subscriber&) = delete;

  // A frame handed to the consumer: its header, its points (moved out of the slot) and the
  // messages it came from (kept to decode again: the last good frame, should the stream stall).
  struct Frame {
    std::uint64_t generation = 0;  // 1, 2, ... per decoded frame of this subscriber
    FrameHeader header;            // the first chunk's, point_count and payload_bytes the frame's
    PointCloud cloud;
    std::shared_ptr<const std::vector<std::vector<char>>> messages;
  };
  // The newest frame decoded after `generation` (0: any), waiting up to `timeout` for one;
  // nothing if none came.
  std::optional<Frame> take_newer(std::uint64_t generation, std::chrono::milliseconds timeout);

  StreamStats stats() const;
  const std::string& endpoint() const { return endpoint_; }

  // The chunks of the frames decoded from now on that `keep` turns down are not decoded
  // (frame_codec.h ChunkFilter: a panel's chunks outside its views, chunk_cull.h); the frame
  // still counts as decoded, and complete. nullptr decodes every chunk again. Thread-safe.
  void set_chunk_filter(ChunkFilter keep);

  // Messages ZeroMQ queues for this subscriber: one frame of 64 chunks (the receiving thread
  // drains them as they come; a frame's chunks come in a burst).
  static constexpr int kReceiveHighWaterMark = 64;

 private:
  struct Impl;
  Subscriber(std::unique_ptr<Impl> impl, std::string endpoint);
  std::unique_ptr<Impl> impl_;
  std::string endpoint_;
};

}  // namespace px
