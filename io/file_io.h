// Whole-file reads and all-or-nothing writes.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/status.h"

namespace px {

// Reads the whole file; an error names the path and what failed.
StatusOr<std::vector<char>> read_file(const std::string& path);

// Writes path whole or not at all: write_body streams into a temporary file next to path
// (same directory, so the rename is atomic), which is renamed over path only if write_body
// and the close succeed; otherwise it is removed and path is untouched.
Status write_file_atomic(const std::string& path, const std::function<Status(std::FILE*)>& write_body);

}  // namespace px
