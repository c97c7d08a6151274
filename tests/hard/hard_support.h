// Shared by the hard-case tests (tests/hard/*.cpp, docs/robustness.md): one cloud through every
// real rendering path, and the checks every image and depth must pass whatever the case.
#pragma once

#include <cstddef>
#include <initializer_list>
#include <memory>
#include <optional>
#include <vector>
#include <string>

#include "core/point_cloud.h"
#include "display/display.h"
#include "render/frame_renderer.h"

namespace px::hard {

// One frame of a display-space cloud (radius and colour filled) by every path, each through
// the frame renderer: MVR over every point, MVR over the level of detail (as `parallax
// render` builds it: the octree builder unless asked otherwise), and a warping method.
struct PathFrame {
  ViewSet views;
  Image<Rgba8> eia;
  std::optional<HoleStats> holes;
  std::vector<float> depth;          // warped: every view's depth (FrameRenderer::view_depths)
  std::vector<ReferenceView> refs;   // warped: the frame's references
};
struct Paths {
  PathFrame all, lod, warped;
  std::shared_ptr<FrameRenderer> stream;  // the warped path's renderer, to render a next frame with
  std::size_t culled = 0;    // points prepare_splat_points dropped (every point)
  float q_min = 0, q_max = 0;  // every point's depth range
};

struct PathOptions {
  int supersample = 2;
  Method method = Method::Mdibr;
  bool lod = true;             // build and render the level of detail too
  LodSelection lod_view{};      // its tolerance and budget
  LodMethod lod_method = LodMethod::Octree;  // its builder (Hash: only the levels the display uses)
  std::shared_ptr<FrameRenderer> stream{};   // the warped path continues this stream (null: a first frame)
};

Paths render_paths(const PointCloud& cloud, const Display& d, const PathOptions& o = {});

// What must hold for any case: every view read back out of each EIA equals the rendered
// view; the panel outside the whole lenses is background; every splat value and reference
// depth is finite; each view depth is finite, +inf (background) or NaN (the documented hole
// marker, only where holes were filled). Reports failures with `what` in the message.
void expect_sane(const Display& d, const Paths& p, const std::string& what = "");
void expect_round_trip(const Display& d, const Image<Rgba8>& eia, const ViewSet& views, const std::string& what);

// Pixel (x, y) of view v.
inline Rgba8 at(const ViewSet& s, ViewId v, int x, int y) { return s.view(v)[std::size_t(y) * s.view_w + x]; }
// Pixels that differ between two view sets of one display; the smallest per-view SSIM.
std::size_t differing_pixels(const ViewSet& a, const ViewSet& b);
double min_view_ssim(const ViewSet& a, const ViewSet& b);
// Views of a set that differ from view (0, 0).
std::size_t views_unlike_first(const ViewSet& s);

// When PX_ROBUSTNESS_FIGURES names a directory, writes views of each path there as
// NAME_<mvr|lod|mdibr>_A_B.png for docs/robustness.md (tools/make-doc-figures.sh).
void save_for_docs(const std::string& name, const Paths& p, std::initializer_list<ViewId> views);

// A cloud with n_x x n_y points filling [x0, x1] x [y0, y1] at depth z, one colour,
// radius 0.8 of the spacing (tests/support's plane, recoloured).
PointCloud flat(double x0, double x1, double y0, double y1, double z, int n_x, int n_y, Rgba8 c);

}  // namespace px::hard
