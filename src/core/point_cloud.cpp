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

namespace {

template <typename T>
void compact(std::vector<T>& v, std::span<const std::uint8_t> keep) {
  if (v.empty()) return;
  PX_ASSERT(v.size() == keep.size());
  std::size_t to = 0;
  for (std::size_t i = 0; i < keep.size(); ++i)
    if (keep[i]) v[to++] = v[i];
  v.resize(to);
}

}  // namespace

std::size_t keep_points(PointCloud& c, std::span<const std::uint8_t> keep) {
  PX_ASSERT(keep.size() == c.size());
  for (auto* v : {&c.x, &c.y, &c.z, &c.radius, &c.intensity, &c.scan_angle}) compact(*v, keep);
  for (auto* v : {&c.classification, &c.class_flags, &c.return_number, &c.return_count}) compact(*v, keep);
  compact(c.color, keep);
  compact(c.gps_time, keep);
  compact(c.color16, keep);
  compact(c.nir, keep);
  return c.size();
}

void clear_file_columns(PointCloud& c) {
  for (auto* v : {&c.intensity, &c.scan_angle}) v->clear();
  for (auto* v : {&c.classification, &c.class_flags, &c.return_number, &c.return_count}) v->clear();
  c.gps_time.clear();
  c.color16.clear();
  c.nir.clear();
  c.quantization.reset();
}

void release_lidar_columns(PointCloud& c) {
  for (auto* v : {&c.classification, &c.class_flags, &c.return_number, &c.return_count}) std::vector<std::uint8_t>().swap(*v);
  std::vector<float>().swap(c.scan_angle);
  std::vector<double>().swap(c.gps_time);
  std::vector<Rgb16>().swap(c.color16);
  std::vector<std::uint16_t>().swap(c.nir);
}

Bounds bounds(const PointCloud& cloud) { return bounds(cloud, 0, cloud.size()); }

Bounds bounds(const PointCloud& cloud, std::size_t begin, std::size_t end) {
  PX_ASSERT(begin < end && end <= cloud.size());
  Bounds b;
  const std::vector<float>* axes[3] = {&cloud.x, &cloud.y, &cloud.z};
  for (int k = 0; k < 3; ++k) min_max(axes[k]->data() + begin, end - begin, b.min[k], b.max[k]);
  return b;
}

}  // namespace px
