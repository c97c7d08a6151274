// libFuzzer target: parse_pcd (PCL's PCDReader, fed from memory after parallax's own
// header and size checks) on arbitrary bytes must return a value or a one-line error,
// never crash, hang or allocate what the bytes cannot back.
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/status.h"
#include "io/pcd.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const char> bytes(reinterpret_cast<const char*>(data), size);
  px::StatusOr<px::PointCloud> r = px::parse_pcd(bytes, "fuzz.pcd");
  if (r.ok()) PX_ASSERT(r.value().size() > 0 && r.value().x.size() == r.value().y.size());
  else PX_ASSERT(r.status().message().find('\n') == std::string::npos);
  return 0;
}
