#include "core/point_cloud.h"

#include <algorithm>

#include "core/status.h"

namespace px {

Bounds bounds(const PointCloud& cloud) {
  PX_ASSERT(cloud.size() > 0);
  Bounds b;
  const std::vector<float>* axes[3] = {&cloud.x, &cloud.y, &cloud.z};
  for (int k = 0; k < 3; ++k) {
    auto [lo, hi] = std::minmax_element(axes[k]->begin(), axes[k]->end());
    b.min[k] = *lo;
    b.max[k] = *hi;
  }
  return b;
}

}  // namespace px
