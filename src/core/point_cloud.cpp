#include "core/point_cloud.h"

#include <algorithm>

#include "core/status.h"

namespace px {
namespace {

// The least and greatest of v, 16 lanes at a time (a plain loop the compiler vectorises;
// std::minmax_element's branches do not, and a 30 M point scan asks for its bounds often).
// Values are finite (the readers drop the rest), so the order of the comparisons is free.
void min_max(const float* p, std::size_t n, float& lo, float& hi) {
  constexpr std::size_t kLanes = 16;
  float l[kLanes], h[kLanes];
  std::fill(l, l + kLanes, p[0]);
  std::fill(h, h + kLanes, p[0]);
  const std::size_t whole = n - n % kLanes;
  for (std::size_t i = 0; i < whole; i += kLanes)
    for (std::size_t k = 0; k < kLanes; ++k) {
      l[k] = p[i + k] < l[k] ? p[i + k] : l[k];
      h[k] = p[i + k] > h[k] ? p[i + k] : h[k];
    }
  for (std::size_t i = whole; i < n; ++i) {
    l[0] = std::min(l[0], p[i]);
    h[0] = std::max(h[0], p[i]);
  }
  lo = *std::min_element(l, l + kLanes);
  hi = *std::max_element(h, h + kLanes);
}

}  // namespace

Bounds bounds(const PointCloud& cloud) { return bounds(cloud, 0, cloud.size()); }

Bounds bounds(const PointCloud& cloud, std::size_t begin, std::size_t end) {
  PX_ASSERT(begin < end && end <= cloud.size());
  Bounds b;
  const std::vector<float>* axes[3] = {&cloud.x, &cloud.y, &cloud.z};
  for (int k = 0; k < 3; ++k) min_max(axes[k]->data() + begin, end - begin, b.min[k], b.max[k]);
  return b;
}

}  // namespace px
