// Local neighbourhoods of a point cloud: k-nearest-neighbour spacing (splat radii) and
// surface normals, from one exact k-NN search (FLANN kd-tree, all cores).
// PCL and FLANN headers stay inside neighbors.cpp.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "core/point_cloud.h"

namespace px {

struct Neighborhoods {
  // Mean distance (metres, cloud units) from each point to its k nearest other points.
  // Points whose k neighbours all coincide with them get the cloud's median spacing.
  std::vector<float> spacing;
  // Unit normal per point (least-squares plane of the point and its neighbours, PCL's
  // eigen33), oriented towards +Z (the viewer). Empty unless asked for.
  std::vector<std::array<float, 3>> normal;
};

// k >= 1 neighbours per point (the point itself excluded). Cloud must have >= 2 points.
Neighborhoods estimate_neighborhoods(const PointCloud& cloud, int k, bool want_normals);

}  // namespace px
