// libFuzzer target: the Draco reader on arbitrary bytes. It must return a value or a Status
// (one line naming the file) without crashing, hanging, or allocating what the bytes cannot
// back (run with -rss_limit_mb / -malloc_limit_mb). Seeds: .cache/data/*.drc.
#include <cstddef>
#include <cstdint>
#include <span>

#include "io/draco.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const px::StatusOr<px::PointCloud> r =
      px::parse_draco(std::span<const char>(reinterpret_cast<const char*>(data), size), "fuzz.drc");
  if (!r.ok() && r.status().message().rfind("fuzz.drc: ", 0) != 0) __builtin_trap();  // errors name the file
  return 0;
}
