#include "io/file_io.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>

#include <csignal>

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

// A mapping's slot in the table the SIGBUS handler reads: claimed (used), then its range
// published (begin last, so a handler that sees begin sees end); cut once a page was replaced.
struct MappedFile::Guard {
  std::atomic<bool> used{false};
  std::atomic<std::uintptr_t> begin{0}, end{0};
  std::atomic<bool> cut{false};
};

namespace {

// Mappings open at once beyond this many are read whole instead (a window's loader holds
// one; a command, one or two).
constexpr std::size_t kGuards = 256;
MappedFile::Guard g_guards[kGuards];
std::uintptr_t g_page = 4096;
struct sigaction g_before {};  // the SIGBUS handler before ours (another library's, or the default)

// A SIGBUS at an address of a guarded mapping is a page past the file's new end: zero pages
// from there to the mapping's end (MAP_FIXED replaces those pages; every later page is past
// the end too), and the access runs again, on zeros. Only atomics and system calls here
// (mmap is not on POSIX's list of async-signal-safe functions, but on Linux it is the system
// call alone: no lock, nothing allocated in the process).
void on_sigbus(int sig, siginfo_t* info, void* context) {
  const auto at = reinterpret_cast<std::uintptr_t>(info->si_addr);
  for (MappedFile::Guard& g : g_guards) {
    const std::uintptr_t b = g.begin.load(std::memory_order_acquire);
    if (b == 0 || at < b) continue;
    const std::uintptr_t e = g.end.load(std::memory_order_acquire);
    if (at >= e) continue;
    const std::uintptr_t page = at & ~(g_page - 1);
    if (::mmap(reinterpret_cast<void*>(page), e - page, PROT_READ, MAP_PRIVATE | MAP_ANONYMOUS | MAP_FIXED, -1, 0) == MAP_FAILED)
      break;
    g.cut.store(true, std::memory_order_release);
    return;
  }
  // Not a guarded page: what would have happened without us.
  if (g_before.sa_flags & SA_SIGINFO) {
    if (g_before.sa_sigaction) return g_before.sa_sigaction(sig, info, context);
  } else if (g_before.sa_handler != SIG_DFL && g_before.sa_handler != SIG_IGN) {
    return g_before.sa_handler(sig);
  }
  ::signal(sig, SIG_DFL);  // the access faults again and ends the program, as SIGBUS does
}

void install_sigbus_handler() {
  g_page = std::uintptr_t(::sysconf(_SC_PAGESIZE));
  struct sigaction sa {};
  sa.sa_sigaction = on_sigbus;
  sa.sa_flags = SA_SIGINFO | SA_ONSTACK;
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGBUS, &sa, &g_before);
}

// A free slot for [p, p + n), or null when every slot is taken.
MappedFile::Guard* claim_guard(const void* p, std::size_t n) {
  static std::once_flag installed;
  std::call_once(installed, install_sigbus_handler);
  for (MappedFile::Guard& g : g_guards) {
    bool free = false;
    if (!g.used.compare_exchange_strong(free, true)) continue;
    g.cut.store(false, std::memory_order_relaxed);
    g.end.store(reinterpret_cast<std::uintptr_t>(p) + n, std::memory_order_release);
    g.begin.store(reinterpret_cast<std::uintptr_t>(p), std::memory_order_release);
    return &g;
  }
  return nullptr;
}

void free_guard(MappedFile::Guard* g) {
  g->begin.store(0, std::memory_order_release);
  g->end.store(0, std::memory_order_release);
  g->used.store(false, std::memory_order_release);
}

std::int64_t mtime_ns(const struct stat& st) { return std::int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec; }

}  // namespace

StatusOr<MappedFile> MappedFile::open(const std::string& path) {
  MappedFile m;
  m.path_ = path;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  struct stat st {};
  if (fd >= 0 && ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
    void* p = ::mmap(nullptr, std::size_t(st.st_size), PROT_READ, MAP_PRIVATE, fd, 0);
    Guard* g = p != MAP_FAILED ? claim_guard(p, std::size_t(st.st_size)) : nullptr;
    if (g) {
      ::madvise(p, std::size_t(st.st_size), MADV_SEQUENTIAL);  // read ahead; a hint only
      m.map_ = p;
      m.data_ = static_cast<const char*>(p);
      m.size_ = std::size_t(st.st_size);
      m.fd_ = fd;
      m.mtime_ns_ = mtime_ns(st);
      m.guard_ = g;
      return m;
    }
    if (p != MAP_FAILED) ::munmap(p, std::size_t(st.st_size));  // no slot to guard it: read whole below
    ::close(fd);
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
    : data_(o.data_), size_(o.size_), map_(o.map_), released_(o.released_), fallback_(std::move(o.fallback_)),
      path_(std::move(o.path_)), fd_(o.fd_), mtime_ns_(o.mtime_ns_), guard_(o.guard_) {
  if (!map_) data_ = fallback_.data();  // a moved vector keeps its buffer, but say so
  o.map_ = nullptr;
  o.data_ = nullptr;
  o.size_ = 0;
  o.fd_ = -1;
  o.guard_ = nullptr;
}

MappedFile::~MappedFile() {
  if (guard_) free_guard(guard_);
  if (map_) ::munmap(map_, size_);
  if (fd_ >= 0) ::close(fd_);
}

void MappedFile::release_before(std::size_t offset) {
  if (!map_) return;
  const std::size_t page = std::size_t(::sysconf(_SC_PAGESIZE));
  const std::size_t end = std::min(offset, size_) / page * page;  // whole pages only
  if (end <= released_) return;
  ::madvise(static_cast<char*>(map_) + released_, end - released_, MADV_DONTNEED);
  released_ = end;
}

Status MappedFile::intact() const {
  if (!map_) return ok_status();
  struct stat st {};
  const bool stated = ::fstat(fd_, &st) == 0;
  const std::string sizes =
      " (" + std::to_string(size_) + " bytes when opened, " + (stated ? std::to_string(st.st_size) + " now)" : "now unknown)");
  if (guard_->cut.load(std::memory_order_acquire)) return Status::error(path_ + ": cut short while it was read" + sizes);
  if (!stated || std::size_t(st.st_size) != size_ || mtime_ns(st) != mtime_ns_)
    return Status::error(path_ + ": changed while it was read" + sizes);
  return ok_status();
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
