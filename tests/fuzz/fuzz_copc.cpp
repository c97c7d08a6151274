// libFuzzer target: CopcReader (io/copc.h) on arbitrary bytes: open (the LAS header, the COPC
// info VLR, the LASzip VLR and chunk table, the root hierarchy page), a walk that wants every
// node (its pages read as it reaches them), the listing of every node, and the nodes decoded
// into a cloud. Each call returns a value or a one-line error naming the file and a byte
// offset; a listed node lies inside the file and has points; the nodes listed add up to the
// header's points. Decoding is skipped past 16,384 points: the hierarchy is this target's
// subject (fuzz_laz fuzzes the chunks' decoding), and the 100,000-point seed decoded whole
// held the fuzzer to 12 runs a second.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/status.h"
#include "io/copc.h"

namespace {

// One line naming the file (the hierarchy's errors, and the decoder's, also the byte offset).
void check_error(const px::Status& s, bool offset = true) {
  PX_ASSERT(!s.ok());
  PX_ASSERT(s.message().rfind(offset ? "fuzz.copc.laz: byte " : "fuzz.copc.laz: ", 0) == 0);
  PX_ASSERT(s.message().find('\n') == std::string::npos);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const char> bytes(reinterpret_cast<const char*>(data), size);
  if (!px::is_copc(bytes)) return 0;
  px::StatusOr<px::CopcReader> r = px::CopcReader::open(bytes, "fuzz.copc.laz");
  if (!r.ok()) {
    check_error(r.status(), false);
    return 0;
  }
  px::StatusOr<std::vector<px::CopcNode>> walk = r.value().select([](const px::CopcKey&) { return true; });
  if (!walk.ok()) check_error(walk.status());
  px::StatusOr<std::vector<px::CopcNode>> all = r.value().nodes();
  if (!all.ok()) {
    check_error(all.status());
    return 0;
  }
  std::uint64_t points = 0;
  for (const px::CopcNode& n : all.value()) {
    PX_ASSERT(n.points > 0 && n.offset + n.bytes <= size);
    points += n.points;
  }
  PX_ASSERT(points == r.value().header().count);
  if (walk.ok()) PX_ASSERT(walk.value().size() <= all.value().size());
  if (points > 16384) return 0;
  px::StatusOr<px::PointCloud> c = r.value().read(all.value());
  if (!c.ok()) check_error(c.status());
  else PX_ASSERT(c.value().size() == points);
  return 0;
}
