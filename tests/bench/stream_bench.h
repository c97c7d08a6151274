// What the stream's table programs (stream_sweep.cpp, stream_stages.cpp) share: a
// comma-separated list of numbers from the command line, and the milliseconds a call takes.
#pragma once

#include <chrono>
#include <cstdlib>
#include <functional>
#include <vector>

namespace px::bench {

inline std::vector<long> numbers(const char* s) {
  std::vector<long> v;
  for (const char* p = s; *p;) {
    v.push_back(std::atol(p));
    while (*p && *p != ',') ++p;
    if (*p) ++p;
  }
  return v;
}

inline double ms_of(const std::function<void()>& f) {
  const auto t = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace px::bench
