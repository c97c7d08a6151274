// libFuzzer target: the parent's side of the .vdb reader (io/vdb_internal.h receive_reply).
// parse_vdb parses in a forked child, which sends the cloud or its error back through a pipe;
// all of libopenvdb runs in the child, so what runs in the parent on a file's behalf is
// reading that reply, and a child that libopenvdb left corrupt may send anything. Here the
// reply is arbitrary bytes in a memory file. A result must be an error (the child's message,
// at most 4096 bytes, or none: parse_vdb then says the reader ended without its points) or a
// cloud whose arrays are one a point; and nothing may be allocated that the bytes sent do not
// back (run with -rss_limit_mb / -malloc_limit_mb). Seeds: replies send_reply writes
// (make_seeds.cpp).
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>

#include "io/vdb_internal.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const int fd = ::memfd_create("fuzz_vdb_reply", MFD_CLOEXEC);
  if (fd < 0) __builtin_trap();
  for (std::size_t done = 0; done < size;) {
    const ssize_t w = ::write(fd, data + done, size - done);
    if (w <= 0) __builtin_trap();
    done += std::size_t(w);
  }
  if (::lseek(fd, 0, SEEK_SET) != 0) __builtin_trap();
  const px::StatusOr<px::PointCloud> r = px::vdb_detail::receive_reply(fd);
  ::close(fd);
  if (!r.ok()) {
    if (r.status().message().size() > 4096) __builtin_trap();
    return 0;
  }
  const px::PointCloud& c = r.value();
  const std::size_t n = c.size();
  if (c.y.size() != n || c.z.size() != n || (!c.color.empty() && c.color.size() != n) ||
      (!c.intensity.empty() && c.intensity.size() != n))
    __builtin_trap();
  return 0;
}
