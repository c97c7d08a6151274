// Order statistics of measurements (frame times, per-view scores): one rule everywhere.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace px {

// The p-quantile (p in [0, 1]) as the sample nearest to rank p (n - 1), halves rounded up;
// 0 for no samples.
inline double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double rank = std::clamp(p, 0.0, 1.0) * double(v.size() - 1);
  return v[std::min(v.size() - 1, std::size_t(rank + 0.5))];
}

// The median: the mean of the two middle samples of an even count; 0 for no samples.
inline double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace px
