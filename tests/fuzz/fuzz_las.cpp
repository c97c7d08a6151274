// libFuzzer target: parse_las on arbitrary bytes must return a value or a one-line error,
// never crash, hang or allocate what the bytes cannot back.
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/status.h"
#include "io/las.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const char> bytes(reinterpret_cast<const char*>(data), size);
  px::StatusOr<px::PointCloud> r = px::parse_las(bytes, "fuzz.las");
  if (r.ok()) PX_ASSERT(r.value().size() > 0 && r.value().x.size() == r.value().y.size());
  else PX_ASSERT(r.status().message().find('\n') == std::string::npos);
  return 0;
}
