// The sending end of a stream: a ZeroMQ PUB socket (broker-less fan-out: every subscriber
// connected gets every message it keeps up with). A message sent while no subscriber is
// connected, or past a slow subscriber's queue (the high-water mark), is dropped, never
// queued: a stream of frames has no use for stale ones.
#pragma once

#include <memory>
#include <span>
#include <string>

#include "core/status.h"

namespace px {

class Publisher {
 public:
  // endpoint: "tcp://127.0.0.1:5555" (a loopback address keeps the stream on this machine;
  // "tcp://*:5555" serves every interface), "tcp://127.0.0.1:*" for a free port, or ipc://.
  // The error names the endpoint and why it cannot be bound (in use, malformed).
  static StatusOr<std::unique_ptr<Publisher>> bind(const std::string& endpoint);
  ~Publisher();
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  // Queues one message (copied) for every connected subscriber; never blocks. An error only
  // when the socket fails.
  Status send(std::span<const char> message);
  // The endpoint bound, with the port a "*" got.
  const std::string& endpoint() const { return endpoint_; }

  static constexpr int kSendHighWaterMark = 4;  // messages queued per subscriber

 private:
  struct Impl;
  explicit Publisher(std::unique_ptr<Impl> impl, std::string endpoint);
  std::unique_ptr<Impl> impl_;
  std::string endpoint_;
};

}  // namespace px
