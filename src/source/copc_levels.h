// A level of detail made from a COPC file's nodes (source/copc_view.h reads them), without a
// build: the file's octree is already one.
//
// COPC's nodes are additive (a node adds points to those of its ancestors), lod.h's levels are
// each complete, so level j (finest first) is the union of the nodes read at depth <= D - j,
// D the deepest read: the finest is every point read. A level's points are grouped by lod.h's
// chunks, the nodes at kChunkDepth of the COPC cube placed (COPC's cube is the octree's cube:
// a node at depth >= kChunkDepth lies in one chunk, a shallower one's points go to theirs by
// position), a counting sort by chunk in the order read, chunks in Morton order; chunk_bounds
// are their points' tight bounds. No point is moved, merged or averaged.
//
// Radii. A point's sample spacing at level j is that of the deepest read node around it at a
// depth <= D - j (the nodes read form a tree from the root, so that node is on its path): the
// node's spacing, COPC's spacing / 2^depth, or where the node holds kSpacingCellPoints points
// or more and they cannot fill its grid, their occupancy spacing (kOccupancySpacing x edge /
// sqrt(points), lod.h's rule, as select_copc_shown reads); its radius is kLodRadiusPerCell x
// that. Points that come with radii (FramePlacer's k-NN radii, given where the sample is
// sparse for the display: lod_view.h needs_point_radii) keep theirs on the finest level, and
// at coarser levels take the larger of theirs and the spacing's. A level's cell (what views
// choose levels by) is the median of its points' spacings.
#pragma once

#include <cstddef>
#include <vector>

#include "core/point_cloud.h"
#include "core/status.h"
#include "io/copc.h"
#include "lod/lod.h"
#include "scene/scene.h"

namespace px {

// The nodes read from a COPC file, as a cloud holds their points: one after the other in this
// order (CopcReader::read), with what places their cube.
struct CopcNodesRead {
  std::vector<CopcNode> nodes;
  CopcInfo info;           // the cube (centre, half edge) and the root's spacing, file units
  Axis up = Axis::Z;       // the axis turned to y (source/copc_view.h turned_bounds)
};

// The levels of `placed` (the nodes' points in their order, placed by `placement` after the turn
// of `read.up`; colour; radii for every point or none). Errors: the points do not add up to the
// nodes' (a point dropped on the way), or the cloud is empty.
StatusOr<Lod> lod_from_copc(const PointCloud& placed, const CopcNodesRead& read, const Placement& placement);

}  // namespace px
