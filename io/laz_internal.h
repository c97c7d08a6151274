// What io/laz.cpp (the container: VLR, chunk table) shares with the chunk decoders
// (laz_pointwise.cpp: items v2, formats 0-3; laz_layered.cpp: items v3 and v4, formats 6-8).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "core/status.h"

namespace px::laz {

// LASzip's item types (the VLR's item list).
enum ItemType : std::uint16_t {
  kByte = 0,
  kPoint10 = 6,
  kGpsTime11 = 7,
  kRgb12 = 8,
  kWavepacket13 = 9,
  kPoint14 = 10,
  kRgb14 = 11,
  kRgbNir14 = 12,
  kWavepacket14 = 13,
  kByte14 = 14,
};

// One record's items, in record order, as the decoders support them: point-wise
// POINT10 [GPSTIME11] [RGB12] [BYTE], or layered POINT14 [RGB14 | RGBNIR14] [BYTE14].
struct RecordLayout {
  bool layered = false;   // compressor 3 (items v3/v4); else compressor 2 (items v2)
  bool gps = false;       // point-wise: GPSTIME11 after POINT10
  int color = 0;          // 0: none; 1: RGB (RGB12 or RGB14); 2: RGB and NIR (RGBNIR14)
  std::size_t extra = 0;  // extra bytes (BYTE or BYTE14) at the record's end
  bool v4 = false;        // layered items of version 4 (the context switch of RGB/NIR/BYTE fixed)
  std::size_t record_length = 0;
};

// One chunk to decode: its bytes (bounded: a decoder never reads outside them), where they
// are in the file (for messages) and how many points they hold.
struct ChunkInput {
  const std::uint8_t* data = nullptr;
  std::size_t bytes = 0;
  std::uint64_t offset = 0;
  std::uint64_t points = 0;
};

// Decode one chunk into out (points * record_length bytes). Errors name the file (name) and
// an absolute byte offset.
Status decode_pointwise(const RecordLayout& layout, const ChunkInput& chunk, std::uint8_t* out, const std::string& name);
Status decode_layered(const RecordLayout& layout, const ChunkInput& chunk, std::uint8_t* out, const std::string& name);

inline Status chunk_error(const std::string& name, std::uint64_t at, const std::string& what) {
  return Status::error(name + ": byte " + std::to_string(at) + ": " + what);
}

// U8_FOLD and U8_CLAMP of LASzip: a byte difference wraps; a predicted byte saturates.
inline std::uint8_t fold8(std::int32_t v) { return std::uint8_t(v); }
inline std::int32_t clamp8(std::int32_t v) { return v < 0 ? 0 : (v > 255 ? 255 : v); }

}  // namespace px::laz
