#include "stream/frame_message.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <string>

#include <functional>

#include <zlib.h>

namespace px {
namespace {

// The CRC is the header's last field: it covers everything before it, then the payload.
std::uint32_t message_crc(std::span<const char> header, std::span<const char> payload) {
  return crc32_of(payload, crc32_of(header.first(header.size() - 4)));
}

void put_f64(char* p, double v) { put_le(p, std::bit_cast<std::uint64_t>(v), 8); }
void put_f32(char* p, float v) { put_le(p, std::bit_cast<std::uint32_t>(v), 4); }
double get_f64(const char* p) { return std::bit_cast<double>(get_le(p, 8)); }
float get_f32(const char* p) { return std::bit_cast<float>(std::uint32_t(get_le(p, 4))); }

// Bytes 0..35, the same in both versions; the payload after header_bytes, and the CRC last.
void make_message(const FrameHeader& h, std::uint16_t version, std::size_t header_bytes, std::span<const char> payload,
                  const std::function<void(char*)>& fields, std::vector<char>& m) {
  PX_ASSERT(payload.size() <= 0xffffffffu);
  m.resize(header_bytes + payload.size());
  char* p = m.data();
  std::memcpy(p, kFrameMagic, 4);
  put_le(p + 4, version, 2);
  put_le(p + 6, header_bytes, 2);
  put_le(p + 8, h.sequence, 8);
  put_le(p + 16, std::uint64_t(h.send_time_us), 8);
  put_le(p + 24, h.point_count, 4);
  put_le(p + 28, payload.size(), 4);
  put_le(p + 32, 0, 4);
  if (fields) fields(p);
  if (!payload.empty()) std::memcpy(p + header_bytes, payload.data(), payload.size());
  const std::span<const char> all(m);
  put_le(p + header_bytes - 4, message_crc(all.first(header_bytes), all.subspan(header_bytes)), 4);
}

}  // namespace

void put_le(char* p, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) p[i] = char(std::uint8_t(v >> (8 * i)));
}
std::uint64_t get_le(const char* p, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= std::uint64_t(std::uint8_t(p[i])) << (8 * i);
  return v;
}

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

const char* codec_name(PayloadCodec c) { return c == PayloadCodec::Zstd ? "zstd" : "draco"; }

std::vector<char> make_frame_message(FrameHeader h, std::span<const char> payload) {
  std::vector<char> m;
  make_message(h, kFrameVersion, kFrameHeaderBytes, payload, nullptr, m);
  return m;
}

std::vector<char> make_chunk_message(FrameHeader h, std::span<const char> payload) {
  std::vector<char> m;
  make_chunk_message(h, payload, m);
  return m;
}

void make_chunk_message(FrameHeader h, std::span<const char> payload, std::vector<char>& out) {
  const bool v2 = h.version == kChunkVersion2;
  make_message(h, v2 ? kChunkVersion2 : kChunkVersion, v2 ? kChunkHeaderBytesV2 : kChunkHeaderBytes, payload, [&](char* p) {
    put_le(p + 36, h.chunk_index, 2);
    put_le(p + 38, h.chunk_count, 2);
    put_le(p + 40, h.frame_points, 4);
    put_le(p + 44, std::uint8_t(h.codec), 1);
    put_le(p + 45, 0, 3);
    for (int a = 0; a < 3; ++a) {
      put_f64(p + 48 + 8 * a, h.origin[std::size_t(a)]);
      put_f32(p + 72 + 4 * a, h.bounds.min[std::size_t(a)]);
      put_f32(p + 84 + 4 * a, h.bounds.max[std::size_t(a)]);
      if (v2) continue;
      put_f32(p + 96 + 4 * a, h.chunk_bounds.min[std::size_t(a)]);
      put_f32(p + 108 + 4 * a, h.chunk_bounds.max[std::size_t(a)]);
    }
    if (!v2) put_f32(p + 120, h.chunk_reach);
  }, out);
}

StatusOr<FrameView> parse_frame_message(std::span<const char> m, std::size_t max_payload_bytes) {
  const auto bad = [](const std::string& what) { return Status::error("frame message: " + what); };
  const auto truncated = [&](std::size_t header) {
    return bad(std::to_string(m.size()) + " bytes, shorter than the " + std::to_string(header) + "-byte header (truncated)");
  };
  if (m.empty()) return bad("empty (0 bytes)");
  if (m.size() < 6) return truncated(kFrameHeaderBytes);
  const char* p = m.data();
  if (std::memcmp(p, kFrameMagic, 4) != 0) return bad("bad magic (not \"PXF1\": not a Parallax frame)");
  const std::uint64_t version = get_le(p + 4, 2);
  if (version != kFrameVersion && version != kChunkVersion2 && version != kChunkVersion)
    return bad("format version " + std::to_string(version) + " (this reader knows " + std::to_string(kFrameVersion) + ", " +
               std::to_string(kChunkVersion2) + " and " + std::to_string(kChunkVersion) + ")");
  const std::size_t header_bytes = version == kFrameVersion    ? kFrameHeaderBytes
                                   : version == kChunkVersion2 ? kChunkHeaderBytesV2
                                                               : kChunkHeaderBytes;
  if (m.size() < header_bytes) return truncated(header_bytes);
  if (const std::uint64_t hb = get_le(p + 6, 2); hb != header_bytes)
    return bad("header_bytes " + std::to_string(hb) + " (expected " + std::to_string(header_bytes) + " for version " +
               std::to_string(version) + ")");
  if (const std::uint64_t flags = get_le(p + 32, 4); flags != 0) return bad("unknown flags " + std::to_string(flags));
  FrameView v;
  FrameHeader& h = v.header;
  h.version = std::uint16_t(version);
  h.sequence = get_le(p + 8, 8);
  h.send_time_us = std::int64_t(get_le(p + 16, 8));
  h.point_count = std::uint32_t(get_le(p + 24, 4));
  h.payload_bytes = std::uint32_t(get_le(p + 28, 4));
  const std::size_t payload = m.size() - header_bytes;
  if (h.payload_bytes != payload)
    return bad("payload_bytes " + std::to_string(h.payload_bytes) + " but " + std::to_string(payload) +
               " bytes follow the header (truncated or padded)");
  if (payload > max_payload_bytes)
    return bad("payload of " + std::to_string(payload) + " bytes is over the limit of " + std::to_string(max_payload_bytes) +
               " bytes (the subscriber's max_frame_bytes)");
  v.payload = m.subspan(header_bytes);
  const std::uint32_t crc = std::uint32_t(get_le(p + header_bytes - 4, 4));
  if (const std::uint32_t c = message_crc(m.first(header_bytes), v.payload); c != crc)
    return bad("CRC mismatch (corrupt): header says " + std::to_string(crc) + ", bytes give " + std::to_string(c));
  if (h.point_count == 0) return bad("point_count 0");
  if (h.point_count > kMaxFramePoints)
    return bad("point_count " + std::to_string(h.point_count) + " is over the limit of " + std::to_string(kMaxFramePoints));
  if (h.point_count > kMaxPointsPerPayloadByte * payload)
    return bad("point_count " + std::to_string(h.point_count) + " cannot fit in a payload of " + std::to_string(payload) +
               " bytes");
  h.frame_points = h.point_count;
  if (version == kFrameVersion) return v;
  // Versions 2 and 3: the chunk's place in its frame, and the frame's.
  const std::uint64_t codec = get_le(p + 44, 1);
  if (codec != std::uint64_t(PayloadCodec::Draco) && codec != std::uint64_t(PayloadCodec::Zstd))
    return bad("unknown codec " + std::to_string(codec) + " (1 Draco, 2 zstd)");
  h.codec = PayloadCodec(codec);
  if (get_le(p + 45, 3) != 0) return bad("reserved bytes 45..47 not 0");
  h.chunk_index = std::uint16_t(get_le(p + 36, 2));
  h.chunk_count = std::uint16_t(get_le(p + 38, 2));
  if (h.chunk_count == 0 || h.chunk_count > kMaxChunks)
    return bad("chunk_count " + std::to_string(h.chunk_count) + " (1 to " + std::to_string(kMaxChunks) + ")");
  if (h.chunk_index >= h.chunk_count)
    return bad("chunk_index " + std::to_string(h.chunk_index) + " of chunk_count " + std::to_string(h.chunk_count));
  h.frame_points = std::uint32_t(get_le(p + 40, 4));
  if (h.frame_points < h.point_count || h.frame_points > kMaxFramePoints)
    return bad("frame_points " + std::to_string(h.frame_points) + " (at least the chunk's " + std::to_string(h.point_count) +
               ", at most " + std::to_string(kMaxFramePoints) + ")");
  for (std::size_t a = 0; a < 3; ++a) {
    h.origin[a] = get_f64(p + 48 + 8 * a);
    h.bounds.min[a] = get_f32(p + 72 + 4 * a);
    h.bounds.max[a] = get_f32(p + 84 + 4 * a);
    if (!std::isfinite(h.origin[a])) return bad("origin not finite");
    if (!std::isfinite(h.bounds.min[a]) || !std::isfinite(h.bounds.max[a]) || !(h.bounds.min[a] <= h.bounds.max[a]))
      return bad("bounds not finite, or min above max");
  }
  if (version == kChunkVersion2) return v;
  // Version 3: the chunk's own box, inside the frame's, and its reach.
  for (std::size_t a = 0; a < 3; ++a) {
    h.chunk_bounds.min[a] = get_f32(p + 96 + 4 * a);
    h.chunk_bounds.max[a] = get_f32(p + 108 + 4 * a);
    if (!std::isfinite(h.chunk_bounds.min[a]) || !std::isfinite(h.chunk_bounds.max[a]) ||
        !(h.chunk_bounds.min[a] <= h.chunk_bounds.max[a]))
      return bad("chunk " + std::to_string(h.chunk_index) + "'s bounds not finite, or min above max");
    if (h.chunk_bounds.min[a] < h.bounds.min[a] || h.chunk_bounds.max[a] > h.bounds.max[a])
      return bad("chunk " + std::to_string(h.chunk_index) + "'s bounds outside the frame's bounds (axis " + "xyz"[a] + ")");
  }
  h.chunk_reach = get_f32(p + 120);
  if (!std::isfinite(h.chunk_reach) || !(h.chunk_reach >= 0))
    return bad("chunk " + std::to_string(h.chunk_index) + "'s chunk_reach not finite and >= 0");
  return v;
}

}  // namespace px
