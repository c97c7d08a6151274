// The few LAS header fields a LazDecoder needs (io/laz.h's LasFacts), read for the LAZ tests,
// the fuzz target and the record dump without io/las.cpp (whose reader checks the header in
// full): offsets from the ASPRS LAS 1.4 specification, table 3. Only the signature and the
// header's length are checked, so that LazDecoder::open meets whatever the fields say.
#pragma once

#include <cstring>
#include <optional>
#include <span>

#include "io/laz.h"

namespace px::test {

inline std::optional<LasFacts> read_las_facts(std::span<const char> b) {
  if (b.size() < 227 || std::memcmp(b.data(), "LASF", 4) != 0) return std::nullopt;
  auto u16 = [&](std::size_t at) { std::uint16_t v; std::memcpy(&v, b.data() + at, 2); return v; };
  auto u32 = [&](std::size_t at) { std::uint32_t v; std::memcpy(&v, b.data() + at, 4); return v; };
  LasFacts f;
  f.header_size = u16(94);
  f.data_offset = u32(96);
  f.vlr_count = u32(100);
  f.format = std::uint8_t(b[104]) & 0x3F;
  f.record_length = u16(105);
  f.count = u32(107);
  if (f.count == 0 && std::uint8_t(b[25]) >= 4 && b.size() >= 255) {
    std::uint64_t c;
    std::memcpy(&c, b.data() + 247, 8);
    f.count = c;
  }
  return f;  // unchecked beyond this: LazDecoder::open checks what it uses
}

}  // namespace px::test
