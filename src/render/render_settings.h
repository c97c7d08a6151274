// What a stream of frames is rendered with: the method, the anti-aliasing (one S for every
// method), the background and the level of detail.
#pragma once

#include "core/point_cloud.h"
#include "lod/lod_view.h"
#include "render/method.h"

namespace px {

struct RenderSettings {
  Method method = Method::Mvr;
  // S: MVR averages S x S subsamples per view pixel; the warping methods splat their
  // references and warp at S x the view size, then box-filter S x S the same way.
  int supersample = 4;
  Rgba8 background = pack_rgba(0, 0, 0);  // where no surface is, and under no whole lens
  LodOptions lod;                          // on by default (lod_view.h)
};

}  // namespace px
