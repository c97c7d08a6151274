// Progress of long work on a terminal (core/progress.h's callbacks, shown).
#pragma once

#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

namespace px::cli {

// A progress line on a terminal, rewritten in place; nothing when stderr is not a terminal.
// "what: done / total (pct%, rate/s)" on stderr when it is a terminal, redrawn as the
// percentage changes; the rate (items per second since `what` began) once it has run 0.2 s.
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled);
  void operator()(const std::string& what, std::size_t done, std::size_t total);

 private:
  bool enabled_;
  std::mutex mutex_;
  int last_ = -1;
  std::string last_what_;
  std::chrono::steady_clock::time_point started_;
};


}  // namespace px::cli
