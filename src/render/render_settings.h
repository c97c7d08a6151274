// What a stream of frames is rendered with: the method, the anti-aliasing (one S for every
// method), the background and the level of detail.
#pragma once

#include <optional>
#include <string>

#include "core/point_cloud.h"
#include "lod/lod_view.h"
#include "render/method.h"

namespace px {

// How the warping methods anti-alias (docs/performance.md, "Fast quality: the area warp").
enum class WarpQuality {
  // References splatted and warped at S x the view size, each view box-filtered S x S: the
  // accurate setting (S = 4: 16 subpixels warped per view pixel).
  High,
  // References splatted at S x the view size, warped at the view's own resolution with exact
  // area weights (warp/area_warp.h): S x fewer samples in each pass.
  Fast,
};
const char* quality_name(WarpQuality q);  // "high", "fast"
std::optional<WarpQuality> parse_quality(const std::string& name);

struct RenderSettings {
  Method method = Method::Mvr;
  // S: MVR averages S x S subsamples per view pixel; the warping methods splat their
  // references at S x the view size and, at high quality, warp there too, then box-filter
  // S x S the same way.
  int supersample = 4;
  Rgba8 background = pack_rgba(0, 0, 0);  // where no surface is, and under no whole lens
  LodPolicy lod;                          // on by default (lod_view.h)
  WarpQuality quality = WarpQuality::High;  // the warping methods' (MVR always supersamples)
  // The warping methods' references carry a margin beyond their views' frame (warp_plan.h
  // reference_margin): the parts of the scene their corner views crop but the views between
  // them show, on either backend. Off: references frame exactly their corner views.
  bool guard_band = true;
};

}  // namespace px
