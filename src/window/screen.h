// What the window shows of a live frame (docs/viewer.md): the EIA, one view read back out of
// it, the references side by side, or the simulated viewer's picture; and its title line.
// Apart from the window, so that a test composes a screen without one.
#pragma once

#include <string>

#include "core/image.h"
#include "display/display.h"
#include "render/render_settings.h"
#include "viewer/preview.h"
#include "window/live_renderer.h"

namespace px {

enum class ScreenMode { Eia, View, References, Viewer };
const char* screen_mode_name(ScreenMode mode);  // "EIA", "view", "references", "simulated viewer"

// The picture of mode for frame f of display d: the EIA (panel-sized); view v (lens-grid
// sized); the references in a 2 x 2 grid as the corners sit (a row for another count, 2 px
// apart on grey); or what a viewer's eye sees (viewer/preview.h). Empty before the first frame.
Image<Rgba8> compose_screen(ScreenMode mode, const LiveFrame& f, const Display& d, ViewId v, const Eye& eye);

// "parallax view: MODE | METHOD | FPS | frame MS | M splatted | lod TOL px | [COPC N/M nodes,
// P/Q points |] stage ms ...",
// the stages of at least 1 ms.
std::string screen_title(ScreenMode mode, const LiveFrame& f, double fps, const RenderSettings& s);

}  // namespace px
