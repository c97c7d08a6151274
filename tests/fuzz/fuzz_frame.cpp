// libFuzzer target: stream frame messages on arbitrary bytes, decoded as the subscriber
// decodes a frame (stream/frame_codec.h decode_frame): the header's fields, the CRC,
// point_count's bounds, then the payload (Draco, or version 2's zstd chunks). The input is
// tried as one message as it is, then with payload_bytes and the CRC made right for its
// bytes, so that mutations get past the CRC to the point count checks, to libdraco and to
// the zstd decoder; then as up to 8 messages one after another (each as long as its
// header's payload_bytes says, the last what is left; the frame's chunks, any order), each
// with its CRC made right, through decode_frame's checks of a frame's chunks against each
// other and the parallel decode, and through the subscriber's FrameAssembler. A result must
// be an error naming the frame message or the frame, or a cloud of the header's point count
// (the points dropped for a NaN coordinate included) whose points are finite and whose
// colour and radius arrays are empty or one a point. Seeds: frames encode_frame and
// encode_chunks make (make_seeds.cpp).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "stream/frame_assembler.h"
#include "stream/frame_codec.h"
#include "stream/frame_message.h"

namespace {

constexpr std::size_t kMaxPayload = std::size_t(64) << 20;  // the subscriber's default --max-frame-mb

void check(const px::StatusOr<px::DecodedFrame>& r) {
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
std::uint32_t get_u32(const char* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t(std::uint8_t(p[i])) << (8 * i);
  return v;
}

// payload_bytes and the CRC made right for a message's bytes, at its version's offsets.
void fix(std::vector<char>& m) {
  const std::size_t header = m.size() >= 6 && m[4] == 2 && m[5] == 0 ? px::kChunkHeaderBytes : px::kFrameHeaderBytes;
  if (m.size() < header) return;
  const std::span<const char> all(m);
  put_u32(m.data() + 28, std::uint32_t(m.size() - header));
  put_u32(m.data() + header - 4, px::crc32_of(all.subspan(header), px::crc32_of(all.first(header - 4))));
}

// The input as messages one after another, each made right (fix).
std::vector<std::vector<char>> split(std::span<const char> bytes) {
  std::vector<std::vector<char>> out;
  std::size_t at = 0;
  while (at < bytes.size() && out.size() < 8) {
    const std::span<const char> rest = bytes.subspan(at);
    std::size_t n = rest.size();
    if (out.size() < 7 && rest.size() >= px::kChunkHeaderBytes && rest[4] == 2)
      n = std::min<std::size_t>(rest.size(), px::kChunkHeaderBytes + get_u32(rest.data() + 28));
    out.emplace_back(rest.begin(), rest.begin() + std::ptrdiff_t(n));
    fix(out.back());
    at += n;
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const char> bytes(reinterpret_cast<const char*>(data), size);
  check(px::decode_frame(bytes, kMaxPayload));
  // The same bytes with the two fields that describe them right: the payload's length, and
  // the CRC (frame_message.h).
  std::vector<char> m(bytes.begin(), bytes.end());
  fix(m);
  check(px::decode_frame(m, kMaxPayload));
  // As a frame's messages, decoded together and gathered as the subscriber gathers them.
  const std::vector<std::vector<char>> messages = split(bytes);
  if (messages.size() < 2) return 0;
  check(px::decode_frame(messages, kMaxPayload));
  px::FrameAssembler assembler(kMaxPayload);
  for (const std::vector<char>& one : messages) {
    const px::StatusOr<px::FrameView> v = px::parse_frame_message(one, kMaxPayload);
    if (!v.ok()) continue;
    px::FrameAssembler::Added a = assembler.add(v.value().header, one);
    if (a.whole) check(px::decode_frame(*a.whole, kMaxPayload));
  }
  return 0;
}
