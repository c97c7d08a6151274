// The .pxlod cache file (large_scan.cpp; its layout in docs/large-scans.md) to and from
// bytes: declared here for the fuzz target (tests/fuzz/fuzz_pxlod.cpp), which reads it
// without a file, and for its seeds.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "lod/lod.h"
#include "scene/color.h"
#include "scene/scene.h"

namespace px::large_scan_detail {

// The scanned file's size and modification time when its cache was made.
struct FileStamp {
  std::uint64_t size = 0;
  std::int64_t mtime_ns = 0;
};

// What the cache file of a key holds besides the level of detail.
struct CacheHead {
  FileStamp stamp;
  Placement placement;
  ColorUse color;
  std::uint64_t points = 0, dropped = 0;
  bool has_file_color = true;
};

// The whole cache file of key: magic, key, head, levels, checksum.
std::vector<char> cache_bytes(const std::string& key, const CacheHead& h, const Lod& lod);

// The level of detail in b (the bytes of the cache file at `path`, untrusted: every size is
// checked against what remains), when it was made for key from a file of this stamp; else
// nothing, and note says why ("PATH: damaged (...); rebuilt", or the file changed). h is the
// file's head (filled as far as it was read).
std::optional<Lod> parse_cache(std::span<const char> b, const std::string& path, const std::string& key, const FileStamp& stamp,
                               CacheHead& h, std::string& note);

}  // namespace px::large_scan_detail
