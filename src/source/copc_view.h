// What a display shows of a COPC file (io/copc.h), read without the rest: the octree's nodes
// whose detail the display can show, and only those inside some view.
//
// The file is placed as the whole file would be (by its header's bounds, turned so that `up`
// is y: scene.h compute_placement), so each node's cube has a place in display space. The
// walk from the root reaches a child node when (a) its cube, widened by a quarter of a view
// and its points' splat radius, lies inside some view of the display (every camera of the
// array: the extreme slopes bound them, the projection being linear in the slope), and (b)
// its parent's point spacing (COPC's spacing / 2^level, or where the parent's points are
// too few to fill its grid, their occupancy spacing as lod.h measures it: kOccupancySpacing
// x edge / sqrt(points), a surface crossing the cube; placed) projects to more than
// tolerance_px view pixels at the child's nearest point: the parent's sample is coarser than
// the level of detail would choose there (lod_view.h: the coarsest level whose cells project
// to at most the tolerance; a node's spacing is its sampling grid's edge, as a level's cell
// is). COPC's nodes are additive, so the nodes read down to a depth are that depth's whole
// sample: the union of the walk is the level each region needs, finer where the scan is
// nearer the viewer.
//
// The points read get their radii as any file's do (FramePlacer: k-NN where the sample is
// sparse for the display, or --radii knn); their level of detail is made from the nodes
// themselves (source/copc_levels.h: --copc-levels) or built over them (docs/io-lod.md "COPC").
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/point_cloud.h"
#include "core/status.h"
#include "display/display.h"
#include "io/copc.h"
#include "scene/scene.h"
#include "splat/splat.h"

namespace px {

// What was read, against the file.
struct CopcReadStats {
  std::size_t nodes_read = 0, nodes = 0;    // the file's nodes: its chunks
  std::size_t points_read = 0, points = 0;  // the file's points: its header's
  std::size_t pages_read = 0;               // hierarchy pages read
  int depth_read = 0, depth = 0;            // the deepest level read; the deepest the pages read list
  double spacing = 0.0;                     // the root's spacing, file units
  // A remote file (http://, https://): the bytes fetched against the file's size.
  std::uint64_t bytes_fetched = 0, file_bytes = 0;
  // A window's loader (source/copc_loader.h): the walk and the decoding of this set, ms.
  double load_ms = 0.0;
};

struct CopcShown {
  PointCloud cloud;  // the nodes' points, in file coordinates (not turned), without radii
  std::vector<CopcNode> nodes;  // the nodes read, in the cloud's order (their points one after the other)
  CopcInfo info;                // the file's cube and spacing
  CopcReadStats stats;
  std::array<double, 3> min{}, max{};  // the file's bounds (its header's), file coordinates
};

// The header's bounds (file coordinates) turned as scene/color.h orient_up turns a cloud so
// that `up` is y: the bounds a placement of the turned file starts from.
std::pair<std::array<double, 3>, std::array<double, 3>> turned_bounds(const std::array<double, 3>& min, const std::array<double, 3>& max,
                                                                     Axis up);

// A node the display shows, and its largest magnification (display metres' pixels at its
// nearest corner over those at the zero-parallax plane; infinite for the root): how near it is.
struct CopcShownNode {
  CopcNode node;
  double magnification = 0.0;
};

// The rule above: the nodes of reader r (its pages read as the walk reaches them) that
// display d shows of the file placed by `placement` with `up` turned to y, seen under `pose`
// (the camera's motion, as splat.h moves the placed points: a window's orbit; none for
// render), at tolerance_px. In walk order (a node's ancestors before it). read_copc_shown and
// the window's loader (source/copc_loader.h) both choose by it.
StatusOr<std::vector<CopcShownNode>> select_copc_shown(CopcReader& r, const Display& d, const Placement& placement, Axis up,
                                                       double tolerance_px, const PointPose& pose = {});
// The coarsest of nodes (a walk's) whose points add up to at most max_points: level by level
// from the root, the nearest first within a level, stopping at the first that does not fit,
// so that a node kept keeps its ancestors. Ordered so.
std::vector<CopcShownNode> within_points(std::vector<CopcShownNode> nodes, std::uint64_t max_points);

// file: a COPC file's bytes (is_copc), name for errors. Reads what display d shows of it,
// placed by `fit` with `up` turned to y, at tolerance_px (> 0). Errors: the reader's, one line.
StatusOr<CopcShown> read_copc_shown(std::span<const char> file, const std::string& name, const Display& d, FitMode fit, Axis up,
                                    double tolerance_px);
// The same for a file by path, or by URL (http://, https://: read by range requests, so only
// the header, the chunk table, the pages walked and the nodes shown travel; the stats say the
// bytes fetched). nullopt when it is not a COPC file.
StatusOr<std::optional<CopcShown>> read_copc_shown(const std::string& path, const Display& d, FitMode fit, Axis up,
                                                   double tolerance_px);

}  // namespace px
