// PRR (point retracing rendering through a voxel-pixel table, after Qin et al., "Real-time
// computer-generated integral imaging light field displays: revisiting the point retracing
// rendering method from a signal processing perspective"): the display's own voxels, each of
// which always lights the same EIA pixels, so the table of those pixels is made once per
// display and depth range, and a frame only bins its points into voxels and writes each
// voxel's pixels with a depth test. No references, no warp, no hole filling.
//
// The voxels live in the display's projective space (display.h): a point's slope-0 position
// (U0, V0), view pixels, and its parallax depth q (metres). In view (a, b) it lies at
// u = U0 + s_x(a) q k_x, v = V0 - s_y(b) q k_y (k: view pixels per metre on the ZPP), so a
// voxel of lateral pitch h and depth step dq
//
//   voxel (i, j, k):  U0 in [u_origin + i h, + h),  V0 in [v_origin + j h, + h),
//                     q  in [q_origin + k dq, + dq)
//
// lights, in view (a, b), the pixels whose centres lie within h / 2 of its centre's projection
// (its centre plane, h x h: voxels that touch one another tile each view without gaps or
// overlaps when their depths differ by at most one step and every shift s dq k is at most h,
// which fixes dq): dq = h / (s_max k), s_max the outermost view's slope. In the lens optics'
// terms (gap g = pixel pitch / the views' slope step) dq = 2 g h r_x / (r_x - 1): about two
// gaps per lens pitch of h. The paper display: h = 1 lens pitch (7.2 mm), g = 9.9 mm, dq =
// 20.0 mm of parallax depth. The slabs' centres lie on multiples of dq from the ZPP (their
// faces half a step off): in the outermost views a slab then moves by whole pixels and its
// voxels' centres project onto pixel centres, as in the central one (faces on the lattice put
// every centre there on a pixel edge). With S x S subsamples a view pixel (settings.supersample), every
// pixel above is a subsample: the voxels are those of the same display with S x the lenses,
// and each view pixel is the box filter of its S x S, as MVR's is.
//
// The pixel lists separate: the columns a voxel lights depend only on (i, k), the rows only on
// (j, k); a frame's work is one pass over its points and, for every occupied voxel and view
// row, one subsample in each view column. Deterministic whatever the thread count: the depth
// test is a min over keys (depth step, then colour), which no write order changes.
// docs/performance.md ("Point retracing") has its speed and error against MDIBR.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "core/image.h"
#include "core/point_cloud.h"
#include "core/stage_timer.h"
#include "display/display.h"
#include "render/render_settings.h"
#include "render/sinks.h"
#include "splat/view_points.h"

namespace px {

// A voxel's colour from the points binned into it.
enum class PrrColor {
  Average,  // the mean of its points' colours (a box prefilter, as the level of detail's cells)
  Nearest,  // the colour of its point nearest the viewers (smallest q; ties: the smaller colour)
};

struct PrrOptions {
  // h: the voxels' lateral pitch in subsampled pixels (S a view pixel, settings.supersample).
  double voxel_px = 1.0;
  // Nearest, as measured (prr_test.cpp, AVoxelsNearestPointScoresAboveItsAverage): on the
  // default scene's 6 x 6 views of 48 x 27, 0.9722 mean SSIM against MVR for 0.9659 averaged
  // (an average mixes a slab's front surface with what lies behind it at silhouettes).
  PrrColor color = PrrColor::Nearest;
};

// The display's voxel grid over a depth range: where voxel (0, 0, 0) begins, the steps, the
// counts. Its boundaries lie on one lattice (multiples of h from the view's corner, odd
// multiples of dq / 2 from the ZPP), so a grid that contains another holds the same voxels.
struct PrrGrid {
  double h = 1;         // lateral pitch, view pixels
  double dq = 0;        // depth step, metres of q
  double u_origin = 0;  // U0 of voxel column 0's left edge, view pixels
  double v_origin = 0;  // V0 of voxel row 0's top edge
  double q_origin = 0;  // q of slab 0's front (nearest) face
  int nu = 0, nv = 0, nk = 0;
  friend bool operator==(const PrrGrid&, const PrrGrid&) = default;
};

// The grid that holds every voxel any view of d can show of points with parallax depths in
// [q_min, q_max]: its lateral extent is the views' frame widened by the farthest shift across
// the viewing zone. nk is at most kPrrMaxSlabs, and nk nu nv at most kPrrMaxVoxels where one
// slab holds fewer (dq doubles for a deeper range or a larger panel until they hold: the paper
// display at S = 4 needs 1-2 million voxels; the cameras of a Looking Glass quilt, 48 views of
// 420 x 560, 4-6 million a slab). Beyond that a slab moves its voxels by more than h between
// the views and lets them part: a coarser picture, and the binning's grid within 256 MB.
inline constexpr int kPrrMaxSlabs = 254;
inline constexpr std::int64_t kPrrMaxVoxels = std::int64_t(1) << 26;
PrrGrid prr_grid(const Display& d, double voxel_px, double q_min, double q_max);

// For one voxel column (i, k) and view column a, the lens columns [l0, l1) it lights; the
// rows likewise. What the table holds, computed from the grid's closed form.
struct PrrSpan {
  std::int16_t lo = 0, hi = 0;
};
PrrSpan prr_columns(const Display& d, const PrrGrid& g, int i, int k, int a);
PrrSpan prr_rows(const Display& d, const PrrGrid& g, int j, int k, int b);

// What PRR keeps between frames: the voxel-pixel table (rebuilt only when the display's grid
// must grow: a new display or a depth range the cached grid does not hold), the binning grid
// and the occupied voxels. One per stream; not for two frames at once.
class PrrWorkspace {
 public:
  PrrWorkspace();
  ~PrrWorkspace();
  PrrWorkspace(PrrWorkspace&&) noexcept;
  PrrWorkspace& operator=(PrrWorkspace&&) noexcept;
  // The grid of the last frame, and how many times the table was built (a stream's first
  // frame builds it; a steady one never again).
  const PrrGrid& grid() const;
  std::size_t table_builds() const;
  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

struct PrrStats {
  std::size_t points = 0;  // binned (the views' frustum; culled points excluded)
  std::size_t voxels = 0;  // occupied
  // The retrace's work: each view visits every run (a stretch of one voxel row in one depth
  // slab, lit by one shift), so a frame costs about runs x views, plus a pass over every
  // subsample. Runs grow with the scan's footprint on the display and with how often its
  // surface crosses depth slabs, not with its point count (docs/performance.md).
  std::size_t runs = 0;
};

// Renders the EIA of d (panel_px_x x panel_px_y; the pixels under no whole lens are left as
// they are) from points (prepared with settings.supersample; the level of detail's slope-0
// selection). Stages: "table" (when it is built), "voxels", "retrace".
PrrStats render_prr_eia(const ViewPoints& points, const Display& d, const RenderSettings& settings, const PrrOptions& options,
                        Image<Rgba8>& eia, StageTimer& timer, PrrWorkspace& workspace);

// The same voxels' pixels for a list of views, each handed to sink (from worker threads) as
// L_x x L_y colours: view (a, b) equals the EIA's pixels of view (a, b), bit for bit.
PrrStats render_prr_views(const ViewPoints& points, const Display& d, const RenderSettings& settings, const PrrOptions& options,
                          std::span<const ViewId> views, const ColorSink& sink, StageTimer& timer, PrrWorkspace& workspace);

}  // namespace px
