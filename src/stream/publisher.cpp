// With subscriber.cpp, the only translation units that use ZeroMQ's sockets (curve_keys.cpp
// uses its key helpers).
#include "stream/publisher.h"

#include <array>
#include <atomic>
#include <chrono>
#include <cstring>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include <zmq.hpp>

namespace px {
namespace {

constexpr const char* kZapEndpoint = "inproc://zeromq.zap.01";  // fixed by RFC 27
constexpr const char* kZapDomain = "parallax";

// The ZAP handler: answers libzmq's authentication requests for the CURVE server socket of
// the same context. A request is the frames version ("1.0"), request id, domain, address,
// routing id, mechanism, credentials (for CURVE: the client's 32-byte public key); the
// reply is version, request id, status code, status text, user id, metadata.
class ZapHandler {
 public:
  ZapHandler(zmq::context_t& context, const std::vector<AuthorizedKey>& clients) : socket_(context, zmq::socket_type::rep) {
    for (const AuthorizedKey& c : clients) keys_[c.public_key.z85] = c.name;
    socket_.set(zmq::sockopt::linger, 0);
    // Bound before the PUB socket and closed after it: libzmq lets a CURVE client in without
    // asking when no handler is bound (ZMQ_ZAP_ENFORCE_DOMAIN, which would refuse it, is a
    // draft option that Debian's libzmq 4.3 is built without), so none must ever be missing.
    socket_.bind(kZapEndpoint);
    thread_ = std::thread([this] { run(); });
  }
  ~ZapHandler() {
    stop_ = true;
    thread_.join();
  }
  AuthStats stats() const {
    std::lock_guard lock(mutex_);
    return stats_;
  }

 private:
  void run() {
    zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
    while (!stop_.load()) {
      // A short poll so that stopping never waits long.
      if (zmq::poll(&item, 1, std::chrono::milliseconds(50)) <= 0) continue;
      std::vector<zmq::message_t> request;
      for (bool more = true; more;) {
        zmq::message_t part;
        if (!socket_.recv(part, zmq::recv_flags::dontwait)) break;
        more = part.more();
        request.push_back(std::move(part));
      }
      reply(request);
    }
    socket_.close();
  }

  void reply(const std::vector<zmq::message_t>& request) {
    const auto frame = [&](std::size_t i) { return i < request.size() ? request[i].to_string() : std::string(); };
    std::string code = "400", text = "unknown client key", user;
    if (request.size() < 7 || frame(0) != "1.0" || frame(5) != "CURVE" || request[6].size() != 32) {
      code = "500";
      text = "malformed request";
    } else {
      std::array<std::uint8_t, 32> key{};
      std::memcpy(key.data(), request[6].data(), key.size());
      const std::string z85 = encode_z85_key(key);
      const auto known = keys_.find(z85);
      std::lock_guard lock(mutex_);
      if (known != keys_.end()) {
        code = "200";
        text = "OK";
        user = known->second;
        ++stats_.accepted;
        stats_.last_accepted = user;
      } else {
        ++stats_.refused;
        stats_.last_refused = z85 + " from " + frame(3);
      }
    }
    // REP: exactly one reply per request, the parts in RFC 27's order.
    const std::string parts[] = {"1.0", frame(1), code, text, user, ""};
    for (std::size_t i = 0; i < 6; ++i)
      (void)socket_.send(zmq::buffer(parts[i]), i + 1 < 6 ? zmq::send_flags::sndmore : zmq::send_flags::none);
  }

  zmq::socket_t socket_;
  std::map<std::string, std::string> keys_;  // Z85 public key -> client name
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  AuthStats stats_;
  std::thread thread_;
};

}  // namespace

struct Publisher::Impl {
  zmq::context_t context{1};
  std::unique_ptr<ZapHandler> zap;  // with CURVE
  zmq::socket_t socket{context, zmq::socket_type::pub};
};

Publisher::Publisher(std::unique_ptr<Impl> impl, std::string endpoint) : impl_(std::move(impl)), endpoint_(std::move(endpoint)) {}

Publisher::~Publisher() {
  // LINGER 0 (set at bind): closing drops what is still queued instead of waiting for it.
  // The socket first, so that no handshake asks the ZAP handler while it stops.
  impl_->socket.close();
  impl_->zap.reset();
  impl_->context.close();
}

StatusOr<std::unique_ptr<Publisher>> Publisher::bind(const std::string& endpoint, const PublisherOptions& options) {
  auto impl = std::make_unique<Impl>();
  try {
    impl->socket.set(zmq::sockopt::linger, 0);
    impl->socket.set(zmq::sockopt::sndhwm, kSendHighWaterMark);
    if (options.curve) {
      PX_RETURN_IF_ERROR(require_curve());
      impl->zap = std::make_unique<ZapHandler>(impl->context, options.curve->clients);
      impl->socket.set(zmq::sockopt::curve_server, true);
      impl->socket.set(zmq::sockopt::curve_secretkey, options.curve->server.secret_key.z85);
      impl->socket.set(zmq::sockopt::curve_publickey, options.curve->server.public_key.z85);
      impl->socket.set(zmq::sockopt::zap_domain, kZapDomain);
    }
    impl->socket.bind(endpoint);
    std::string bound = impl->socket.get(zmq::sockopt::last_endpoint);
    return std::unique_ptr<Publisher>(new Publisher(std::move(impl), std::move(bound)));
  } catch (const zmq::error_t& e) {
    return Status::error(endpoint + ": cannot bind: " + e.what());
  }
}

Status Publisher::send(std::span<const char> message) {
  try {
    // PUB never blocks: past the high-water mark the message is dropped for that subscriber.
    impl_->socket.send(zmq::buffer(message.data(), message.size()), zmq::send_flags::dontwait);
  } catch (const zmq::error_t& e) {
    return Status::error("sending on " + endpoint_ + ": " + e.what());
  }
  return ok_status();
}

bool Publisher::encrypted() const { return impl_->zap != nullptr; }

AuthStats Publisher::auth_stats() const { return impl_->zap ? impl_->zap->stats() : AuthStats{}; }

}  // namespace px
