// The only translation units that include ZeroMQ's headers: this and subscriber.cpp.
#include "stream/publisher.h"

#include <zmq.hpp>

namespace px {

struct Publisher::Impl {
  zmq::context_t context{1};
  zmq::socket_t socket{context, zmq::socket_type::pub};
};

Publisher::Publisher(std::unique_ptr<Impl> impl, std::string endpoint) : impl_(std::move(impl)), endpoint_(std::move(endpoint)) {}

Publisher::~Publisher() {
  // LINGER 0 (set at bind): closing drops what is still queued instead of waiting for it.
  impl_->socket.close();
  impl_->context.close();
}

StatusOr<std::unique_ptr<Publisher>> Publisher::bind(const std::string& endpoint) {
  auto impl = std::make_unique<Impl>();
  try {
    impl->socket.set(zmq::sockopt::linger, 0);
    impl->socket.set(zmq::sockopt::sndhwm, kSendHighWaterMark);
    impl->socket.bind(endpoint);
    std::string bound = impl->socket.get(zmq::sockopt::last_endpoint);
    return std::unique_ptr<Publisher>(new Publisher(std::move(impl), std::move(bound)));
  } catch (const zmq::error_t& e) {
    return Status::error("--bind " + endpoint + ": cannot bind: " + e.what());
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

}  // namespace px
