// The few LAS header fields a LazDecoder needs (io/laz.h's LasFacts), read for the LAZ tests,
// the fuzz target and the record dump without io/las.cpp (whose reader checks the header in
// full): offsets from the ASPRS LAS 1.4 specification, table 3. Only the signature and the
// header's length are checked, so that LazDecoder::open meets whatever the fields say. And
// las_to_laz: a LAS file rewritten as LAZ by io/laz_writer.h, for the round-trip tests and
// tools that need LAZ files of our own.
#pragma once

#include <algorithm>
#include <climits>
#include <cstring>
#include <optional>
#include <span>
#include <vector>

#include "io/laz.h"
#include "io/laz_writer.h"

namespace px::test {

inline std::optional<LasFacts> read_las_facts(std::span<const char> b) {
  if (b.size() < 227 || std::memcmp(b.data(), "LASF", 4) != 0) return std::nullopt;
  auto u16 = [&](std::size_t at) {
    std::uint16_t v;
    std::memcpy(&v, b.data() + at, 2);
    return v;
  };
  auto u32 = [&](std::size_t at) {
    std::uint32_t v;
    std::memcpy(&v, b.data() + at, 4);
    return v;
  };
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

// las (a whole LAS file of point format 0-3, its header's facts trusted) as LAZ: the LASzip
// VLR after the file's VLRs, the point format's bit 7 set, the compressed records in place
// of the records (EVLRs dropped). tile > 1 repeats the records that many times, each copy
// shifted east by the first copy's extent (a larger scan of the same kind, for timing).
inline StatusOr<std::vector<char>> las_to_laz(const std::vector<char>& las, std::uint32_t chunk_size, std::uint32_t tile = 1) {
  const auto f = read_las_facts(las);
  if (!f || f->data_offset + f->count * f->record_length > las.size()) return Status::error("las_to_laz: not a whole LAS file");
  std::size_t vlr_end = f->header_size;
  for (std::uint32_t i = 0; i < f->vlr_count; ++i) {
    std::uint16_t length;
    std::memcpy(&length, las.data() + vlr_end + 20, 2);
    vlr_end += 54 + length;
  }
  std::vector<char> records(las.begin() + std::ptrdiff_t(f->data_offset),
                            las.begin() + std::ptrdiff_t(f->data_offset + f->count * f->record_length));
  if (tile > 1) {
    std::int32_t lo = INT32_MAX, hi = INT32_MIN;
    for (std::size_t i = 0; i < f->count; ++i) {
      std::int32_t x;
      std::memcpy(&x, records.data() + i * f->record_length, 4);
      lo = std::min(lo, x), hi = std::max(hi, x);
    }
    const std::size_t one = records.size();
    for (std::uint32_t t = 1; t < tile; ++t) {
      records.insert(records.end(), records.begin(), records.begin() + std::ptrdiff_t(one));
      for (std::size_t i = 0; i < f->count; ++i) {
        char* p = records.data() + std::size_t(t) * one + i * f->record_length;
        std::int32_t x;
        std::memcpy(&x, p, 4);
        x += std::int32_t(t) * (hi - lo + 1);
        std::memcpy(p, &x, 4);
      }
    }
  }
  const std::uint64_t data_offset = f->data_offset + laszip_vlr_bytes(f->format, f->record_length);
  PX_ASSIGN_OR_RETURN(LazOutput z, encode_laz(records, f->format, f->record_length, data_offset, chunk_size));
  std::vector<char> out(las.begin(), las.begin() + std::ptrdiff_t(vlr_end));
  out.insert(out.end(), z.vlr.begin(), z.vlr.end());
  out.insert(out.end(), las.begin() + std::ptrdiff_t(vlr_end), las.begin() + std::ptrdiff_t(f->data_offset));
  out.insert(out.end(), z.points.begin(), z.points.end());
  const std::uint32_t offset = std::uint32_t(data_offset), vlrs = f->vlr_count + 1;
  const std::uint64_t count = std::uint64_t(f->count) * tile;
  std::memcpy(out.data() + 96, &offset, 4);
  std::memcpy(out.data() + 100, &vlrs, 4);
  out[104] = char(std::uint8_t(out[104]) | 0x80);
  if (count > 0xFFFFFFFFu) return Status::error("las_to_laz: too many points for the legacy count");
  const std::uint32_t legacy = std::uint32_t(count);
  std::memcpy(out.data() + 107, &legacy, 4);
  if (std::uint8_t(out[25]) >= 4 && out.size() >= 255) std::memcpy(out.data() + 247, &count, 8);
  return out;
}

// A LAS 1.4 LAZ file holding records (count * record_length bytes of point format `format`):
// the 375-byte header of `like` (a LAS 1.4 file: its scale, offset and bounds), no VLR but
// the LASzip VLR, no EVLRs, the points compressed by encode_laz.
inline StatusOr<std::vector<char>> laz14_of_records(const std::vector<char>& like, std::span<const char> records, int format,
                                                    std::size_t record_length, std::uint32_t chunk_size, int item_version) {
  if (like.size() < 375 || std::uint8_t(like[25]) != 4) return Status::error("laz14_of_records: not a LAS 1.4 header");
  const std::uint64_t data_offset = 375 + laszip_vlr_bytes(format, record_length);
  PX_ASSIGN_OR_RETURN(LazOutput z, encode_laz(records, format, record_length, data_offset, chunk_size, item_version));
  std::vector<char> out(like.begin(), like.begin() + 375);
  const std::uint16_t header = 375, length = std::uint16_t(record_length);
  const std::uint32_t offset = std::uint32_t(data_offset), vlrs = 1, legacy = 0, evlrs = 0;
  const std::uint64_t count = records.size() / record_length, evlr_start = 0;
  std::memcpy(out.data() + 94, &header, 2);
  std::memcpy(out.data() + 96, &offset, 4);
  std::memcpy(out.data() + 100, &vlrs, 4);
  out[104] = char(format | 0x80);
  std::memcpy(out.data() + 105, &length, 2);
  std::memcpy(out.data() + 107, &legacy, 4);
  std::memcpy(out.data() + 235, &evlr_start, 8);
  std::memcpy(out.data() + 243, &evlrs, 4);
  std::memcpy(out.data() + 247, &count, 8);
  out.insert(out.end(), z.vlr.begin(), z.vlr.end());
  out.insert(out.end(), z.points.begin(), z.points.end());
  return out;
}

}  // namespace px::test
