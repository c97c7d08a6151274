// Looking Glass quilts: the views of a horizontal camera array tiled into one image
// (docs/viewer.md).
//
// The cameras are one row of the views of a Display with lens_px = (N, N) and panel_px =
// (W N, H N) (quilt_display): N off-axis frustums on one ZPP rectangle of the views' aspect
// (so their pixels are square), view a counted from the left, every view W x H. The row is
// quilt_row(): the centre row, at vertical slope 0 for an odd N; for an even N half a row
// below it (slope -tan(cone / 2) / N: 0.44 degrees for 48 views of a 40-degree cone). The quilt has `columns` x `rows` tiles (rows = ceil(N / columns)); view 0,
// the leftmost camera, is the bottom-left tile, then left to right and upwards: view i is in
// column i mod columns, row i / columns counted from the bottom. Tiles past view N - 1 are
// black. Looking Glass software reads the layout from the file name:
// NAME_qs{columns}x{rows}a{W/H}.png.
#pragma once

#include <string>

#include "core/image.h"
#include "core/status.h"
#include "display/display.h"
#include "interleave/interleave.h"
#include "lod/lod.h"
#include "render/render_settings.h"

namespace px {

struct QuiltLayout {
  int views = 0, columns = 0, rows = 0;  // rows = ceil(views / columns)
  int view_w = 0, view_h = 0;            // pixels of one view (tile)
  int width() const { return columns * view_w; }
  int height() const { return rows * view_h; }
  double aspect() const { return double(view_w) / view_h; }
};

// The layout of `views` tiles in `columns`; an error naming the field when a number is not
// positive or columns exceed views.
StatusOr<QuiltLayout> quilt_layout(int views, int columns, int view_w, int view_h);

// The display whose views include the quilt's cameras: lens_px = (N, N), panel_px = (W N, H N),
// fov_deg = cone_deg, the viewing distance and ZPP width given (validated as a display,
// except for its total pixel count: its EIA is never built).
StatusOr<Display> quilt_display(const QuiltLayout& q, double cone_deg, double viewing_distance_m, double zpp_width_m);
// The row of that display's views that are the cameras: N / 2.
int quilt_row(const QuiltLayout& q);

// The quilt of a display-space cloud (radius and colour), its cameras rendered by the frame
// renderer with `settings` (its method: MVR splats every camera; MDIBR warps them from the
// display's four corner references; PRR lights them from the display's voxels, coarser in
// depth at a large quilt's cameras: render/prr.h kPrrMaxVoxels).
// levels: cloud's level of detail made elsewhere (a COPC file's: source/copc_levels.h), rendered
// from where the settings' level of detail is on.
Image<Rgba8> render_quilt(const QuiltLayout& q, const Display& d, const PointCloud& cloud, const RenderSettings& settings,
                          const Lod* levels = nullptr);

// The top-left pixel of view i's tile in the quilt.
struct TileOrigin {
  int x = 0, y = 0;
};
TileOrigin tile_origin(const QuiltLayout& q, int view);

// The quilt from views (nx = N, ny = 1, each W x H: the cameras in order).
Image<Rgba8> tile_quilt(const QuiltLayout& q, const ViewSet& views);

// "NAME_qs{C}x{R}a{aspect}.png", the aspect with up to 4 decimals, trailing zeros dropped
// (420 x 560: a0.75; 16 x 9: a1.7778; square: a1).
std::string quilt_file_name(const std::string& name, const QuiltLayout& q);

}  // namespace px
