// Whole-file reads and all-or-nothing writes.
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "core/point_cloud.h"
#include "core/status.h"

namespace px {

// Reads the whole file; an error names the path and what failed.
StatusOr<std::vector<char>> read_file(const std::string& path);

// A file's bytes for a reader that goes through them once, front to back: mapped read-only
// (no copy; pages come in as the reader reaches them), or read whole where the file cannot be
// mapped (a pipe, an empty file). Peak memory stays near what the reader builds, not the file
// plus it.
//
// A mapping is guarded against the file being cut short under it (another program rewriting
// it, a download restarted): a page past the file's new end would end the program with
// SIGBUS. Instead, a SIGBUS handler (installed once, for the mappings open at the time; any
// other SIGBUS goes to the handler before it, or ends the program as it would have) maps zero
// pages from the faulting page to the mapping's end and marks the file cut, so the reader goes
// on through zeros it checks as any bytes, and intact() says what happened. Every reader of a
// MappedFile calls intact() once it is done with the bytes (and before it trusts what it made
// of them): a result made from a file cut or changed while it was read is never used.
class MappedFile {
 public:
  static StatusOr<MappedFile> open(const std::string& path);
  MappedFile(MappedFile&& other) noexcept;
  MappedFile& operator=(MappedFile&&) = delete;
  MappedFile(const MappedFile&) = delete;
  ~MappedFile();

  std::span<const char> bytes() const { return {data_, size_}; }
  // The reader is done with bytes before offset: hand their pages back to the kernel (drops
  // them from this process's resident set; reading them again still works, from the file).
  void release_before(std::size_t offset);
  // Ok while the bytes read are the file's as it was opened: an error naming the path when a
  // page was found cut off (the file made shorter under the mapping: "PATH: cut short while
  // it was read (N bytes when opened, M now)"), or the file's size or modification time is no
  // longer what it was at open ("PATH: changed while it was read"). One fstat of the file. A
  // file read whole is always intact (its bytes are ours).
  Status intact() const;

  struct Guard;  // the mapping's slot in the SIGBUS handler's table (file_io.cpp)

 private:
  MappedFile() = default;
  const char* data_ = nullptr;
  std::size_t size_ = 0;
  void* map_ = nullptr;          // the mapping, when mapped
  std::size_t released_ = 0;     // bytes before this were handed back
  std::vector<char> fallback_;   // the bytes, when read instead
  std::string path_;
  int fd_ = -1;                  // kept open, for intact()'s fstat
  std::int64_t mtime_ns_ = 0;    // the file's at open
  Guard* guard_ = nullptr;       // when mapped
};

// Reserves exactly n points (and colours) in cloud, asking the kernel to back large arrays
// with 2 MiB transparent huge pages: first-touch page faults are what filling fresh memory
// costs most (80 MB of points are 20,000 4 KiB faults, several microseconds each under a
// hypervisor, more than the whole binary PLY parse). A hint: ignored where THP is off.
void reserve_points(PointCloud& cloud, std::size_t n, bool color);
// The same for any fresh array of `bytes` at data (a reader's other columns).
void prepare_pages(const void* data, std::size_t bytes);

// Writes path whole or not at all: write_body streams into a temporary file next to path
// (same directory, so the rename is atomic), which is renamed over path only if write_body
// and the close succeed; otherwise it is removed and path is untouched.
Status write_file_atomic(const std::string& path, const std::function<Status(std::FILE*)>& write_body);

}  // namespace px
