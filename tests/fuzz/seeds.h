// What the fuzz targets and their seed maker (make_seeds.cpp) agree on: the key and stamp
// a seed .pxlod is made for (fuzz_pxlod reads it as made for them).
#pragma once

#include <cstdint>

namespace px::fuzz {

inline constexpr char kPxlodKey[] = "{\"file\":\"fuzz.ply\"}";
inline constexpr std::uint64_t kPxlodFileSize = 123456;
inline constexpr std::int64_t kPxlodFileTimeNs = 1700000000123456789;

}  // namespace px::fuzz
