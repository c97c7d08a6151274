#include "window/screen.h"

#include <algorithm>
#include <cstdio>

#include "interleave/interleave.h"

namespace px {

const char* screen_mode_name(ScreenMode mode) {
  constexpr const char* kNames[] = {"EIA", "view", "references", "simulated viewer"};
  return kNames[int(mode)];
}

Image<Rgba8> compose_screen(ScreenMode mode, const LiveFrame& f, const Display& d, ViewId v, const Eye& eye) {
  if (f.serial == 0) return {};  // nothing rendered yet
  if (mode == ScreenMode::Viewer) {
    StatusOr<Image<Rgba8>> seen = preview(d, f.eia, eye);
    return seen.ok() ? std::move(seen).value() : Image<Rgba8>{};
  }
  if (mode == ScreenMode::View) {
    Image<Rgba8> img(d.lenses_x(), d.lenses_y());
    extract_view(d, f.eia, v, img.data);
    return img;
  }
  if (mode == ScreenMode::References && !f.references.empty()) {  // 2 x 2 for the four corners, as they sit
    const int cols = f.references.size() == 4 ? 2 : int(f.references.size()), gap = 2;
    const int rw = f.references[0].width, rh = f.references[0].height;
    const int rows = (int(f.references.size()) + cols - 1) / cols;
    Image<Rgba8> img(cols * rw + (cols - 1) * gap, rows * rh + (rows - 1) * gap, pack_rgba(40, 40, 40));
    for (std::size_t i = 0; i < f.references.size(); ++i) {
      const int x0 = int(i) % cols * (rw + gap), y0 = int(i) / cols * (rh + gap);
      for (int y = 0; y < rh; ++y) std::copy_n(&f.references[i].at(0, y), rw, &img.at(x0, y0 + y));
    }
    return img;
  }
  return f.eia;
}

std::string screen_title(ScreenMode mode, const LiveFrame& f, double fps, const RenderSettings& s) {
  char head[160];
  // (a count left on the GPU is not read back for the title: the frame's copy holds none)
  char splatted[32] = "splatted on the GPU";
  if (f.report.points_splatted.has_value())
    std::snprintf(splatted, sizeof splatted, "%.2f M splatted", double(f.report.points_splatted.value()) / 1e6);
  std::snprintf(head, sizeof head, "parallax view: %s | %s | %.1f fps | frame %.0f ms | %s | lod %.3g px |",
                screen_mode_name(mode), method_name(f.method), fps, f.frame_ms, splatted,
                s.lod.enabled ? s.lod.view.tolerance_px : 0.0);
  std::string t = head;
  if (f.copc)
    t += " COPC " + std::to_string(f.copc->nodes_read) + "/" + std::to_string(f.copc->nodes) + " nodes, " +
         std::to_string(f.copc->points_read) + "/" + std::to_string(f.copc->points) + " points |";
  for (const auto& [name, ms] : f.report.stages.stages())
    if (ms >= 1.0) t += " " + name + " " + std::to_string(int(ms + 0.5));
  return t;
}

}  // namespace px
