// The stream's message format, codec, publisher and subscriber, on loopback with real
// ZeroMQ and real Draco. No test times anything: every wait is for an event, with a generous
// deadline, so a loaded machine makes them slower, never wrong.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <random>
#include <thread>

#include <unistd.h>

#include "stream/frame_codec.h"
#include "stream/frame_message.h"
#include "stream/publisher.h"
#include "stream/stream_source.h"
#include "stream/subscriber.h"

#include "stream/loopback.h"

namespace px {
namespace {

using namespace loopback;
using namespace std::chrono_literals;

// The CRC rewritten after a field was changed on purpose, so that the field's own check is
// what must reject the message.
void fix_crc(std::vector<char>& m) {
  const std::span<const char> all(m);
  const std::uint32_t crc = crc32_of(all.subspan(kFrameHeaderBytes), crc32_of(all.first(36)));
  for (int i = 0; i < 4; ++i) m[36 + i] = char(std::uint8_t(crc >> (8 * i)));
}
void put_u32(std::vector<char>& m, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) m[at + i] = char(std::uint8_t(v >> (8 * i)));
}

// --- The message on its own ---

TEST(FrameMessage, Crc32IsZlibsIso3309) {
  const char check[] = "123456789";  // the standard check value of CRC-32
  EXPECT_EQ(crc32_of(std::span<const char>(check, 9)), 0xCBF43926u);
}

TEST(FrameMessage, HeaderRoundTrip) {
  const FrameHeader h = round_trip_header();
  const std::vector<char> m = make_frame_message(h, std::span<const char>(kRoundTripPayload, 16));
  ASSERT_EQ(m.size(), kFrameHeaderBytes + 16);
  EXPECT_EQ(std::memcmp(m.data(), "PXF1", 4), 0);
  EXPECT_EQ(m[8], 0x08);  // little-endian: the sequence's lowest byte first
  EXPECT_EQ(m[15], 0x01);
  StatusOr<FrameView> v = parse_frame_message(m, 1 << 20);
  ASSERT_TRUE(v.ok()) << v.status().message();
  EXPECT_EQ(v.value().header.sequence, h.sequence);
  EXPECT_EQ(v.value().header.send_time_us, h.send_time_us);
  EXPECT_EQ(v.value().header.point_count, 3u);
  EXPECT_EQ(v.value().header.payload_bytes, 16u);
  EXPECT_EQ(std::string(v.value().payload.data(), 16), "0123456789abcdef");
}

TEST(FrameMessage, EveryPrefixIsRejected) {
  const std::vector<char> m = good_message(50, 1);
  for (std::size_t n = 0; n < m.size(); ++n)
    EXPECT_FALSE(decode_frame(std::span<const char>(m.data(), n), 1 << 20).ok()) << n << " bytes";
  EXPECT_TRUE(decode_frame(m, 1 << 20).ok());
}

TEST(FrameMessage, EveryHeaderBitFlipIsRejected) {
  const std::vector<char> m = good_message(50, 1);
  for (std::size_t bit = 0; bit < 8 * kFrameHeaderBytes; ++bit) {
    std::vector<char> b = m;
    b[bit / 8] = char(b[bit / 8] ^ (1 << (bit % 8)));
    EXPECT_FALSE(parse_frame_message(b, 1 << 20).ok()) << "bit " << bit;
  }
}

TEST(FrameMessage, PayloadBitFlipsAreRejectedByTheCrc) {
  const std::vector<char> m = good_message(200, 1);
  std::mt19937 rng(15);
  for (int k = 0; k < 200; ++k) {
    std::vector<char> b = m;
    const std::size_t bit = 8 * kFrameHeaderBytes + rng() % (8 * (m.size() - kFrameHeaderBytes));
    b[bit / 8] = char(b[bit / 8] ^ (1 << (bit % 8)));
    StatusOr<DecodedFrame> d = decode_frame(b, 1 << 20);
    ASSERT_FALSE(d.ok()) << "bit " << bit;
    EXPECT_NE(d.status().message().find("CRC"), std::string::npos) << d.status().message();
  }
}

TEST(FrameMessage, EachBadFieldIsNamed) {
  const std::vector<char> good = good_message(50, 1);
  const auto message = [&](std::vector<char> m) {
    StatusOr<FrameView> v = parse_frame_message(m, 1 << 20);
    return v.ok() ? std::string("accepted") : v.status().message();
  };
  std::vector<char> m = good;
  m[0] = 'Q';
  fix_crc(m);
  EXPECT_NE(message(m).find("magic"), std::string::npos) << message(m);
  m = good;
  m[4] = 3;  // version 3 (2 is a chunk's: its header is longer)
  fix_crc(m);
  EXPECT_NE(message(m).find("version 3"), std::string::npos) << message(m);
  m = good;
  put_u32(m, 32, 4);  // a flag this reader does not know
  fix_crc(m);
  EXPECT_NE(message(m).find("flags"), std::string::npos) << message(m);
  EXPECT_NE(message({}).find("empty"), std::string::npos);
  // Oversized: the payload is over the subscriber's limit (--max-frame-mb).
  StatusOr<FrameView> small = parse_frame_message(good, 16);
  ASSERT_FALSE(small.ok());
  EXPECT_NE(small.status().message().find("over the limit"), std::string::npos) << small.status().message();
}

TEST(FrameMessage, CountsAreCheckedAgainstTheBytesBeforeDecoding) {
  const std::vector<char> good = good_message(50, 1);
  const std::size_t payload = good.size() - kFrameHeaderBytes;
  std::vector<char> m = good;
  put_u32(m, 24, 1000000000);  // a billion points in a few hundred bytes
  fix_crc(m);
  EXPECT_FALSE(decode_frame(m, 1 << 20).ok());
  m = good;
  put_u32(m, 24, std::uint32_t(kMaxPointsPerPayloadByte * payload + 1));
  fix_crc(m);
  EXPECT_NE(decode_frame(m, 1 << 20).status().message().find("cannot fit"), std::string::npos);
  // A count the bytes allow but Draco's header contradicts: refused before libdraco decodes.
  m = good;
  put_u32(m, 24, 51);
  fix_crc(m);
  StatusOr<DecodedFrame> d = decode_frame(m, 1 << 20);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("not the 51 declared"), std::string::npos) << d.status().message();
  // payload_bytes must be what follows the header.
  m = good;
  put_u32(m, 28, std::uint32_t(payload + 1));
  fix_crc(m);
  EXPECT_NE(decode_frame(m, 1 << 20).status().message().find("payload_bytes"), std::string::npos);
}

TEST(FrameMessage, RandomBytesAreRejected) {
  std::mt19937 rng(1515);
  for (int k = 0; k < 2000; ++k) {
    std::vector<char> m(rng() % 300);
    for (char& c : m) c = char(rng());
    if (k % 2 && m.size() >= 8) {  // half of them look like frames up to the version
      std::memcpy(m.data(), "PXF1", 4);
      m[4] = 1, m[5] = 0, m[6] = 40, m[7] = 0;
    }
    EXPECT_FALSE(parse_frame_message(m, 1 << 20).ok());
  }
}

TEST(FrameCodec, RoundTripKeepsOrderColourAndRadiusWithinTheStep) {
  PointCloud in = cloud_of(1000);
  for (std::size_t i = 0; i < in.size(); ++i) in.radius[i] = 0.001f + 0.001f * float(i % 10) / 9.0f;
  FrameEncoding e;
  e.quant_bits = 12;
  const std::vector<char> m = encode_frame(in, 7, e).value();
  StatusOr<DecodedFrame> d = decode_frame(m, m.size());
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d.value().header.sequence, 7u);
  const PointCloud& out = d.value().cloud;
  ASSERT_EQ(out.size(), in.size());
  ASSERT_EQ(out.color.size(), in.size());
  ASSERT_EQ(out.radius.size(), in.size());
  // Draco's step: the largest extent (0.1 m, x and y) over 2^12 - 1; half of it at most.
  const double half_step = 0.1 / 4095.0 / 2.0 + 1e-6;
  const double radius_half_step = 0.001 / 255.0 / 2.0 + 1e-7;
  for (std::size_t i = 0; i < in.size(); ++i) {
    EXPECT_NEAR(out.origin[0] + out.x[i], in.x[i], half_step) << i;
    EXPECT_NEAR(out.origin[1] + out.y[i], in.y[i], half_step) << i;
    EXPECT_NEAR(out.origin[2] + out.z[i], in.z[i], half_step) << i;
    EXPECT_EQ(out.color[i] & 0xffffff, in.color[i] & 0xffffff) << i;
    EXPECT_NEAR(out.radius[i], in.radius[i], radius_half_step) << i;
  }
}

// --- On loopback ---

TEST(StreamLoopback, BadMessagesAreCountedAndTheLastGoodFrameKept) {
  std::unique_ptr<Publisher> pub = publisher();
  ASSERT_TRUE(pub);
  StatusOr<std::unique_ptr<StreamSource>> opened = open_stream_source(source_options(pub->endpoint()));
  ASSERT_TRUE(opened.ok()) << opened.status().message();
  StreamSource& source = *opened.value();
  StageTimer timer;
  std::uint64_t next = 0;
  {
    Repeater r(*pub, 300);
    StatusOr<PointCloud> first = source.load(0, timer);
    ASSERT_TRUE(first.ok()) << first.status().message();
    EXPECT_EQ(first.value().size(), 300u);
    next = r.next_sequence();
  }
  // Each bad message once, waiting until the subscriber has taken it off the socket.
  const std::vector<char> good = good_message(300, next);
  std::vector<std::vector<char>> bad;
  bad.push_back(std::vector<char>(good.begin(), good.begin() + std::ptrdiff_t(good.size() / 2)));  // truncated
  bad.push_back(good);
  bad.back()[9] ^= 0x10;  // a header bit (the sequence)
  bad.push_back(good);
  bad.back()[good.size() - 3] ^= 0x01;  // a payload bit
  bad.push_back({});  // empty
  bad.push_back(good);
  bad.back()[1] = 'Y';  // wrong magic
  fix_crc(bad.back());
  bad.push_back(good);
  bad.back()[4] = 9;  // wrong version
  fix_crc(bad.back());
  std::mt19937 rng(7);
  bad.push_back(std::vector<char>(777));
  for (char& c : bad.back()) c = char(rng());  // random bytes
  std::vector<char> lying = good;               // a frame larger than --max-frame-mb in its header
  put_u32(lying, 24, 1000000000);
  fix_crc(lying);
  bad.push_back(lying);
  // PUB drops a message past the high-water mark (frames of the repeater may still be on
  // their way): each bad message is sent again every 2 s until it has been counted.
  for (const std::vector<char>& m : bad) {
    const std::uint64_t before = source.stats().corrupt;
    const auto end = std::chrono::steady_clock::now() + kDeadline;
    bool counted = false;
    while (!counted && std::chrono::steady_clock::now() < end) {
      ASSERT_TRUE(pub->send(m).ok());
      const auto retry = std::chrono::steady_clock::now() + 2s;
      while (!(counted = source.stats().corrupt > before) && std::chrono::steady_clock::now() < retry)
        std::this_thread::sleep_for(5ms);
    }
    ASSERT_TRUE(counted) << "message " << (&m - bad.data());
  }
  StreamStats s = source.stats();
  EXPECT_GE(s.corrupt, bad.size()) << s.last_error;
  EXPECT_EQ(s.messages, s.received + s.corrupt);  // every message good or counted as corrupt
  // Nothing good came after them: the source gives the last good frame again, counted as a
  // stall (once the repeater's last frames, if any were still on their way, are taken).
  StatusOr<PointCloud> kept = Status::error("not loaded");
  for (int k = 0; k < 20 && source.stalls() == 0; ++k) kept = source.load(1, timer);
  ASSERT_TRUE(kept.ok()) << kept.status().message();
  EXPECT_EQ(kept.value().size(), 300u);
  EXPECT_EQ(source.stalls(), 1u);
  const std::uint64_t corrupt = source.stats().corrupt;
  // And a good frame after them is rendered.
  Repeater r(*pub, 400, next + 1);
  StatusOr<PointCloud> after = source.load(2, timer);
  ASSERT_TRUE(after.ok()) << after.status().message();
  EXPECT_EQ(after.value().size(), 400u);
  EXPECT_EQ(source.stats().corrupt, corrupt);
}

// A message whose header and CRC are good but whose Draco payload is not passes every check
// before the decoder: the decoder counts it corrupt (not received), and the last good frame
// stays the one rendered.
TEST(StreamLoopback, AGoodHeaderOverBadDracoIsCorruptAndTheLastGoodFrameKept) {
  std::unique_ptr<Publisher> pub = publisher();
  ASSERT_TRUE(pub);
  StatusOr<std::unique_ptr<StreamSource>> opened = open_stream_source(source_options(pub->endpoint()));
  ASSERT_TRUE(opened.ok()) << opened.status().message();
  StreamSource& source = *opened.value();
  StageTimer timer;
  std::uint64_t next = 0;
  PointCloud first;
  {
    Repeater r(*pub, 300);
    StatusOr<PointCloud> got = source.load(0, timer);
    ASSERT_TRUE(got.ok()) << got.status().message();
    first = std::move(got).value();
    next = r.next_sequence();
  }
  // The repeater's last frames, if any were still on their way, taken: then a stall.
  for (int k = 0; k < 20 && source.stalls() == 0; ++k) ASSERT_TRUE(source.load(1, timer).ok());
  ASSERT_EQ(source.stalls(), 1u);
  const std::vector<char> good = good_message(300, next);
  const std::size_t payload = good.size() - kFrameHeaderBytes;
  std::vector<std::vector<char>> bad;
  bad.push_back(good);
  bad.back()[kFrameHeaderBytes] = 'X';  // "DRACO" -> "XRACO"
  fix_crc(bad.back());
  bad.push_back(std::vector<char>(good.begin(), good.begin() + std::ptrdiff_t(kFrameHeaderBytes + payload / 2)));  // Draco cut
  put_u32(bad.back(), 28, std::uint32_t(payload / 2));
  fix_crc(bad.back());
  for (const std::vector<char>& m : bad) {
    const std::size_t i = std::size_t(&m - bad.data());
    ASSERT_TRUE(parse_frame_message(m, 1 << 20).ok()) << i << ": the header and CRC are good";
    ASSERT_FALSE(decode_frame(m, 1 << 20).ok()) << i << ": the Draco payload is not";
    const StreamStats before = source.stats();
    const auto end = std::chrono::steady_clock::now() + kDeadline;
    bool counted = false;
    while (!counted && std::chrono::steady_clock::now() < end) {  // sent again every 2 s until counted (PUB may drop it)
      ASSERT_TRUE(pub->send(m).ok());
      const auto retry = std::chrono::steady_clock::now() + 2s;
      while (!(counted = source.stats().corrupt > before.corrupt) && std::chrono::steady_clock::now() < retry)
        std::this_thread::sleep_for(5ms);
    }
    ASSERT_TRUE(counted) << i;
    const StreamStats s = source.stats();
    // Every message taken since was this one, each counted corrupt by the decoder: received
    // on its good header, then taken back; nothing decoded.
    EXPECT_GE(s.messages, before.messages + 1) << i;
    EXPECT_EQ(s.corrupt - before.corrupt, s.messages - before.messages) << i;
    EXPECT_EQ(s.received, before.received) << i;
    EXPECT_EQ(s.decoded, before.decoded) << i;
    EXPECT_EQ(s.messages, s.received + s.corrupt) << i;
    EXPECT_NE(s.last_error.find("frame " + std::to_string(next) + ": "), std::string::npos) << s.last_error;
    EXPECT_NE(s.last_error.find("Draco"), std::string::npos) << s.last_error;
    // The source renders the last good frame again.
    StatusOr<PointCloud> kept = source.load(2 + i, timer);
    ASSERT_TRUE(kept.ok()) << kept.status().message();
    EXPECT_EQ(source.stalls(), 2u + i);
    EXPECT_EQ(kept.value().x, first.x) << i;
    EXPECT_EQ(kept.value().color, first.color) << i;
  }
}

TEST(StreamLoopback, AMessageOverZeroMqsLimitDropsThePeerNotTheSubscriber) {
  std::unique_ptr<Publisher> pub = publisher();
  ASSERT_TRUE(pub);
  SubscriberOptions o;
  o.max_frame_bytes = 4096;
  StatusOr<std::unique_ptr<Subscriber>> sub = Subscriber::connect(pub->endpoint(), o);
  ASSERT_TRUE(sub.ok());
  std::uint64_t gen = 0;
  {
    Repeater r(*pub, 100);
    std::optional<Subscriber::Frame> f = sub.value()->take_newer(0, kDeadline);
    ASSERT_TRUE(f);
    gen = f->generation;
  }
  const std::vector<char> big = good_message(20000, 1000);  // well over 4096 bytes
  ASSERT_GT(big.size(), 4096u + kFrameHeaderBytes);
  ASSERT_TRUE(pub->send(big).ok());
  ASSERT_TRUE(wait_until([&] { return sub.value()->stats().disconnects >= 1; }));
  // It reconnects, and frames come again.
  Repeater r(*pub, 100, 2000);
  std::optional<Subscriber::Frame> f = sub.value()->take_newer(gen, kDeadline);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->cloud.size(), 100u);
  // The monitor's event for the new connection may come after the frame does.
  EXPECT_TRUE(wait_until([&] { return sub.value()->stats().connects >= 2; }));
}

TEST(StreamLoopback, NoPublisherIsAnErrorAfterTheTimeout) {
  std::string endpoint;
  {
    std::unique_ptr<Publisher> pub = publisher();  // a free port, closed again
    ASSERT_TRUE(pub);
    endpoint = pub->endpoint();
  }
  StreamSourceOptions o = source_options(endpoint);
  o.connect_timeout_s = 0.3;
  StatusOr<std::unique_ptr<StreamSource>> source = open_stream_source(o);
  ASSERT_TRUE(source.ok());
  StageTimer timer;
  StatusOr<PointCloud> f = source.value()->load(0, timer);
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.status().message().find("no frame within 0.3 s"), std::string::npos) << f.status().message();
  EXPECT_EQ(f.status().message().find('\n'), std::string::npos);
}

TEST(StreamLoopback, MalformedEndpointsAreErrors) {
  EXPECT_FALSE(Subscriber::connect("tcp://").ok());
  EXPECT_FALSE(Subscriber::connect("nonsense").ok());
  EXPECT_FALSE(Publisher::bind("tcp://127.0.0.1:notaport").ok());
}

TEST(StreamLoopback, ARestartedPublisherIsPickedUp) {
  std::unique_ptr<Publisher> pub = publisher();
  ASSERT_TRUE(pub);
  const std::string endpoint = pub->endpoint();
  StatusOr<std::unique_ptr<Subscriber>> sub = Subscriber::connect(endpoint);
  ASSERT_TRUE(sub.ok());
  std::uint64_t gen = 0;
  {
    Repeater r(*pub, 100, 50);
    std::optional<Subscriber::Frame> f = sub.value()->take_newer(0, kDeadline);
    ASSERT_TRUE(f);
    gen = f->generation;
  }
  pub.reset();  // killed
  std::string why;
  ASSERT_TRUE(wait_until([&] {  // the same endpoint again (the port may take a moment to free)
    StatusOr<std::unique_ptr<Publisher>> p = Publisher::bind(endpoint);
    if (p.ok()) pub = std::move(p).value();
    else why = p.status().message();
    return pub != nullptr;
  })) << why;
  Repeater r(*pub, 200, 0);  // a new run: its sequence starts over
  std::optional<Subscriber::Frame> f = sub.value()->take_newer(gen, kDeadline);
  while (f && f->cloud.size() != 200u) f = sub.value()->take_newer(f->generation, kDeadline);
  ASSERT_TRUE(f);
  const StreamStats s = sub.value()->stats();
  EXPECT_GE(s.restarts, 1u);
  EXPECT_TRUE(wait_until([&] { return sub.value()->stats().disconnects >= 1; }));
  EXPECT_EQ(s.corrupt, 0u);
}

TEST(StreamLoopback, ASlowConsumerGetsTheNewestFrameNotAQueue) {
  std::unique_ptr<Publisher> pub = publisher();
  ASSERT_TRUE(pub);
  StatusOr<std::unique_ptr<Subscriber>> sub = Subscriber::connect(pub->endpoint());
  ASSERT_TRUE(sub.ok());
  std::uint64_t gen = 0, next = 0;
  {
    Repeater r(*pub, 100);
    std::optional<Subscriber::Frame> f = sub.value()->take_newer(0, kDeadline);
    ASSERT_TRUE(f);
    gen = f->generation;
    next = r.next_sequence();
  }
  // A burst of 100 frames while the consumer is busy elsewhere; then frames go on, and the
  // consumer comes back once the subscriber has decoded one sent after the burst.
  const std::uint64_t burst_end = next + 100;
  for (std::uint64_t s = next; s < burst_end; ++s) ASSERT_TRUE(pub->send(good_message(100, s)).ok());
  Repeater r(*pub, 100, burst_end);
  ASSERT_TRUE(wait_until([&] { return sub.value()->stats().last_sequence >= burst_end; }));
  std::optional<Subscriber::Frame> f = sub.value()->take_newer(gen, kDeadline);
  ASSERT_TRUE(f);
  r.stop();
  // It gets a frame from after the burst, not the burst's first: every frame of the burst
  // was superseded unseen, or never queued (a gap in the sequence: ZeroMQ's high-water mark).
  EXPECT_GE(f->header.sequence, burst_end);
  const StreamStats s = sub.value()->stats();
  EXPECT_EQ(s.taken, 2u);
  EXPECT_GE(s.superseded + s.dropped, 100u);
  EXPECT_EQ(s.corrupt, 0u);
  EXPECT_EQ(s.restarts, 0u);
}

// Resident memory, KiB (/proc/self/statm's resident pages).
long resident_kib() {
  long pages = 0, resident = 0;
  if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return resident * (::sysconf(_SC_PAGESIZE) / 1024);
}

// 10,000 frames through one subscriber taken by a consumer as fast as it goes: every frame
// accounted for (received or dropped at the high-water mark), none corrupt, and resident
// memory flat from the first thousand frames on: less than 1 MiB more (the rings of latency
// and decode samples, 2 x 8 bytes a frame, may grow; keeping the 600-byte messages would
// take 5 MB). Under AddressSanitizer, whose
// quarantine holds freed memory, only the counts are checked.
TEST(StreamLoopback, ASoakOfTenThousandFramesKeepsMemoryFlat) {
  std::unique_ptr<Publisher> pub = publisher();
  ASSERT_TRUE(pub);
  StatusOr<std::unique_ptr<Subscriber>> sub = Subscriber::connect(pub->endpoint());
  ASSERT_TRUE(sub.ok());
  std::uint64_t first = 0;
  {
    Repeater r(*pub, 200);  // until connected: PUB drops what is sent before
    ASSERT_TRUE(sub.value()->take_newer(0, kDeadline));
    first = r.next_sequence();
  }
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> taken{0};
  std::thread consumer([&] {
    std::uint64_t gen = 0;
    while (!stop)
      if (std::optional<Subscriber::Frame> f = sub.value()->take_newer(gen, 20ms)) {
        gen = f->generation;
        ++taken;
      }
  });
  constexpr std::uint64_t kFrames = 10000;
  long at_1000 = 0;
  for (std::uint64_t k = 0; k < kFrames; ++k) {
    ASSERT_TRUE(pub->send(good_message(200, first + k)).ok());
    std::this_thread::sleep_for(200us);
    if (k == 1000) at_1000 = resident_kib();
  }
  // Frames after the soak until one arrives: any of the soak's lost at the high-water mark
  // then show as a gap before it.
  const std::uint64_t after = first + kFrames;
  bool done = false;
  {
    Repeater r(*pub, 200, after);
    done = wait_until([&] { return sub.value()->stats().last_sequence >= after; });
  }
  stop = true;
  consumer.join();
  const long at_end = resident_kib();
  const StreamStats s = sub.value()->stats();
  EXPECT_TRUE(done) << "no frame after the soak arrived; last decoded " << s.last_sequence;
  EXPECT_EQ(s.corrupt, 0u);
  EXPECT_GE(s.received + s.dropped, kFrames);
  EXPECT_GT(taken.load(), kFrames / 10);
#ifndef __SANITIZE_ADDRESS__
  EXPECT_LT(at_end - at_1000, 1024) << "resident memory grew from " << at_1000 << " KiB to " << at_end << " KiB";
#endif
  std::printf("soak: %llu frames received, %llu dropped, %llu taken; resident %ld -> %ld KiB\n",
              (unsigned long long)s.received, (unsigned long long)s.dropped, (unsigned long long)taken.load(), at_1000, at_end);
}

TEST(StreamLoopback, FourSubscribersAtOnce) {
  std::unique_ptr<Publisher> pub = publisher();
  ASSERT_TRUE(pub);
  std::vector<std::unique_ptr<Subscriber>> subs;
  for (int i = 0; i < 4; ++i) {
    StatusOr<std::unique_ptr<Subscriber>> s = Subscriber::connect(pub->endpoint());
    ASSERT_TRUE(s.ok());
    subs.push_back(std::move(s).value());
  }
  Repeater r(*pub, 250, 0, 30ms);
  std::vector<std::thread> consumers;
  std::vector<int> frames(4, 0);
  for (int i = 0; i < 4; ++i)
    consumers.emplace_back([&, i] {
      std::uint64_t gen = 0;
      for (int k = 0; k < 5; ++k) {
        std::optional<Subscriber::Frame> f = subs[i]->take_newer(gen, kDeadline);
        if (!f || f->cloud.size() != 250u) return;
        gen = f->generation;
        ++frames[i];
      }
    });
  for (std::thread& t : consumers) t.join();
  for (int i = 0; i < 4; ++i) {
    const StreamStats s = subs[i]->stats();
    EXPECT_EQ(frames[i], 5) << "subscriber " << i;
    EXPECT_EQ(s.corrupt, 0u);
    // Every subscriber gets the frames (fan-out): frames shared out among the four would leave
    // each a gap of three after every frame.
    EXPECT_LT(s.dropped, s.received) << "subscriber " << i;
  }
}

}  // namespace
}  // namespace px
