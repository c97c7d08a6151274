// A warping method's frame, planned once and executed by either backend (the frontend
// decides, the backend executes): mdibr.cpp's stages on the CPU, src/gl's shaders on the GPU
// run the same plan, so they warp alike. plan_warp reads everything the plan needs from the
// points (their depth range: the background plane and the guard band) and from the display
// and the settings (sizes, margins, the references' slopes, the area warp or not); a backend
// derives nothing of its own.
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <utility>
#include <vector>

#include "core/image.h"
#include "display/display.h"
#include "holes/holes.h"
#include "render/render_settings.h"
#include "splat/view_points.h"

namespace px {

// What a warped frame reports: the holes filled and the points splatted into the references.
// A backend may leave the hole counts on its device (holes_on_device: holes is empty), to be
// read back only when asked for (FrameBackend::read_hole_counts), and the points splatted
// (splatted_on_device: points_splatted is 0; FrameBackend::read_points_splatted).
struct WarpStats {
  HoleStats holes;
  std::size_t points_splatted = 0;  // over the references
  bool holes_on_device = false;
  bool splatted_on_device = false;
};

// Whether settings warp by the area warp (fast quality at a reference scale above 1, any
// warping method but mdibr-paper, which point-samples), on either backend.
bool uses_area_warp(const RenderSettings& settings);

// The numbers a warping method's frame is warped with at S x the view size (high quality; the
// area warp: S = 1).
struct WarpGeometry {
  int W = 0, H = 0;        // the references and targets, subpixels: L_x S x L_y S
  float kx = 0, ky = 0;    // subpixels per metre on the ZPP
  float join = 0;          // neighbouring samples within this depth are one surface (metres)
  float q_background = 0;  // the background plane: just behind the farthest point
};
WarpGeometry warp_geometry(const ViewPoints& points, const Display& d, int S);

// View pixels each reference carries beyond its view's frame on each side (its guard band):
// as far as the farthest (or nearest) point moves between the first and the last view of
// the grid, at most a quarter of the view each way. Without it, what a top reference's frame
// crops (the top of a backdrop) reaches the views below only from the bottom references, and
// is lost where something hides it there.
Margin reference_margin(const ViewPoints& points, const Display& d);

// A pass's sources for a target at slope s (s_x for the horizontal pass, s_y for the
// vertical): source a at slope s_a, b (when has_b) at s_b; k subpixels per metre, flipped
// (-k: rows grow downwards while s_y falls) for the vertical pass. weight_b: b's share
// where both see one surface, 0 without b or where a and b coincide.
struct PassSources {
  float shift_a = 0, shift_b = 0, weight_b = 0;
};
PassSources pass_sources(double s, double s_a, bool has_b, double s_b, float k, bool vertical);

// One reference view: the corner view it is rendered from (dibr: the grid's centre, slopes 0).
struct WarpReference {
  double sx = 0, sy = 0;
};

struct WarpPlan {
  Method method = Method::Mdibr;
  bool area = false;        // the area warp (uses_area_warp): fast quality
  bool single = false;      // dibr: one reference, at the grid's centre
  bool paper = false;       // mdibr-paper: the paper's truncated shifts, no surface joining
  bool fill_holes = true;   // every warping method but mdibr-noholes
  // The references are splatted at R x the view size (the settings' supersample) and warped at
  // S x: S = R at high quality (then box-filtered S x S), S = 1 for the area warp.
  int R = 1, S = 1;
  WarpGeometry g;           // at S
  float join_fine = 0;      // the area warp's surface bound at the R x finer references' footprint
  Margin guard;             // the guard band, view pixels each side (none for dibr or --guard-band off)
  Margin margin;            // the same in warp samples (guard x S)
  Margin splat_margin;      // and in splatted subsamples (guard x R)
  int splat_w = 0, splat_h = 0;  // a reference as splatted: (L + 2 guard) x R
  int ref_w = 0, ref_h = 0;      // a reference as the passes read it: (L + 2 guard) x S
  int row_w = 0;                 // the horizontal pass's rows: L_x R (high: W)
  float kx_rows = 0;             // subpixels per metre along those rows: g.kx x R / S
  std::size_t n_refs = 0;        // 4 (kCorners order), dibr 1
  std::array<WarpReference, 4> refs;
  double sy_top = 0, sy_bottom = 0;  // the top and bottom pairs' slope (dibr: 0)

  // The horizontal pass's sources for the view column at slope sx: the top pair (or dibr's
  // one reference), or the bottom pair.
  PassSources horizontal(double sx, bool top) const;
  // The vertical pass's for the view row at slope sy: the top pair's warp, the bottom's.
  PassSources vertical(double sy) const;
};
WarpPlan plan_warp(const ViewPoints& points, const Display& d, const RenderSettings& settings);

// Views grouped by column, ascending, each with its rows in the order given; both backends
// walk a frame this way. Kept between frames: assigning allocates nothing once it has settled.
struct ViewColumns {
  std::vector<std::pair<int, std::vector<int>>> columns;  // (a, its rows b)
  std::vector<int> slot;                                  // column a's index in columns, or -1
  void assign(std::span<const ViewId> views, int nx);
};

}  // namespace px
