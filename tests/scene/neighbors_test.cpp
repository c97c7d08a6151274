#include "scene/neighbors.h"

#include <cmath>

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
  PointCloud c;
  for (int i = 0; i < 20; ++i) c.push(float(i), 0, 0);
  for (int i = 0; i < 10; ++i) c.push(100, 100, 100);  // ten copies of one point
  const Neighborhoods n = estimate_neighborhoods(c, 4, false);
  EXPECT_TRUE(n.normal.empty());
  EXPECT_GT(n.spacing.back(), 0.0f);
  EXPECT_NEAR(n.spacing[10], 1.5f, 1e-5);  // neighbours at 1, 1, 2, 2
}

}  // namespace
}  // namespace px
