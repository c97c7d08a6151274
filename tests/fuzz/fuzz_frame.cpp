// libFuzzer target: a stream frame message on arbitrary bytes, decoded as the subscriber
// decodes each message it receives (stream/frame_codec.h decode_frame): the header's fields,
// the CRC, point_count's bounds, then the Draco payload. Each input is tried as it is, then
// with payload_bytes and the CRC made right for its bytes, so that mutations get past the
// CRC to the point count checks and to libdraco. A result must be an error naming the frame
// message or the frame, or a cloud of the header's point count (the points dropped for a NaN
// coordinate included) whose points are finite and whose colour and radius arrays are empty
// or one a point. Seeds: frames encode_frame makes (make_seeds.cpp).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "stream/frame_codec.h"
#include "stream/frame_message.h"

namespace {

constexpr std::size_t kMaxPayload = std::size_t(64) << 20;  // the subscriber's default --max-frame-mb

void decode(std::span<const char> message) {
  const px::StatusOr<px::DecodedFrame> r = px::decode_frame(message, kMaxPayload);
  if (!r.ok()) {
    const std::string& m = r.status().message();
    if (m.rfind("frame message: ", 0) != 0 && m.rfind("frame ", 0) != 0) __builtin_trap();
    return;
  }
  const px::PointCloud& c = r.value().cloud;
  const std::size_t n = c.size();
  if (n + c.dropped != r.value().header.point_count) __builtin_trap();
  if (c.y.size() != n || c.z.size() != n || (!c.color.empty() && c.color.size() != n) ||
      (!c.radius.empty() && c.radius.size() != n))
    __builtin_trap();
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(c.x[i]) || !std::isfinite(c.y[i]) || !std::isfinite(c.z[i])) __builtin_trap();
  for (const double o : c.origin)
    if (!std::isfinite(o)) __builtin_trap();
}

void put_u32(char* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = char(std::uint8_t(v >> (8 * i)));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const char> bytes(reinterpret_cast<const char*>(data), size);
  decode(bytes);
  if (size < px::kFrameHeaderBytes) return 0;
  // The same bytes with the two fields that describe them right: the payload's length, and
  // the CRC over bytes 0..35 and the payload (frame_message.h).
  std::vector<char> m(bytes.begin(), bytes.end());
  const std::span<const char> payload = std::span<const char>(m).subspan(px::kFrameHeaderBytes);
  put_u32(m.data() + 28, std::uint32_t(payload.size()));
  put_u32(m.data() + 36, px::crc32_of(payload, px::crc32_of(std::span<const char>(m).first(36))));
  decode(m);
  return 0;
}
