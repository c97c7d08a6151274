// libFuzzer target: the .pxlod level-of-detail cache (source/large_scan_internal.h
// parse_cache, what `render --lod-cache` reads before it trusts a cache), on arbitrary
// bytes. Each input is tried as it is, then with its last 8 bytes made the checksum of the
// others, so that mutations get past the checksum to the head and the levels. The cache is
// read as made for the key and file stamp of the seeds (seeds.h). A level of detail it
// accepts must be one the views can index (each level's arrays one a point, its chunk
// ranges a partition of its points), and is then used as a render uses it: LodViewPoints
// chooses a level and selects its chunks for three views of a small display, preparing the
// chosen level's points for splatting. Seeds: caches of small clouds (make_seeds.cpp).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "display/display.h"
#include "lod/lod_view.h"
#include "seeds.h"
#include "source/large_scan_internal.h"

namespace {

const px::Display& display() {
  static const px::Display d = px::parse_display_json(
      R"({"panel_px": [96, 64], "lens_px": [8, 8], "fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": 0.3456})", "fuzz")
                                   .value();
  return d;
}

void read(std::span<const char> bytes) {
  px::large_scan_detail::CacheHead head;
  std::string note;
  const px::large_scan_detail::FileStamp stamp{px::fuzz::kPxlodFileSize, px::fuzz::kPxlodFileTimeNs};
  const std::optional<px::Lod> lod = px::large_scan_detail::parse_cache(bytes, "fuzz.pxlod", px::fuzz::kPxlodKey, stamp, head, note);
  if (!lod) {
    if (note.empty()) __builtin_trap();  // a cache refused says why
    return;
  }
  const std::size_t chunks = lod->chunk_count();
  for (const px::LodLevel& lv : lod->levels) {
    const std::size_t n = lv.size();
    const px::PointCloud& p = lv.points;
    if (p.y.size() != n || p.z.size() != n || p.color.size() != n || p.radius.size() != n) __builtin_trap();
    if (lv.chunk_begin.size() != chunks + 1 || lv.chunk_max_radius.size() != chunks) __builtin_trap();
    if (lv.chunk_begin.front() != 0 || lv.chunk_begin.back() != n) __builtin_trap();
  }
  const px::LodViewPoints views(*lod, display(), 1, px::LodSelection{});
  px::ViewSelection s;
  for (const auto& [sx, sy] : {std::pair{0.0, 0.0}, std::pair{-0.35, 0.2}, std::pair{0.35, -0.2}}) {
    views.select(sx, sy, px::Margin{}, s);
    for (const auto& [b, e] : s.ranges)
      if (b > e || e > lod->levels[std::size_t(s.level)].size()) __builtin_trap();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const char> bytes(reinterpret_cast<const char*>(data), size);
  read(bytes);
  if (size < 8) return 0;
  // FNV-1a (64 bit) of all but the last 8 bytes, written there (docs/large-scans.md).
  std::vector<char> fixed(bytes.begin(), bytes.end());
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (std::size_t i = 0; i + 8 < size; ++i) h = (h ^ std::uint8_t(fixed[i])) * 0x100000001b3ull;
  std::memcpy(fixed.data() + size - 8, &h, 8);
  read(fixed);
  return 0;
}
