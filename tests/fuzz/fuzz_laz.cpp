// libFuzzer target: LazDecoder (io/laz.h) on arbitrary bytes, as the LAS reader drives it:
// the header's facts (tests/support/las_facts.h, unchecked beyond the signature), open (the
// LASzip VLR and the chunk table), then every chunk decoded into a scratch buffer of its
// records. Each call returns a value or a one-line error naming the file; an accepted file's
// chunks tile its points and lie inside the file. Chunks whose records would pass 64 MiB are
// skipped (open bounds them by the file's bytes; the fuzzer's memory limit is 2 GB).
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "../support/las_facts.h"
#include "core/status.h"
#include "io/laz.h"

namespace {

void check_error(const px::Status& s) {
  PX_ASSERT(!s.ok());
  PX_ASSERT(s.message().rfind("fuzz.laz: byte ", 0) == 0);
  PX_ASSERT(s.message().find('\n') == std::string::npos);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const char> bytes(reinterpret_cast<const char*>(data), size);
  const auto facts = px::test::read_las_facts(bytes);
  if (!facts) return 0;
  px::StatusOr<px::LazDecoder> d = px::LazDecoder::open(bytes, *facts, "fuzz.laz");
  if (!d.ok()) {
    check_error(d.status());
    return 0;
  }
  std::uint64_t next = 0;
  std::vector<char> scratch;
  for (std::size_t i = 0; i < d.value().chunks().size(); ++i) {
    const px::LazChunk& c = d.value().chunks()[i];
    PX_ASSERT(c.first_point == next && c.offset + c.bytes <= size);
    next += c.points;
    if (c.points * facts->record_length > (std::uint64_t(64) << 20)) continue;
    scratch.assign(std::size_t(c.points) * facts->record_length, 0);
    const px::Status s = d.value().decode(i, scratch);
    if (!s.ok()) check_error(s);
  }
  PX_ASSERT(next == facts->count);
  return 0;
}
