#include "scene/neighbors.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace px {
namespace {

TEST(Neighborhoods, GridSpacingAndTiltedPlaneNormals) {
  // A 40 x 40 grid, spacing 0.01, on the plane z = 0.5 x (normal (-0.5, 0, 1) / |.|).
  PointCloud c;
  for (int j = 0; j < 40; ++j)
    for (int i = 0; i < 40; ++i) {
      const float x = 0.01f * float(i), y = 0.01f * float(j);
      c.push(x, y, 0.5f * x);
    }
  const Neighborhoods n = estimate_neighborhoods(c, 8, true);
  const std::size_t mid = 20 * 40 + 20;
  // In-plane spacing along x is 0.01 * sqrt(1.25); the 8 neighbours: 2 at 0.01, 2 at
  // 0.01 sqrt(1.25), 4 diagonals at 0.01 sqrt(2.25).
  const double want = 0.01 * (2 + 2 * std::sqrt(1.25) + 4 * std::sqrt(2.25)) / 8;
  EXPECT_NEAR(n.spacing[mid], want, 1e-6);
  const double k = 1 / std::sqrt(1.25);
  EXPECT_NEAR(n.normal[mid][0], -0.5 * k, 1e-4);
  EXPECT_NEAR(n.normal[mid][1], 0.0, 1e-4);
  EXPECT_NEAR(n.normal[mid][2], k, 1e-4);  // oriented towards the viewer (+Z)
}

TEST(Neighborhoods, CoincidentPointsFallBackToTheMedianSpacing) {
  // Two lines far apart, 20 points 1 apart and 10 points 0.1 apart, and ten copies of one
  // point. Mean spacings of 4 neighbours: line A 2.5, 1.75, 1.5 x 16, 1.75, 2.5; line B
  // 0.25, 0.175, 0.15 x 6, 0.175, 0.25. Sorted, the 30 positive spacings have 1.5 at index
  // 15 (the median), unlike their minimum (0.15), mean (1.14) or maximum (2.5).
  PointCloud c;
  for (int i = 0; i < 20; ++i) c.push(float(i), 0, 0);
  for (int i = 0; i < 10; ++i) c.push(0.1f * float(i), 50, 0);
  for (int i = 0; i < 10; ++i) c.push(100, 100, 100);  // ten copies of one point
  const Neighborhoods n = estimate_neighborhoods(c, 4, false);
  EXPECT_TRUE(n.normal.empty());
  EXPECT_NEAR(n.spacing[10], 1.5f, 1e-5);  // neighbours at 1, 1, 2, 2
  EXPECT_NEAR(n.spacing[25], 0.15f, 1e-6);  // neighbours at 0.1, 0.1, 0.2, 0.2
  for (std::size_t i = 30; i < 40; ++i) EXPECT_EQ(n.spacing[i], 1.5f) << i;
}

TEST(Neighborhoods, AnIsolatedPointIsBoundedByItsNeighbourhoodsSpread) {
  // A 21 x 21 grid, spacing h = 0.01, at z = 0, and one point 50 h above its centre. Its 8
  // nearest: the foot F, the 4 axis neighbours A of F (h from F) and 3 of its 4 diagonal
  // neighbours D (ties: any 3), all about 0.5 away. Their 28 pair distances: h x 10 (F-A,
  // A-D), sqrt 2 h x 7 (F-D, adjacent A-A), 2 h x 4, sqrt 5 h x 6, 2 sqrt 2 h x 1; the 14th
  // smallest (the median) is sqrt 2 h, so the floater's spacing is 2 sqrt 2 h, not 0.5.
  PointCloud c;
  for (int j = 0; j <= 20; ++j)
    for (int i = 0; i <= 20; ++i) c.push(0.01f * float(i), 0.01f * float(j), 0.0f);
  c.push(0.1f, 0.1f, 0.5f);
  const Neighborhoods n = estimate_neighborhoods(c, 8, false);
  const std::size_t floater = c.size() - 1;
  EXPECT_NEAR(n.spacing[floater], kMaxSpacingPerSpread * std::sqrt(2.0) * 0.01, 1e-6);
  // The grid itself, corners and edges included, keeps its mean 8-NN distances (brute force).
  for (std::size_t p = 0; p < floater; ++p) {
    std::vector<double> d;
    for (std::size_t q = 0; q < floater; ++q)
      if (q != p) d.push_back(std::hypot(double(c.x[p] - c.x[q]), double(c.y[p] - c.y[q])));
    std::partial_sort(d.begin(), d.begin() + 8, d.end());
    double mean = 0;
    for (int t = 0; t < 8; ++t) mean += d[std::size_t(t)] / 8;
    ASSERT_NEAR(n.spacing[p], mean, 1e-6) << p;
  }
}

}  // namespace
}  // namespace px
