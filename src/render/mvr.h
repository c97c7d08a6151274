// MVR (multiple viewpoint rendering): every view of the grid splatted directly from the
// points, then interleaved into the EIA. The ground truth every other method is scored by.
#pragma once

#include <cstddef>
#include <functional>
#include <span>

#include "core/image.h"
#include "core/point_cloud.h"
#include "core/stage_timer.h"
#include "display/display.h"
#include "interleave/interleave.h"
#include "splat/splat.h"
#include "splat/view_points.h"

namespace px {

struct RenderSettings {
  int supersample = 4;                    // S: each view pixel averages S x S subsamples
  Rgba8 background = pack_rgba(0, 0, 0);  // where no surface is, and under no whole lens
};

// Called from the rendering threads with the number of views finished so far.
using Progress = std::function<void(std::size_t done, std::size_t total)>;

// Splats all views of the grid (in parallel, deterministic: the same output whatever the
// thread count). points prepared with settings.supersample (AllPoints, LodViewPoints).
// splatted (if not null) receives the points splatted, summed over the views.
ViewSet render_mvr_views(const ViewPoints& points, const Display& d, const RenderSettings& settings,
                         const Progress& progress = {}, std::size_t* splatted = nullptr);

// The same for a list of views, each handed to sink(view, L_x * L_y colours) from a worker
// thread as it is finished (views of one row are splatted in batches). Returns the points
// splatted, summed over the views.
std::size_t render_mvr_selected(const ViewPoints& points, const Display& d, const RenderSettings& settings,
                         std::span<const ViewId> views,
                         const std::function<void(ViewId, std::span<const Rgba8>)>& sink, const Progress& progress = {});

struct Frame {
  ViewSet views;
  Image<Rgba8> eia;
  std::size_t points_splatted = 0;  // summed over the views
};

// The whole MVR frame; stages timed into timer as "splat" and "interleave".
Frame render_mvr(const ViewPoints& points, const Display& d, const RenderSettings& settings,
                 StageTimer& timer, const Progress& progress = {});

}  // namespace px
