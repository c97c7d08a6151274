// Local neighbourhoods of a point cloud: k-nearest-neighbour spacing (splat radii) and
// surface normals, from one exact k-NN search (FLANN kd-tree, all cores).
// PCL and FLANN headers stay inside neighbors.cpp.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "core/point_cloud.h"

namespace px {

// An isolated point's spacing is bounded by its neighbourhood's: at most kMaxSpacingPerSpread
// times the spread of its k neighbours (the median distance between two of them, the point
// left out). A point of a surface has its neighbours around it or, on an edge, beside it:
// its spacing is 0.70 of their spread at the median on the Stanford dragon, the bunny and
// autzen_trim, and below 1.0 (bunny), 1.6 (autzen) and 1.85 (dragon) for 99.9% of their
// points. A floater at distance D from a surface whose points have spacing s has a spacing
// of about D while its neighbours, a patch of that surface, keep a spread of about s / 0.70:
// it was drawn as a disc of radius D, and is now one of at most 2.9 s. The median, not the
// mean, so that up to two other floaters among its neighbours do not widen the bound; a
// cluster of more is a sparse cloud of its own and keeps its spacing. 2, not 1.5 (which
// kept the scores as well, docs/io-lod.md "Isolated points"): clear of the surfaces' 99.9th
// percentiles, it bounds 355 of the dragon's own 437,645 points (1.5: 884) and 30 of
// autzen's 110,000 (1.5: 167).
inline constexpr float kMaxSpacingPerSpread = 2.0f;
inline constexpr int kMaxNeighbors = 32;  // k's bound (each point's neighbours in arrays on the stack)

struct Neighborhoods {
  // Mean distance (metres, cloud units) from each point to its k nearest other points,
  // bounded as above. Points whose k neighbours all coincide with them get the cloud's
  // median spacing.
  std::vector<float> spacing;
  // Unit normal per point (least-squares plane of the point and its neighbours, PCL's
  // eigen33), oriented towards +Z (the viewer). Empty unless asked for.
  std::vector<std::array<float, 3>> normal;
};

// 1 <= k < kMaxNeighbors neighbours per point (the point itself excluded). Cloud must have >= 2 points.
Neighborhoods estimate_neighborhoods(const PointCloud& cloud, int k, bool want_normals);

}  // namespace px
