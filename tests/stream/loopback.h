// What the loopback tests of the stream share: frames of n points, a publisher on a free
// port, a repeater that keeps sending (PUB drops what is sent before a subscriber is
// connected), and waits for events with a deadline that only a broken build reaches.
#pragma once

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "stream/frame_codec.h"
#include "stream/publisher.h"
#include "stream/stream_source.h"

namespace px::loopback {

using namespace std::chrono_literals;
constexpr auto kDeadline = 120s;  // for events on loopback; reached only when something is broken

// n points on a 0.1 m square at z = 0.02, coloured by index, radius 1 mm.
inline PointCloud cloud_of(std::size_t n) {
  PointCloud c;
  const std::size_t side = std::size_t(std::ceil(std::sqrt(double(n))));
  for (std::size_t i = 0; i < n; ++i) {
    c.push(float(i % side) * 0.1f / float(side), float(i / side) * 0.1f / float(side), 0.02f);
    c.color.push_back(pack_rgba(std::uint8_t(i), std::uint8_t(i * 7), std::uint8_t(i * 13)));
    c.radius.push_back(0.001f);
  }
  c.has_file_color = true;
  return c;
}

// A header of 3 points whose fields' bytes all differ (the header round trips), and the
// 16-byte payload it goes with.
inline FrameHeader round_trip_header() {
  FrameHeader h;
  h.sequence = 0x0102030405060708ull;
  h.send_time_us = 1765800000123456;
  h.point_count = 3;
  return h;
}
inline constexpr char kRoundTripPayload[] = "0123456789abcdef";

inline std::vector<char> good_message(std::size_t n, std::uint64_t sequence) { return encode_frame(cloud_of(n), sequence, {}).value(); }

inline bool wait_until(const std::function<bool()>& done, std::chrono::milliseconds deadline = kDeadline) {
  const auto end = std::chrono::steady_clock::now() + deadline;
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

// Sends frames of n points, sequence numbers counting up, every period until stopped: a
// subscriber joining at any time gets one (PUB drops what is sent before it is connected).
class Repeater {
 public:
  Repeater(Publisher& p, std::size_t n, std::uint64_t first_sequence = 0, std::chrono::milliseconds period = 10ms)
      : n_(n), sequence_(first_sequence) {
    thread_ = std::thread([this, &p, period] {
      while (!stop_) {
        (void)p.send(good_message(n_, sequence_++));
        std::this_thread::sleep_for(period);
      }
    });
  }
  ~Repeater() { stop(); }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  std::uint64_t next_sequence() const { return sequence_; }

 private:
  std::size_t n_;
  std::atomic<std::uint64_t> sequence_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

inline std::unique_ptr<Publisher> publisher(const std::string& endpoint = "tcp://127.0.0.1:*", const PublisherOptions& options = {}) {
  StatusOr<std::unique_ptr<Publisher>> p = Publisher::bind(endpoint, options);
  EXPECT_TRUE(p.ok()) << p.status().message();
  return p.ok() ? std::move(p).value() : nullptr;
}

inline StreamSourceOptions source_options(const std::string& endpoint) {
  StreamSourceOptions o;
  o.endpoint = endpoint;
  o.connect_timeout_s = double(kDeadline.count());
  o.stall_timeout_s = 0.2;
  o.subscriber.max_frame_bytes = 1 << 20;
  return o;
}

}  // namespace px::loopback
