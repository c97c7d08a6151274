// What a viewer's eye sees through the lens array (docs/viewer.md).
//
// The eye E = (X, Y, Z) is in the display frame (metres, panel at Z = 0, viewer at +Z). Lens
// (l, m) has its centre C on the ZPP; the pixel under it that E sees is the one whose view's
// camera lies on the line from C through E: extended to the camera plane Z = D that line
// meets it at slope
//   s_x = C_x / D + (E_x - C_x) / E_z      (s_y likewise; C / D = 0 for D = infinity)
// and the view is the continuous grid position with that slope (display.h slope_x):
//   a = (s_x / tan(fov_x / 2) + 1) n_x / 2 - 0.5,   b = (1 - s_y / tan(fov_y / 2)) n_y / 2 - 0.5.
// An eye at viewpoint (a, b) on Z = D sees view (a, b) through every lens; nearer or farther,
// each lens shows another view.
//
// Between views the colour is bilinear in (a, b) between the four neighbouring views (per
// channel, rounded). Within half a view of the outermost views (the edge pixel under a lens
// still covers those directions) the edge view is used (clamped); a ray beyond that, outside
// the viewing zone, is drawn in `outside` (black by default).
#pragma once

#include <cstdint>

#include "core/image.h"
#include "core/point_cloud.h"
#include "core/status.h"
#include "display/display.h"

namespace px {

struct Eye {
  double x = 0, y = 0, z = 2.0;  // metres, display frame; z > 0
};

// Where the ray from the eye through the centre of `lens` falls in the view grid:
// continuous (a, b), and whether it is inside the viewing zone (-0.5 <= a <= n_x - 0.5,
// the same for b).
struct ViewPosition {
  double a = 0, b = 0;
  bool inside = false;
};
ViewPosition view_through_lens(const Display& d, LensId lens, Eye eye);

// The eye at viewpoint v: (s_x(a) D, s_y(b) D, D) (finite D only).
Eye eye_at_view(const Display& d, ViewId v);

// The preview: one pixel per lens (L_x x L_y, row m from the top), each the lens's pixel
// for the view the eye sees through it. An error when eia is not panel-sized (the message
// gives both sizes) or eye.z is not positive and finite.
StatusOr<Image<Rgba8>> preview(const Display& d, const Image<Rgba8>& eia, Eye eye,
                               Rgba8 outside = pack_rgba(0, 0, 0));

// Every pixel repeated k x k times (nearest neighbour), k >= 1.
Image<Rgba8> scale_up(const Image<Rgba8>& image, int k);

}  // namespace px
