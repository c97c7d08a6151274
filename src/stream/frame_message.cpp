#include "stream/frame_message.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <string>

#include <zlib.h>

namespace px {
namespace {

constexpr std::size_t kCrcAt = 36;  // the CRC covers everything before it, then the payload

void put(char* p, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) p[i] = char(std::uint8_t(v >> (8 * i)));
}
std::uint64_t get(const char* p, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= std::uint64_t(std::uint8_t(p[i])) << (8 * i);
  return v;
}

std::uint32_t message_crc(std::span<const char> header, std::span<const char> payload) {
  return crc32_of(payload, crc32_of(header.first(kCrcAt)));
}

}  // namespace

std::uint32_t crc32_of(std::span<const char> bytes, std::uint32_t crc) {
  // zlib takes uInt lengths: feed it in pieces below 4 GiB.
  const auto* p = reinterpret_cast<const Bytef*>(bytes.data());
  std::size_t left = bytes.size();
  uLong c = crc;
  while (left > 0) {
    const uInt n = uInt(std::min<std::size_t>(left, std::size_t(1) << 30));
    c = ::crc32(c, p, n);
    p += n;
    left -= n;
  }
  return std::uint32_t(c);
}

std::int64_t now_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::vector<char> make_frame_message(FrameHeader h, std::span<const char> payload) {
  PX_ASSERT(payload.size() <= 0xffffffffu);
  h.payload_bytes = std::uint32_t(payload.size());
  std::vector<char> m(kFrameHeaderBytes + payload.size());
  char* p = m.data();
  std::memcpy(p, kFrameMagic, 4);
  put(p + 4, kFrameVersion, 2);
  put(p + 6, kFrameHeaderBytes, 2);
  put(p + 8, h.sequence, 8);
  put(p + 16, std::uint64_t(h.send_time_us), 8);
  put(p + 24, h.point_count, 4);
  put(p + 28, h.payload_bytes, 4);
  put(p + 32, 0, 4);
  if (!payload.empty()) std::memcpy(p + kFrameHeaderBytes, payload.data(), payload.size());
  const std::span<const char> all(m);
  put(p + kCrcAt, message_crc(all.first(kFrameHeaderBytes), all.subspan(kFrameHeaderBytes)), 4);
  return m;
}

StatusOr<FrameView> parse_frame_message(std::span<const char> m, std::size_t max_payload_bytes) {
  const auto bad = [](const std::string& what) { return Status::error("frame message: " + what); };
  if (m.empty()) return bad("empty (0 bytes)");
  if (m.size() < kFrameHeaderBytes)
    return bad(std::to_string(m.size()) + " bytes, shorter than the " + std::to_string(kFrameHeaderBytes) + "-byte header (truncated)");
  const char* p = m.data();
  if (std::memcmp(p, kFrameMagic, 4) != 0) return bad("bad magic (not \"PXF1\": not a Parallax frame)");
  if (const std::uint64_t v = get(p + 4, 2); v != kFrameVersion)
    return bad("format version " + std::to_string(v) + " (this reader knows " + std::to_string(kFrameVersion) + ")");
  if (const std::uint64_t hb = get(p + 6, 2); hb != kFrameHeaderBytes)
    return bad("header_bytes " + std::to_string(hb) + " (expected " + std::to_string(kFrameHeaderBytes) + ")");
  if (const std::uint64_t flags = get(p + 32, 4); flags != 0) return bad("unknown flags " + std::to_string(flags));
  FrameView v;
  v.header.sequence = get(p + 8, 8);
  v.header.send_time_us = std::int64_t(get(p + 16, 8));
  v.header.point_count = std::uint32_t(get(p + 24, 4));
  v.header.payload_bytes = std::uint32_t(get(p + 28, 4));
  const std::size_t payload = m.size() - kFrameHeaderBytes;
  if (v.header.payload_bytes != payload)
    return bad("payload_bytes " + std::to_string(v.header.payload_bytes) + " but " + std::to_string(payload) +
               " bytes follow the header (truncated or padded)");
  if (payload > max_payload_bytes)
    return bad("payload of " + std::to_string(payload) + " bytes is over the limit of " + std::to_string(max_payload_bytes) +
               " (--max-frame-mb)");
  v.payload = m.subspan(kFrameHeaderBytes);
  const std::uint32_t crc = std::uint32_t(get(p + kCrcAt, 4));
  if (const std::uint32_t c = message_crc(m.first(kFrameHeaderBytes), v.payload); c != crc)
    return bad("CRC mismatch (corrupt): header says " + std::to_string(crc) + ", bytes give " + std::to_string(c));
  if (v.header.point_count == 0) return bad("point_count 0");
  if (v.header.point_count > kMaxFramePoints)
    return bad("point_count " + std::to_string(v.header.point_count) + " is over the limit of " + std::to_string(kMaxFramePoints));
  if (v.header.point_count > kMaxPointsPerPayloadByte * payload)
    return bad("point_count " + std::to_string(v.header.point_count) + " cannot fit in a payload of " + std::to_string(payload) +
               " bytes");
  return v;
}

}  // namespace px
