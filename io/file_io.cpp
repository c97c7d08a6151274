#include "io/file_io.h"

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

namespace px {

StatusOr<std::vector<char>> read_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return Status::error(path + ": is a directory, not a file");
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return Status::error(path + ": cannot open: " + std::strerror(errno));
  std::vector<char> bytes;
  if (std::fseek(f, 0, SEEK_END) == 0) {
    const long size = std::ftell(f);
    if (size > 0) bytes.reserve(std::size_t(size));
    std::fseek(f, 0, SEEK_SET);
  }
  char buf[1 << 16];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) bytes.insert(bytes.end(), buf, buf + n);
  const bool failed = std::ferror(f);
  std::fclose(f);
  if (failed) return Status::error(path + ": read error");
  return bytes;
}

StatusOr<MappedFile> MappedFile::open(const std::string& path) {
  MappedFile m;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  struct stat st {};
  if (fd >= 0 && ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
    void* p = ::mmap(nullptr, std::size_t(st.st_size), PROT_READ, MAP_PRIVATE, fd, 0);
    ::close(fd);
    if (p != MAP_FAILED) {
      ::madvise(p, std::size_t(st.st_size), MADV_SEQUENTIAL);  // read ahead; a hint only
      m.map_ = p;
      m.data_ = static_cast<const char*>(p);
      m.size_ = std::size_t(st.st_size);
      return m;
    }
  } else if (fd >= 0) {
    ::close(fd);
  }
  // Not mappable (or not openable: read_file then says why in its words).
  PX_ASSIGN_OR_RETURN(m.fallback_, read_file(path));
  m.data_ = m.fallback_.data();
  m.size_ = m.fallback_.size();
  return m;
}

MappedFile::MappedFile(MappedFile&& o) noexcept
    : data_(o.data_), size_(o.size_), map_(o.map_), released_(o.released_), fallback_(std::move(o.fallback_)) {
  if (!map_) data_ = fallback_.data();  // a moved vector keeps its buffer, but say so
  o.map_ = nullptr;
  o.data_ = nullptr;
  o.size_ = 0;
}

MappedFile::~MappedFile() {
  if (map_) ::munmap(map_, size_);
}

void MappedFile::release_before(std::size_t offset) {
  if (!map_) return;
  const std::size_t page = std::size_t(::sysconf(_SC_PAGESIZE));
  const std::size_t end = std::min(offset, size_) / page * page;  // whole pages only
  if (end <= released_) return;
  ::madvise(static_cast<char*>(map_) + released_, end - released_, MADV_DONTNEED);
  released_ = end;
}

namespace {

// Large arrays in 2 MiB transparent huge pages, and every page mapped in one call instead of
// one fault at a time (measured on the 2-core VM: a fresh 7 MB cloud took 44 ms to fill by
// faults, 24 ms populated; 80 MB in huge pages fills ~10x faster). Hints: errors are ignored.
template <typename T>
void prepare_pages(const std::vector<T>& v) {
  px::prepare_pages(v.data(), v.capacity() * sizeof(T));
}

}  // namespace

void prepare_pages(const void* data, std::size_t bytes) {
  constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20, kPage = 4096;
  const auto begin = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t end = begin + bytes;
  const std::uintptr_t a = (begin + kHuge - 1) & ~(kHuge - 1), b = end & ~(kHuge - 1);  // whole pages inside only
  if (b > a) ::madvise(reinterpret_cast<void*>(a), b - a, MADV_HUGEPAGE);
#ifdef MADV_POPULATE_WRITE  // Linux 5.14
  const std::uintptr_t pa = (begin + kPage - 1) & ~(kPage - 1), pb = end & ~(kPage - 1);
  if (pb > pa) ::madvise(reinterpret_cast<void*>(pa), pb - pa, MADV_POPULATE_WRITE);
#endif
}

void reserve_points(PointCloud& cloud, std::size_t n, bool color) {
  cloud.reserve(n);
  if (color) cloud.color.reserve(n);
  prepare_pages(cloud.x);
  prepare_pages(cloud.y);
  prepare_pages(cloud.z);
  if (color) prepare_pages(cloud.color);
}

Status write_file_atomic(const std::string& path, const std::function<Status(std::FILE*)>& write_body) {
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return Status::error(path + ": cannot write: " + std::strerror(errno));
  Status s = write_body(f);
  const bool write_failed = std::ferror(f) != 0;
  const bool close_failed = std::fclose(f) != 0;
  if (s.ok() && (write_failed || close_failed)) s = Status::error(path + ": write failed (disk full?)");
  if (s.ok() && std::rename(tmp.c_str(), path.c_str()) != 0)
    s = Status::error(path + ": cannot rename into place: " + std::strerror(errno));
  if (!s.ok()) std::remove(tmp.c_str());
  return s;
}

}  // namespace px
