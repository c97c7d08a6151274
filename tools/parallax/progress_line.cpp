#include "progress_line.h"

#include <unistd.h>

#include <cstdio>

namespace px::cli {

ProgressLine::ProgressLine(bool enabled) : enabled_(enabled && ::isatty(2)) {}

void ProgressLine::operator()(const std::string& what, std::size_t done, std::size_t total) {
  if (!enabled_) return;
  std::lock_guard lock(mutex_);
  const int pct = int(100 * done / total);
  if (pct == last_ && what == last_what_) return;
  if (what != last_what_) started_ = std::chrono::steady_clock::now();
  last_ = pct;
  last_what_ = what;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  char rate[32] = "";
  if (s > 0.2) {
    const double r = double(done) / s;
    if (r >= 1e6) std::snprintf(rate, sizeof rate, ", %.1f M/s", r / 1e6);
    else std::snprintf(rate, sizeof rate, ", %.0f/s", r);
  }
  std::fprintf(stderr, "\r%s: %zu / %zu (%d%%%s)   %s", what.c_str(), done, total, pct, rate, done == total ? "\n" : "");
  std::fflush(stderr);
}

}  // namespace px::cli
