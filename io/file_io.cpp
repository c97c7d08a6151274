#include "file_io.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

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
