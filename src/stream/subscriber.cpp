#include "stream/subscriber.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

#include <tbb/parallel_for.h>
#include <tbb/task_group.h>
#include <zmq.hpp>

#include "stream/frame_assembler.h"
#include "stream/frame_codec.h"

namespace px {
namespace {

double ms_between(std::int64_t from_us, std::int64_t to_us) { return double(to_us - from_us) / 1000.0; }

// The n-th sample (from 1) into a ring of StreamStats::kMaxSamples.
void sample(std::vector<double>& ring, std::uint64_t n, double v) {
  if (ring.size() < StreamStats::kMaxSamples) ring.push_back(v);
  else ring[(n - 1) % StreamStats::kMaxSamples] = v;
}

// Counts the socket's TCP connections made and lost. ZeroMQ drops a peer that sends a
// message over ZMQ_MAXMSGSIZE as a protocol error, and after a protocol error it does not
// reconnect by itself (libzmq 4.3 session_base_t::engine_error): so every loss is followed
// by connecting again (`lost`).
//
// It also counts the handshakes, where CURVE fails: a refused key (the publisher's ZAP
// handler answers 400), a server key that is not the publisher's (the publisher cannot open
// this client's HELLO and hangs up), one side without CURVE (a mechanism mismatch).
class ConnectionMonitor : public zmq::monitor_t {
 public:
  std::uint64_t connects = 0, disconnects = 0, handshakes = 0, handshake_failures = 0;
  std::string last_handshake_error;
  bool lost = false;
  bool failed_handshake = false;  // since the last loss
  void on_event_connected(const zmq_event_t&, const char*) override { ++connects; }
  void on_event_disconnected(const zmq_event_t&, const char*) override {
    ++disconnects;
    lost = true;
  }
  void on_event_handshake_succeeded(const zmq_event_t&, const char*) override { ++handshakes; }
  void on_event_handshake_failed_auth(const zmq_event_t& e, const char*) override {
    failed("the publisher refused this client's key (ZAP status " + std::to_string(e.value) + ")", true);
  }
  void on_event_handshake_failed_protocol(const zmq_event_t& e, const char*) override {
    if (e.value == ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH) failed("security mismatch: only one side uses CURVE (--curve-keys)", true);
    else if (e.value == ZMQ_PROTOCOL_ERROR_ZMTP_CRYPTOGRAPHIC) failed("CURVE handshake failed: the keys do not match", true);
    else failed("handshake failed: ZMTP protocol error " + std::to_string(e.value), true);
  }
  // The peer hung up mid-handshake: what a wrong server key gets, and (depending on which
  // side reads the other's greeting first) a CURVE mismatch.
  void on_event_handshake_failed_no_detail(const zmq_event_t& e, const char*) override {
    failed(std::string("handshake failed: ") + zmq_strerror(int(e.value)), false);
  }

 private:
  // A specific reason is kept over a later unspecific one, which would say less.
  void failed(std::string why, bool specific) {
    ++handshake_failures;
    failed_handshake = true;
    if (specific || !specific_) last_handshake_error = std::move(why);
    specific_ = specific_ || specific;
  }
  bool specific_ = false;
};

std::atomic<int> monitor_ids{0};

// A chunked frame decoded as its chunks arrive: each chunk the receiving thread accepts
// (frame_assembler.h checked it against the frame's others) is decoded at once on TBB's
// threads. A chunk whose every predecessor has come (the usual case: the publisher sends
// them about in order) is decoded straight into the frame's cloud, at the offset they make;
// one that comes early into a cloud of its own, copied into place by finish(), which waits
// for the last decodes once the frame is whole. The frame's points are thus in chunk order,
// as decode_frame gives them. Chunks the filter turns down are not decoded. The tasks use
// this object's memory: it cancels those not begun and waits for the rest before it goes.
//
// recycled: a superseded frame's cloud (Subscriber::Impl::spare), whose arrays the frame's are
// made of: every point the frame keeps is written by its chunk's decode, so a frame of about
// the same size allocates, zeroes and page-faults nothing, and the superseded one's memory is
// not handed back to the kernel.
class ChunkDecodes {
 public:
  ChunkDecodes(const FrameHeader& first, std::shared_ptr<const ChunkFilter> keep, std::atomic<std::uint64_t>& early,
               PointCloud recycled = {})
      : first_(first), keep_(std::move(keep)), early_(early), chunks_(first.chunk_count) {
    PointCloud& c = cloud_;
    c.origin = first.origin;
    c.has_file_color = true;
    c.x = std::move(recycled.x), c.y = std::move(recycled.y), c.z = std::move(recycled.z);
    c.color = std::move(recycled.color), c.radius = std::move(recycled.radius);
    const std::size_t n = first.frame_points;  // at most: the chunks skipped are cut off at the end
    c.x.resize(n), c.y.resize(n), c.z.resize(n), c.color.resize(n), c.radius.resize(n);
  }
  // A frame given up (or finished): the decodes not begun are cancelled, the others waited for.
  ~ChunkDecodes() {
    tasks_.cancel();
    tasks_.wait();
  }
  ChunkDecodes(const ChunkDecodes&) = delete;
  ChunkDecodes& operator=(const ChunkDecodes&) = delete;
  std::uint64_t sequence() const { return first_.sequence; }

  // A chunk of this frame, accepted (header: parse_frame_message's for message).
  void add(const FrameHeader& h, std::span<const char> message) {
    Chunk& c = chunks_[h.chunk_index];
    payload_bytes_ += h.payload_bytes;
    c.come = true;
    c.points = h.point_count;
    c.skipped = keep_ && *keep_ && h.has_chunk_bounds() && !(*keep_)(h);
    if (!c.skipped) c.message.assign(message.begin(), message.end());
    const bool in_place = h.chunk_index == prefix_;
    if (!c.skipped) decode(h, in_place ? placed_ : kOwnCloud);
    // The chunks come without a gap from 0: each has its offset.
    for (; prefix_ < chunks_.size() && chunks_[prefix_].come; ++prefix_) {
      Chunk& p = chunks_[prefix_];
      if (p.skipped) continue;
      p.at = placed_;
      placed_ += p.points;
    }
  }
  // The frame has come whole (every chunk added).
  void whole() { whole_ = true; }

  StatusOr<DecodedFrame> finish() {
    tasks_.wait();
    DecodedFrame out;
    for (const Chunk& c : chunks_) {
      if (!c.status.ok()) return c.status;
      if (c.skipped) ++out.chunks_skipped;
      else ++out.chunks_decoded;
    }
    // The early ones into place (every chunk has come: each has its offset).
    tbb::parallel_for(std::size_t(0), chunks_.size(), [&](std::size_t k) {
      const Chunk& c = chunks_[k];
      if (c.skipped || c.own.size() == 0) return;
      const auto d = std::ptrdiff_t(c.at);
      std::copy(c.own.x.begin(), c.own.x.end(), cloud_.x.begin() + d);
      std::copy(c.own.y.begin(), c.own.y.end(), cloud_.y.begin() + d);
      std::copy(c.own.z.begin(), c.own.z.end(), cloud_.z.begin() + d);
      std::copy(c.own.color.begin(), c.own.color.end(), cloud_.color.begin() + d);
      std::copy(c.own.radius.begin(), c.own.radius.end(), cloud_.radius.begin() + d);
    });
    cloud_.x.resize(placed_), cloud_.y.resize(placed_), cloud_.z.resize(placed_), cloud_.color.resize(placed_),
        cloud_.radius.resize(placed_);
    out.header = first_;
    out.header.point_count = first_.frame_points;
    out.header.payload_bytes = std::uint32_t(std::min<std::size_t>(payload_bytes_, 0xffffffffu));
    out.points_skipped = first_.frame_points - placed_;
    out.cloud = std::move(cloud_);
    return out;
  }

 private:
  static constexpr std::size_t kOwnCloud = std::size_t(-1);
  struct Chunk {
    bool come = false, skipped = false;
    std::size_t points = 0;
    std::size_t at = 0;       // its offset in the frame's cloud, once every chunk before it has come
    std::vector<char> message;
    PointCloud own;           // decoded here when it came before a chunk ahead of it
    Status status;            // written by its task only
  };
  // Chunk h.chunk_index's decode, into the frame's cloud at `at` or into its own.
  void decode(const FrameHeader& h, std::size_t at) {
    tasks_.run([this, h, at] {
      Chunk& c = chunks_[h.chunk_index];
      const FrameView v{h, std::span<const char>(c.message).subspan(c.message.size() - h.payload_bytes)};
      if (at == kOwnCloud) {
        StatusOr<PointCloud> d = decode_chunk(v);
        if (d.ok()) c.own = std::move(d).value();
        else c.status = d.status();
      } else {
        c.status = decode_chunk(v, cloud_, at);
      }
      if (!whole_.load()) early_.fetch_add(1);
    });
  }
  FrameHeader first_;
  std::shared_ptr<const ChunkFilter> keep_;
  std::atomic<std::uint64_t>& early_;
  std::atomic<bool> whole_{false};
  std::vector<Chunk> chunks_;
  PointCloud cloud_;                 // the frame's: frame_points long until finish()
  std::size_t prefix_ = 0;           // chunks 0 .. prefix_ - 1 have come
  std::size_t placed_ = 0;           // their points decoded (not skipped): the next one's offset
  std::size_t payload_bytes_ = 0;
  tbb::task_group tasks_;
};

}  // namespace

struct Subscriber::Impl {
  SubscriberOptions options;
  std::string endpoint;
  zmq::context_t context{1};
  zmq::socket_t socket{context, zmq::socket_type::sub};
  ConnectionMonitor monitor;
  std::atomic<bool> stop{false};
  std::thread thread, decoder;

  mutable std::mutex mutex;  // guards what follows
  std::condition_variable arrived;
  std::condition_variable queued;     // a message for the decoder, or stop
  // The newest whole frame, not yet decoded, with its chunks' decodes where they were begun
  // as they came (decoding: the decoder is on a frame).
  struct Pending {
    FrameMessages messages;
    std::unique_ptr<ChunkDecodes> early;
  };
  std::optional<Pending> pending;
  bool decoding = false;
  std::atomic<std::uint64_t> chunks_early{0};
  StreamStats stats;
  std::optional<Frame> slot;
  PointCloud spare;  // the last superseded frame's cloud, for the next frame decoded as it comes
  std::uint64_t generation = 0;
  std::optional<std::uint64_t> last_sequence;
  std::shared_ptr<const ChunkFilter> keep;  // set_chunk_filter's

  void run();
  void decode_loop();
  void count_sequence(std::uint64_t s);
  void decode(Pending& f);
};

void Subscriber::Impl::count_sequence(std::uint64_t s) {
  if (last_sequence && s > *last_sequence) stats.dropped += s - *last_sequence - 1;
  else if (last_sequence) ++stats.restarts;  // went back (or repeated): a new publisher run
  last_sequence = s;
}

void Subscriber::Impl::decode(Pending& frame) {
  const auto t0 = std::chrono::steady_clock::now();
  auto messages = std::make_shared<FrameMessages>(std::move(frame.messages));
  std::shared_ptr<const ChunkFilter> filter;
  {
    std::lock_guard lock(mutex);
    filter = keep;
  }
  StatusOr<DecodedFrame> f = frame.early ? frame.early->finish()
                                         : decode_frame(*messages, options.max_frame_bytes, filter ? *filter : ChunkFilter());
  frame.early.reset();
  const std::int64_t now = now_us();
  const double decode_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::lock_guard lock(mutex);
  if (!f.ok()) {
    ++stats.corrupt;
    ++stats.incomplete;
    --stats.received;  // its headers and CRCs were good, a payload not
    stats.last_error = f.status().message();
    return;
  }
  ++stats.decoded;
  stats.payload_bytes += f.value().header.payload_bytes;
  stats.points += f.value().header.point_count;
  stats.chunks_decoded += f.value().chunks_decoded;
  stats.chunks_skipped += f.value().chunks_skipped;
  stats.points_decoded += f.value().cloud.size();
  stats.points_skipped += f.value().points_skipped;
  stats.last_sequence = f.value().header.sequence;
  sample(stats.latency_ms, stats.decoded, ms_between(f.value().header.send_time_us, now));
  sample(stats.decode_ms, stats.decoded, decode_ms);
  if (stats.first_us == 0) stats.first_us = now;
  stats.last_us = now;
  if (slot) {
    ++stats.superseded;
    spare = std::move(slot->cloud);  // (its arrays, for a later frame's: ChunkDecodes)
  }
  slot = Frame{++generation, f.value().header, std::move(f.value().cloud), std::move(messages)};
  arrived.notify_all();
}

void Subscriber::Impl::run() {
  zmq::pollitem_t item{socket.handle(), 0, ZMQ_POLLIN, 0};
  FrameAssembler assembler(options.max_frame_bytes);
  std::unique_ptr<ChunkDecodes> early;  // the frame arriving, its chunks decoded as they come
  std::shared_ptr<const ChunkFilter> early_filter;
  std::optional<std::chrono::steady_clock::time_point> reconnect_at;
  while (!stop.load()) {
    while (monitor.check_event(0)) {}
    if (monitor.lost) {
      monitor.lost = false;
      // A fresh connection in place of the lost one (disconnect fails where ZeroMQ already
      // dropped it; connecting again cannot fail: the endpoint connected before). After a
      // failed handshake, not before a second: the TCP connect succeeds at once, so nothing
      // else would slow a client with the wrong keys.
      try { socket.disconnect(endpoint); } catch (const zmq::error_t&) {}
      reconnect_at = std::chrono::steady_clock::now() + (monitor.failed_handshake ? std::chrono::seconds(1) : std::chrono::seconds(0));
      monitor.failed_handshake = false;
    }
    if (reconnect_at && std::chrono::steady_clock::now() >= *reconnect_at) {
      reconnect_at.reset();
      try { socket.connect(endpoint); } catch (const zmq::error_t&) {}
    }
    {
      std::lock_guard lock(mutex);
      stats.connects = monitor.connects;
      stats.disconnects = monitor.disconnects;
      stats.handshakes = monitor.handshakes;
      stats.handshake_failures = monitor.handshake_failures;
      stats.last_handshake_error = monitor.last_handshake_error;
    }
    // A short poll so that stopping never waits long.
    if (zmq::poll(&item, 1, std::chrono::milliseconds(50)) <= 0) continue;
    // Drain: check every queued message, gather chunks into frames, keep only the newest whole one.
    std::optional<Pending> newest;
    zmq::message_t m;
    while (socket.recv(m, zmq::recv_flags::dontwait)) {
      const std::span<const char> bytes(m.data<char>(), m.size());
      StatusOr<FrameView> v = parse_frame_message(bytes, options.max_frame_bytes);
      FrameAssembler::Added a;
      if (v.ok()) a = assembler.add(v.value().header, bytes);  // outside the lock: it copies the message
      if (v.ok()) {
        // A chunked frame's chunks are decoded as they come, when the decoder has nothing else
        // to do as the frame begins (otherwise the frame is decoded once whole, or superseded).
        const FrameHeader& h = v.value().header;
        if (a.started || (early && early->sequence() != h.sequence)) {
          early.reset();  // a frame given up: waits for its chunks' decodes
          bool idle;
          const bool chunked = h.version != kFrameVersion && h.chunk_count > 1;
          PointCloud recycled;
          {
            std::lock_guard lock(mutex);
            idle = !pending && !decoding && !newest;
            if (idle && !a.whole) early_filter = keep;
            if (idle && !a.whole && chunked) recycled = std::move(spare);
          }
          if (idle && !a.whole && chunked)
            early = std::make_unique<ChunkDecodes>(h, early_filter, chunks_early, std::move(recycled));
        }
        if (early && a.refused.empty() && early->sequence() == h.sequence) early->add(h, bytes);
        if (a.whole && early && early->sequence() == h.sequence) early->whole();
      }
      std::lock_guard lock(mutex);
      ++stats.messages;
      if (!v.ok()) {
        ++stats.corrupt;
        stats.last_error = v.status().message();
        continue;
      }
      if (a.abandoned) ++stats.incomplete;
      if (a.started) count_sequence(v.value().header.sequence);
      if (!a.refused.empty()) {
        ++stats.corrupt;
        stats.last_error = a.refused;
      }
      if (!a.whole) continue;
      ++stats.received;
      if (newest) ++stats.superseded;
      newest = Pending{std::move(*a.whole), nullptr};
      if (early && early->sequence() == v.value().header.sequence) newest->early = std::move(early);
    }
    if (newest) {
      // To the decoder, replacing one it has not started on: receiving goes on while it
      // decodes, so ZeroMQ's queue and the TCP buffers behind it never fill with stale frames.
      std::optional<Pending> replaced;
      std::lock_guard lock(mutex);
      if (pending) ++stats.superseded;
      replaced = std::move(pending);
      pending = std::move(newest);
      queued.notify_one();
    }
  }
}

void Subscriber::Impl::decode_loop() {
  for (;;) {
    Pending f;
    {
      std::unique_lock lock(mutex);
      queued.wait(lock, [&] { return pending || stop.load(); });
      if (stop.load()) return;
      f = std::move(*pending);
      pending.reset();
      decoding = true;
    }
    decode(f);
    std::lock_guard lock(mutex);
    decoding = false;
  }
}

Subscriber::Subscriber(std::unique_ptr<Impl> impl, std::string endpoint) : impl_(std::move(impl)), endpoint_(std::move(endpoint)) {
  impl_->thread = std::thread([this] { impl_->run(); });
  impl_->decoder = std::thread([this] { impl_->decode_loop(); });
}

Subscriber::~Subscriber() {
  {
    std::lock_guard lock(impl_->mutex);
    impl_->stop = true;
  }
  impl_->queued.notify_all();
  impl_->thread.join();
  impl_->decoder.join();
  // The members close in reverse order: the monitor, the socket (LINGER 0: nothing to wait
  // for), the context.
}

StatusOr<std::unique_ptr<Subscriber>> Subscriber::connect(const std::string& endpoint, const SubscriberOptions& options) {
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->endpoint = endpoint;
  try {
    impl->socket.set(zmq::sockopt::linger, 0);
    impl->socket.set(zmq::sockopt::rcvhwm, kReceiveHighWaterMark);
    // ZeroMQ drops (and disconnects) a peer whose message is larger, before buffering it.
    impl->socket.set(zmq::sockopt::maxmsgsize, std::int64_t(options.max_frame_bytes + kMaxHeaderBytes));
    impl->socket.set(zmq::sockopt::reconnect_ivl, 100);
    impl->socket.set(zmq::sockopt::reconnect_ivl_max, 1000);
    impl->socket.set(zmq::sockopt::subscribe, "");
    if (options.curve) {
      PX_RETURN_IF_ERROR(require_curve());
      impl->socket.set(zmq::sockopt::curve_serverkey, options.curve->server_public.z85);
      impl->socket.set(zmq::sockopt::curve_publickey, options.curve->client.public_key.z85);
      impl->socket.set(zmq::sockopt::curve_secretkey, options.curve->client.secret_key.z85);
    }
    impl->monitor.init(impl->socket, "inproc://px-subscriber-monitor-" + std::to_string(monitor_ids++),
                       ZMQ_EVENT_CONNECTED | ZMQ_EVENT_DISCONNECTED | ZMQ_EVENT_HANDSHAKE_SUCCEEDED |
                           ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL | ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |
                           ZMQ_EVENT_HANDSHAKE_FAILED_AUTH);
    impl->socket.connect(endpoint);
  } catch (const zmq::error_t& e) {
    return Status::error(endpoint + ": cannot connect: " + e.what());
  }
  return std::unique_ptr<Subscriber>(new Subscriber(std::move(impl), endpoint));
}

std::optional<Subscriber::Frame> Subscriber::take_newer(std::uint64_t generation, std::chrono::milliseconds timeout) {
  std::unique_lock lock(impl_->mutex);
  const auto ready = [&] { return impl_->slot && impl_->slot->generation > generation; };
  if (!impl_->arrived.wait_for(lock, timeout, ready)) return std::nullopt;
  std::optional<Frame> f = std::move(impl_->slot);
  impl_->slot.reset();
  ++impl_->stats.taken;
  return f;
}

void Subscriber::set_chunk_filter(ChunkFilter keep) {
  std::shared_ptr<const ChunkFilter> k = keep ? std::make_shared<const ChunkFilter>(std::move(keep)) : nullptr;
  std::lock_guard lock(impl_->mutex);
  impl_->keep = std::move(k);
}

StreamStats Subscriber::stats() const {
  std::lock_guard lock(impl_->mutex);
  StreamStats s = impl_->stats;
  s.chunks_early = impl_->chunks_early.load();
  return s;
}

}  // namespace px
