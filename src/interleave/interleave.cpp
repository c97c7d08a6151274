#include "interleave/interleave.h"

#include <tbb/parallel_for.h>

#include "core/status.h"

namespace px {

void interleave_view(const Display& d, ViewId v, std::span<const Rgba8> view, Image<Rgba8>& eia) {
  const int Lx = d.lenses_x(), Ly = d.lenses_y(), rx = d.lens_px_x;
  PX_ASSERT(view.size() == std::size_t(Lx) * Ly);
  PX_ASSERT(eia.width == d.panel_px_x && eia.height == d.panel_px_y);
  for (int m = 0; m < Ly; ++m) {
    const EiaPixel first = d.eia_pixel({0, m}, v);  // lens l's pixel is l r_x further along the row
    Rgba8* row = &eia.at(first.x, first.y);
    const Rgba8* src = view.data() + std::size_t(m) * Lx;
    for (int l = 0; l < Lx; ++l) row[std::size_t(l) * rx] = src[l];
  }
}

Image<Rgba8> interleave(const Display& d, const ViewSet& views, Rgba8 background) {
  PX_ASSERT(views.nx == d.views_x() && views.ny == d.views_y());
  Image<Rgba8> eia(d.panel_px_x, d.panel_px_y, background);
  // Parallel over view rows b: each writes EIA rows m * r_y + (r_y - 1 - b) only.
  tbb::parallel_for(0, d.views_y(), [&](int b) {
    for (int a = 0; a < d.views_x(); ++a) interleave_view(d, {a, b}, views.view({a, b}), eia);
  });
  return eia;
}

void extract_view(const Display& d, const Image<Rgba8>& eia, ViewId v, std::span<Rgba8> out) {
  const int Lx = d.lenses_x(), Ly = d.lenses_y();
  PX_ASSERT(out.size() == std::size_t(Lx) * Ly);
  for (int m = 0; m < Ly; ++m)
    for (int l = 0; l < Lx; ++l) {
      const EiaPixel p = d.eia_pixel({l, m}, v);
      out[std::size_t(m) * Lx + l] = eia.at(p.x, p.y);
    }
}

}  // namespace px
