// The sending end of a stream: a ZeroMQ PUB socket (broker-less fan-out: every subscriber
// connected gets every message it keeps up with). A message sent while no subscriber is
// connected, or past a slow subscriber's queue (the high-water mark), is dropped, never
// queued: a stream of frames has no use for stale ones.
//
// With CURVE keys (curve_keys.h) the socket is a CURVE server: every connection is encrypted,
// and a ZAP handler (ZeroMQ's RFC 27, a REP socket at inproc://zeromq.zap.01 on a thread of
// the publisher) lets in only clients whose public key is authorized (200) and refuses the
// rest (400). The handler is there for as long as the socket is: bound before it, stopped
// after it is closed.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "core/status.h"
#include "stream/curve_keys.h"

namespace px {

struct PublisherOptions {
  std::optional<CurveServerKeys> curve;  // --curve-keys DIR: encrypt, and let in only these clients
};

// What the ZAP handler decided, since the publisher was bound (CURVE only).
struct AuthStats {
  std::uint64_t accepted = 0, refused = 0;
  std::string last_accepted;  // the name of the last client let in
  std::string last_refused;   // the Z85 public key of the last client refused, and its address
};

class Publisher {
 public:
  // endpoint: "tcp://127.0.0.1:5555" (a loopback address keeps the stream on this machine;
  // "tcp://*:5555" serves every interface), "tcp://127.0.0.1:*" for a free port, or ipc://.
  // The error names the endpoint and why it cannot be bound (in use, malformed), or why
  // CURVE cannot be set up.
  static StatusOr<std::unique_ptr<Publisher>> bind(const std::string& endpoint, const PublisherOptions& options = {});
  ~Publisher();  // closes the socket, then stops and joins the ZAP handler
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  // Queues one message (copied) for every connected subscriber; never blocks. An error only
  // when the socket fails.
  Status send(std::span<const char> message);
  // The endpoint bound, with the port a "*" got.
  const std::string& endpoint() const { return endpoint_; }
  bool encrypted() const;
  AuthStats auth_stats() const;

  // Messages queued per subscriber: 4 frames of 64 chunks (4M points at the default
  // --chunk-points), for a frame's chunks go out in one burst and a queue of 4 messages
  // dropped most of a 16-chunk frame's (measured: no 1M-point frame arrived whole).
  static constexpr int kSendHighWaterMark = 256;

 private:
  struct Impl;
  explicit Publisher(std::unique_ptr<Impl> impl, std::string endpoint);
  std::unique_ptr<Impl> impl_;
  std::string endpoint_;
};

}  // namespace px
