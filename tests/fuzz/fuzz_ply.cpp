// libFuzzer target for the PLY reader: any bytes must give a cloud or a one-line error,
// never a crash, a sanitizer report, a hang or an allocation the input cannot back.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "io/ply.h"

namespace {

// What parse_ply promises besides not crashing; a broken promise is a finding too.
void check(const px::StatusOr<px::PointCloud>& r) {
  if (!r.ok()) {
    const std::string& m = r.status().message();
    if (m.rfind("fuzz.ply: ", 0) != 0 || m.find('\n') != std::string::npos) __builtin_trap();
    return;
  }
  const px::PointCloud& c = r.value();
  const std::size_t n = c.size();
  if (n == 0 || c.y.size() != n || c.z.size() != n) __builtin_trap();
  if (c.has_file_color ? c.color.size() != n : !c.color.empty()) __builtin_trap();
  for (double o : c.origin) if (!std::isfinite(o)) __builtin_trap();
  for (std::size_t i = 0; i < n; ++i)  // non-finite points are dropped, never stored
    if (!std::isfinite(c.x[i]) || !std::isfinite(c.y[i]) || !std::isfinite(c.z[i])) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  check(px::parse_ply(std::span<const char>(reinterpret_cast<const char*>(data), size), "fuzz.ply"));
  return 0;
}
