// The integral-imaging display and its virtual camera array (docs/geometry.md sec. 1-2, 5).
//
// World units are metres. The lens array lies in the plane Z = 0 (the zero-parallax plane,
// ZPP), centred on the origin, X right, Y up, the viewer on +Z. Camera (a, b) of the
// nx x ny grid sits on the plane Z = D (a counted from the left, b from the top) and every
// camera's image plane is the lens-array rectangle (an off-axis frustum, paper eq. 1-2).
//
//   EIA (panel) pixels        R_x x R_y            e.g. 3840 x 2160
//   lens pitch in pixels      r_x x r_y = views    e.g. 80 x 80 (one view per pixel under a lens)
//   lenses = view size        L_x = floor(R_x / r_x) x L_y = floor(R_y / r_y)   e.g. 48 x 27
//
// Pixels are square (pitch = panel_width_m / R_x). When R_x is not a multiple of r_x the
// rightmost R_x mod r_x columns (and bottom rows likewise) are not under a whole lens: they
// are left at the background colour and the lens array, which defines the ZPP rectangle,
// is the L_x r_x x L_y r_y pixels from the top-left corner.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/status.h"

namespace px {

// A view of the camera grid: a column from the left, b row from the top. Views of a grid
// nx wide are stored row after row: index(nx) = b * nx + a (ViewSet, a frame's depths, eval's
// per-view lists).
struct ViewId {
  int a = 0, b = 0;
  friend bool operator==(ViewId, ViewId) = default;
  std::size_t index(int nx) const { return std::size_t(b) * std::size_t(nx) + std::size_t(a); }
  static ViewId at(std::size_t index, int nx) { return {int(index % std::size_t(nx)), int(index / std::size_t(nx))}; }
};

// A lens of the array: l column from the left, m row from the top. It is pixel (l, m) of
// every view; the EIA pixels under it are [l r_x, (l + 1) r_x) x [m r_y, (m + 1) r_y).
struct LensId {
  int l = 0, m = 0;
  friend bool operator==(LensId, LensId) = default;
};

// The EIA pixel under `lens` that shows view v (a lens inverts its image: docs/geometry.md
// sec. 5): x = l r_x + r_x - 1 - a, y = m r_y + r_y - 1 - b.
struct EiaPixel {
  int x = 0, y = 0;
};

// The four corner views MDIBR takes as references, in the order a frame stores them.
enum class Corner { TopLeft = 0, TopRight = 1, BottomLeft = 2, BottomRight = 3 };
inline constexpr Corner kCorners[4] = {Corner::TopLeft, Corner::TopRight, Corner::BottomLeft, Corner::BottomRight};
inline constexpr std::size_t index_of(Corner c) { return std::size_t(c); }

// A panel's place in a wall of of_x x of_y identical panels: column at_x from the left, row
// at_y from the top, gap_x_m and gap_y_m between neighbours' lens arrays (the bezels: 0, edge
// to edge). The viewing zone, the fit and every view's camera are the wall's, so each view of
// this panel is its part (its lenses) of the wall's view, and what falls in a gap is hidden,
// as behind a window's frame. 1 x 1: a panel alone.
struct Tile {
  int of_x = 1, of_y = 1, at_x = 0, at_y = 0;
  double gap_x_m = 0.0, gap_y_m = 0.0;
  bool alone() const { return of_x == 1 && of_y == 1; }
  friend bool operator==(const Tile&, const Tile&) = default;
};

struct Display {
  int panel_px_x = 3840, panel_px_y = 2160;  // EIA resolution
  int lens_px_x = 80, lens_px_y = 80;        // lens pitch in pixels = view grid nx x ny
  double fov_deg = 40.0;                     // horizontal field of view of the viewing zone
  double viewing_distance_m = 2.0;           // D; +infinity: parallel camera array
  double panel_width_m = 0.3456;             // physical width of the R_x pixels
  Tile tile;                                 // its place in a wall (the default: alone)

  int views_x() const { return lens_px_x; }
  int views_y() const { return lens_px_y; }
  int view_count() const { return views_x() * views_y(); }
  int lenses_x() const { return panel_px_x / lens_px_x; }  // = width of every view, pixels
  int lenses_y() const { return panel_px_y / lens_px_y; }
  bool infinite_distance() const { return std::isinf(viewing_distance_m); }
  double pixel_pitch_m() const { return panel_width_m / panel_px_x; }
  // The ZPP rectangle (the lens array), metres.
  double zpp_width_m() const { return double(lenses_x()) * lens_px_x * pixel_pitch_m(); }
  double zpp_height_m() const { return double(lenses_y()) * lens_px_y * pixel_pitch_m(); }
  // The wall's ZPP rectangle, its gaps included (this panel's alone), metres: what a cloud is
  // fitted into.
  double wall_width_m() const { return zpp_width_m() * tile.of_x + tile.gap_x_m * (tile.of_x - 1); }
  double wall_height_m() const { return zpp_height_m() * tile.of_y + tile.gap_y_m * (tile.of_y - 1); }
  // This panel's ZPP centre in the wall's (X right, Y up), metres; 0 for a panel alone. A
  // point projects to u = ((x_s - tile_x_m) / W + 0.5) L_x in this panel's views.
  double tile_x_m() const { return (tile.at_x + 0.5 - 0.5 * tile.of_x) * (zpp_width_m() + tile.gap_x_m); }
  double tile_y_m() const { return (0.5 * tile.of_y - tile.at_y - 0.5) * (zpp_height_m() + tile.gap_y_m); }
  // tan of the half field of view across the viewing zone, per axis. The vertical one
  // follows from the lens shape (same lens gap): tan(fov_y / 2) = tan(fov / 2) r_y / r_x.
  double tan_half_fov_x() const { return std::tan(fov_deg * M_PI / 360.0); }
  double tan_half_fov_y() const { return tan_half_fov_x() * lens_px_y / lens_px_x; }

  // Camera slope s = t / D: the camera sits at (s_x D, s_y D, D). For D = infinity the
  // camera is parallel, looking along (s_x, s_y, -1) (docs/geometry.md sec. 2).
  double slope_x(int a) const { return tan_half_fov_x() * (2.0 * (a + 0.5) / views_x() - 1.0); }
  double slope_y(int b) const { return tan_half_fov_y() * (1.0 - 2.0 * (b + 0.5) / views_y()); }
  EiaPixel eia_pixel(LensId lens, ViewId v) const {
    return {lens.l * lens_px_x + lens_px_x - 1 - v.a, lens.m * lens_px_y + lens_px_y - 1 - v.b};
  }
  ViewId corner(Corner c) const {
    const bool right = c == Corner::TopRight || c == Corner::BottomRight;
    const bool bottom = c == Corner::BottomLeft || c == Corner::BottomRight;
    return {right ? views_x() - 1 : 0, bottom ? views_y() - 1 : 0};
  }
};

// Every view of the grid, row after row (index order).
std::vector<ViewId> all_views(const Display& d);

// The paper's Table 1 (3840 x 2160, 80 x 80 views, 40 degrees, 2 m). The paper does not
// state the panel's size; we assume a 15.6-inch 4K panel with 90 um pixels: 0.3456 m wide.
Display paper_display();

// Rejects what cannot be rendered, naming the field: non-positive or non-finite sizes, a
// panel over kMaxPanelSide per side or kMaxPanelPixels in all, a lens larger than the panel
// (more views than pixels), fov outside (0, 180) degrees, D <= 2 x the near distance, a pixel
// pitch under kMinPixelPitchM (docs/robustness.md); a tile outside its wall (at >= of), a wall
// of more than kMaxWallPanels per side, or a tile whose panel does not hold whole lenses (the
// wall's lens grid would break at its borders).
inline constexpr int kMaxWallPanels = 256;
inline constexpr int kMaxPanelSide = 1 << 16;
inline constexpr std::int64_t kMaxPanelPixels = std::int64_t(1) << 28;
inline constexpr double kMinPixelPitchM = 1e-7;
Status validate(const Display& d);

// Loads "paper" or a JSON file shaped like report.json's "display" object:
// {"panel_px": [W, H], "lens_px": [x, y], "views": [nx, ny] (optional, must equal lens_px),
//  "fov_deg": f, "viewing_distance_m": D or null (infinite), "panel_width_m": w,
//  "tile": {"of": [C, R], "at": [c, r], "gap_m": G or [Gx, Gy]} (optional: one panel of a
//  wall, Tile; gap_m optional, 0 by default)}.
StatusOr<Display> load_display(const std::string& preset_or_path);
StatusOr<Display> parse_display_json(const std::string& text, const std::string& source);
std::string display_to_json(const Display& d);  // the object above, one line

// The same physical display (the same ZPP rectangle, cameras and field of view) with w x h
// lenses, so that every view is w x h pixels (eval's --view-size; the EIA is never built).
// An error ("WxH: ...") when the size is not positive or too large for the lens pitch.
StatusOr<Display> with_view_size(const Display& d, int w, int h);

// A point's projection into view (a, b), the closed form of docs/geometry.md sec. 3.
// m = D / (D - Z) is the magnification onto the ZPP (1 for D = infinity) and
// q = -Z m = D (1 - D / z) the parallax depth: 0 on the ZPP, negative in front, monotonic
// (smaller q = nearer). Screen x_s = X m + s_x q; u = (x_s / W + 0.5) L_x (pixels from the
// left edge of the view), v = (0.5 - y_s / H) L_y (from the top).
struct Projection {
  double u = 0, v = 0, q = 0, m = 1;
  bool visible = false;  // false when the point is not in front of the near plane
};
inline constexpr double kNearPlaneM = 0.01;  // distance from the camera plane, finite D
Projection project(const Display& d, ViewId view, double X, double Y, double Z);

// The same projection as a GLM clip-space matrix (OpenGL conventions; NDC x, y in [-1, 1]
// over the ZPP rectangle, x right, y up). Finite D: off-axis frustum times the camera
// translation; D = infinity: the oblique parallel projection x_s = X - s_x Z.
// near/far: distances from the camera plane (finite D), or the -Z range (infinite D).
glm::dmat4 view_projection(const Display& d, ViewId view, double near_m, double far_m);

}  // namespace px
