#include "scene/neighbors.h"

#include <algorithm>
#include <cmath>

#include <flann/flann.hpp>
#include <pcl/common/eigen.h>
#include <tbb/parallel_for.h>

#include "core/status.h"

namespace px {

Neighborhoods estimate_neighborhoods(const PointCloud& cloud, int k, bool want_normals) {
  const std::size_t n = cloud.size();
  PX_ASSERT(n >= 2 && k >= 1 && k < kMaxNeighbors);
  const int kk = int(std::min<std::size_t>(std::size_t(k) + 1, n));  // +1: the point itself

  std::vector<float> xyz(n * 3);
  for (std::size_t i = 0; i < n; ++i) {
    xyz[3 * i] = cloud.x[i];
    xyz[3 * i + 1] = cloud.y[i];
    xyz[3 * i + 2] = cloud.z[i];
  }
  flann::Matrix<float> data(xyz.data(), n, 3);
  flann::Index<flann::L2_Simple<float>> index(data, flann::KDTreeSingleIndexParams(15));
  index.buildIndex();
  flann::SearchParams params;
  params.cores = 0;  // all cores (OpenMP)

  Neighborhoods out;
  out.spacing.assign(n, 0.0f);
  if (want_normals) out.normal.assign(n, {0.0f, 0.0f, 1.0f});

  // Queries in blocks bound the index/distance buffers to a few MB whatever n is.
  constexpr std::size_t kBlock = 1 << 16;
  std::vector<int> idx(kBlock * kk);
  std::vector<float> dist(kBlock * kk);
  for (std::size_t b0 = 0; b0 < n; b0 += kBlock) {
    const std::size_t bn = std::min(kBlock, n - b0);
    flann::Matrix<float> query(xyz.data() + 3 * b0, bn, 3);
    flann::Matrix<int> mi(idx.data(), bn, kk);
    flann::Matrix<float> md(dist.data(), bn, kk);
    index.knnSearch(query, mi, md, kk, params);
    tbb::parallel_for(std::size_t(0), bn, [&](std::size_t j) {
      const std::size_t i = b0 + j;
      // The first k results other than the point itself (with duplicates, the point
      // may not be among its own kk nearest).
      std::size_t nbr[kMaxNeighbors];
      int count = 0;
      double sum = 0.0;
      for (int t = 0; t < kk && count < kk - 1; ++t) {
        if (std::size_t(idx[j * kk + t]) == i) continue;
        nbr[count++] = std::size_t(idx[j * kk + t]);
        sum += std::sqrt(double(dist[j * kk + t]));
      }
      out.spacing[i] = count ? float(sum / count) : 0.0f;
      // The neighbourhood's own spread, without the point: the median distance between two
      // of its k neighbours. An isolated point (a floater, a noise return) is far from all of
      // them while they lie close together: its spacing, the size of its distance to the
      // cloud, is bounded by what they support (neighbors.h). The median, not the mean: a
      // second floater among the neighbours is in k - 1 of the k (k - 1) / 2 pairs.
      // Squared distances (the same median, one root); the median is only sought where more
      // than half the pairs are closer than spacing / kMaxSpacingPerSpread, where it bounds
      // the spacing (a surface point has a handful: its spacing is 0.7 of the spread).
      float pair[kMaxNeighbors * (kMaxNeighbors - 1) / 2];
      int pairs = 0, close = 0;
      const float bound = out.spacing[i] / kMaxSpacingPerSpread;
      for (int a = 0; a < count; ++a)
        for (int b = a + 1; b < count; ++b) {
          const float* p = &xyz[3 * nbr[a]];
          const float* q = &xyz[3 * nbr[b]];
          const float dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
          pair[pairs] = dx * dx + dy * dy + dz * dz;
          close += pair[pairs++] < bound * bound;
        }
      const int median = (pairs - 1) / 2;
      if (pairs > 0 && close > median) {
        std::nth_element(pair, pair + median, pair + pairs);
        if (pair[median] > 0.0f) out.spacing[i] = std::min(out.spacing[i], kMaxSpacingPerSpread * std::sqrt(pair[median]));
      }
      if (!want_normals) return;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (int t = 0; t < kk; ++t) mean += Eigen::Map<const Eigen::Vector3f>(&xyz[3 * std::size_t(idx[j * kk + t])]).cast<double>();
      mean /= kk;
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (int t = 0; t < kk; ++t) {
        const Eigen::Vector3d p = Eigen::Map<const Eigen::Vector3f>(&xyz[3 * std::size_t(idx[j * kk + t])]).cast<double>() - mean;
        cov += p * p.transpose();
      }
      if (!(cov.trace() > 0.0)) return;  // all neighbours coincide: keep +Z
      double lambda = 0.0;
      Eigen::Vector3d normal;
      pcl::eigen33(cov, lambda, normal);  // eigenvector of the smallest eigenvalue
      if (normal.z() < 0.0) normal = -normal;
      out.normal[i] = {float(normal.x()), float(normal.y()), float(normal.z())};
    });
  }

  // Coincident points: fall back to the median of the positive spacings.
  std::vector<float> positive;
  positive.reserve(n);
  for (float s : out.spacing) if (s > 0.0f) positive.push_back(s);
  if (!positive.empty()) {
    std::nth_element(positive.begin(), positive.begin() + positive.size() / 2, positive.end());
    const float median = positive[positive.size() / 2];
    for (float& s : out.spacing) if (!(s > 0.0f)) s = median;
  }
  return out;
}

}  // namespace px
