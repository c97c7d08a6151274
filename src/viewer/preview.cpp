#include "viewer/preview.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace px {
namespace {

// A grid position within 1e-9 of a whole view is that view: an eye placed at a viewpoint
// must see it exactly, whatever the rounding of the slope on the way.
double snap(double x) {
  const double r = std::round(x);
  return std::abs(x - r) < 1e-9 ? r : x;
}

Rgba8 mix(Rgba8 c00, Rgba8 c10, Rgba8 c01, Rgba8 c11, double fa, double fb) {
  const double w00 = (1 - fa) * (1 - fb), w10 = fa * (1 - fb), w01 = (1 - fa) * fb, w11 = fa * fb;
  Rgba8 out = 0;
  for (int shift = 0; shift < 32; shift += 8) {
    const auto ch = [shift](Rgba8 c) { return double((c >> shift) & 0xffu); };
    const double v = w00 * ch(c00) + w10 * ch(c10) + w01 * ch(c01) + w11 * ch(c11);
    out |= Rgba8(std::clamp<long>(std::lround(v), 0, 255)) << shift;
  }
  return out;
}

}  // namespace

ViewPosition view_through_lens(const Display& d, LensId lens, Eye eye) {
  const double cx = ((lens.l + 0.5) / d.lenses_x() - 0.5) * d.zpp_width_m() + d.tile_x_m();  // (in the wall's ZPP)
  const double cy = (0.5 - (lens.m + 0.5) / d.lenses_y()) * d.zpp_height_m() + d.tile_y_m();
  const double inv_d = d.infinite_distance() ? 0.0 : 1.0 / d.viewing_distance_m;
  const double sx = cx * inv_d + (eye.x - cx) / eye.z;
  const double sy = cy * inv_d + (eye.y - cy) / eye.z;
  ViewPosition p;
  p.a = snap((sx / d.tan_half_fov_x() + 1.0) * d.views_x() / 2.0 - 0.5);
  p.b = snap((1.0 - sy / d.tan_half_fov_y()) * d.views_y() / 2.0 - 0.5);
  p.inside = p.a >= -0.5 && p.a <= d.views_x() - 0.5 && p.b >= -0.5 && p.b <= d.views_y() - 0.5;
  return p;
}

Eye eye_at_view(const Display& d, ViewId v) {
  PX_ASSERT(!d.infinite_distance());
  const double D = d.viewing_distance_m;
  return {d.slope_x(v.a) * D, d.slope_y(v.b) * D, D};
}

StatusOr<Image<Rgba8>> preview(const Display& d, const Image<Rgba8>& eia, Eye eye, Rgba8 outside) {
  if (eia.width != d.panel_px_x || eia.height != d.panel_px_y)
    return Status::error("the EIA is " + std::to_string(eia.width) + "x" + std::to_string(eia.height) +
                         " pixels but the display's panel is " + std::to_string(d.panel_px_x) + "x" +
                         std::to_string(d.panel_px_y));
  if (!(eye.z > 0) || !std::isfinite(eye.z) || !std::isfinite(eye.x) || !std::isfinite(eye.y))
    return Status::error("the eye must be in front of the panel (Z > 0) at finite coordinates");
  const int Lx = d.lenses_x(), Ly = d.lenses_y(), nx = d.views_x(), ny = d.views_y();
  Image<Rgba8> out(Lx, Ly, outside);
  for (int m = 0; m < Ly; ++m)
    for (int l = 0; l < Lx; ++l) {
      const LensId lens{l, m};
      const ViewPosition p = view_through_lens(d, lens, eye);
      if (!p.inside) continue;
      const double a = std::clamp(p.a, 0.0, double(nx - 1)), b = std::clamp(p.b, 0.0, double(ny - 1));
      const int a0 = int(std::floor(a)), b0 = int(std::floor(b));
      const int a1 = std::min(a0 + 1, nx - 1), b1 = std::min(b0 + 1, ny - 1);
      const auto at = [&](int va, int vb) {
        const EiaPixel px = d.eia_pixel(lens, {va, vb});
        return eia.at(px.x, px.y);
      };
      out.at(l, m) = mix(at(a0, b0), at(a1, b0), at(a0, b1), at(a1, b1), a - a0, b - b0);
    }
  return out;
}

Image<Rgba8> scale_up(const Image<Rgba8>& image, int k) {
  PX_ASSERT(k >= 1);
  Image<Rgba8> out(image.width * k, image.height * k);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) out.at(x, y) = image.at(x / k, y / k);
  return out;
}

}  // namespace px
