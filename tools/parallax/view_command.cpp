// parallax view: a window that renders frames continuously and shows them (docs/viewer.md):
// the EIA, one view of the grid, or the references; the cloud orbited, panned and moved in
// depth with the mouse. --frames N --screenshot FILE renders N frames, saves what the window
// shows and exits (tests, and users with no panel).
#include <GLFW/glfw3.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>

#include "commands.h"
#include "gl/context.h"
#include "gl/gl_backend.h"
#include "interleave/interleave.h"
#include "io/png_io.h"
#include "window/keys.h"
#include "window/live_renderer.h"
#include "viewer/preview.h"
#include "window/window.h"

namespace px::cli {
namespace {

enum class Mode { Eia, View, References, Viewer };

struct ViewArgs {
  InputArgs input;
  RenderOptions render;
  std::string display = "paper", view = "", eye = "", screenshot;
  Mode mode = Mode::Eia;
  int monitor = 0, frames = 0;
  bool fullscreen = false;
};

constexpr const char* kModeNames[] = {"EIA", "view", "references", "simulated viewer"};
constexpr const char* kKeys =
    "keys: 1 EIA, 2 one view (arrows choose it), 3 the references, 4 the simulated viewer (drag or arrows move the eye, "
    "scroll its distance); drag: orbit, right-drag: pan, scroll: depth; R reset; P screenshot; + / - splat size; "
    "[ / ] level-of-detail tolerance; M next method; C next colouring (auto, rgb, elevation, intensity, normal); H these keys; "
    "Q or Esc quit";

// What the window shows in a mode: the EIA, view v read back out of it, or the references in a row.
Image<Rgba8> compose(Mode mode, const LiveFrame& f, const Display& d, ViewId v, const Eye& eye) {
  if (f.serial == 0) return {};  // nothing rendered yet
  if (mode == Mode::Viewer) {
    StatusOr<Image<Rgba8>> seen = preview(d, f.eia, eye);
    return seen.ok() ? std::move(seen).value() : Image<Rgba8>{};
  }
  if (mode == Mode::View) {
    Image<Rgba8> img(d.lenses_x(), d.lenses_y());
    extract_view(d, f.eia, v, img.data);
    return img;
  }
  if (mode == Mode::References && !f.references.empty()) {  // 2 x 2 for the four corners, as they sit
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

std::string title(Mode mode, const LiveFrame& f, double fps, const RenderSettings& s) {
  char head[160];
  std::snprintf(head, sizeof head, "parallax view: %s | %s | %.1f fps | frame %.0f ms | %.2f M splatted | lod %.3g px |",
                kModeNames[int(mode)], method_name(f.method), fps, f.frame_ms, double(f.report.points_splatted) / 1e6,
                s.lod.enabled ? s.lod.view.tolerance_px : 0.0);
  std::string t = head;
  for (const auto& [name, ms] : f.report.stages.stages())
    if (ms >= 1.0) t += " " + name + " " + std::to_string(int(ms + 0.5));
  return t;
}

int run_view(const ViewArgs& args) {
  PX_ASSIGN_OR_FAIL(const Display d, load_display(args.display));
  const Mode first_mode = args.mode;
  const Backend backend_kind = args.render.backend;
  ViewId view{d.views_x() / 2, d.views_y() / 2};
  if (!args.view.empty()) {
    const std::optional<ViewId> v = parse_view(args.view, d);
    if (!v) return fail("--view " + args.view + ": expected A,B within the " + std::to_string(d.views_x()) + "x" + std::to_string(d.views_y()) + " views");
    view = *v;
  }
  PX_ASSIGN_OR_FAIL(std::unique_ptr<FrameSource> source, open_source(args.input));
  // As render applies them (a still file's level of detail built once; LiveRenderer turns to
  // per-frame levels while the cloud is posed).
  const FrameSettings fs = frame_settings(args.render, *source);
  const RenderSettings& settings = fs.render;
  // The window at the EIA's size where it fits a common monitor, else halved until it does.
  WindowOptions wo;
  wo.width = d.panel_px_x;
  wo.height = d.panel_px_y;
  while (wo.width > 1600 || wo.height > 1000) wo.width /= 2, wo.height /= 2;
  wo.fullscreen = args.fullscreen;
  wo.monitor = args.monitor;
  StatusOr<std::unique_ptr<Window>> opened = Window::open(wo);
  if (!opened.ok())  // the window's words; a monitor it does not have is --monitor's
    return fail((args.fullscreen && opened.status().message().starts_with("monitor ") ? "--" : "") + opened.status().message());
  std::unique_ptr<Window> window = std::move(opened).value();
  const auto [mw, mh] = window->monitor_size();
  if (args.fullscreen && (mw != d.panel_px_x || mh != d.panel_px_y))
    std::fprintf(stderr, "parallax view: monitor %d is %dx%d but the EIA is %dx%d: shown scaled, not pixel for pixel\n", args.monitor,
                 mw, mh, d.panel_px_x, d.panel_px_y);
  // The GL backend renders on the renderer's thread: its headless EGL context is made there
  // with each backend and, held by it alone, goes with it on that thread (a context current
  // on a thread that has ended is never freed). Each frame's EIA is read back for the window.
  LiveBackendFactory backend;
  if (backend_kind == Backend::Gl)
    backend = [&d](const RenderSettings& s) -> StatusOr<std::unique_ptr<FrameBackend>> {
      PX_ASSIGN_OR_RETURN(std::shared_ptr<GlContext> ctx, GlContext::create());
      return make_gl_backend(std::move(ctx), d, s.supersample, s.method);
    };
  const auto no_references = [&] {
    if (backend_kind == Backend::Gl) std::fprintf(stderr, "parallax view: --backend gl keeps the references on the GPU: the EIA is shown\n");
  };
  if (first_mode == Mode::References) no_references();
  LiveRenderer live(*source, d, fs.placer, settings, std::size_t(args.frames), std::move(backend));
  Mode mode = first_mode;
  ViewPose pose;
  // The simulated viewer's eye: at the centre viewpoint (on the axis, 2 m for a parallel array).
  const Eye home{0, 0, d.infinite_distance() ? 2.0 : d.viewing_distance_m};
  Eye eye = home;
  if (!args.eye.empty()) {
    PX_ASSIGN_OR_FAIL(eye, eye_option(args.eye));
  }
  LiveFrame frame;
  bool dirty = true;
  const double zpp = d.zpp_width_m();
  window->on_drag = [&](double dx, double dy, int button) {
    const double m_per_px = zpp / std::max(1, window->framebuffer_size().first);
    if (mode == Mode::Viewer) {  // the eye, a window's width for the panel's
      eye.x += dx * m_per_px * 2, eye.y -= dy * m_per_px * 2;
      dirty = true;
      return;
    }
    if (button == 0) pose.yaw_deg += 0.3 * dx, pose.pitch_deg += 0.3 * dy;
    else pose.offset[0] += dx * m_per_px, pose.offset[1] -= dy * m_per_px;
    live.set_pose(pose);
  };
  window->on_scroll = [&](double dy) {
    if (mode == Mode::Viewer) {
      eye.z = std::max(0.05 * home.z, eye.z * (dy > 0 ? 0.9 : 1.1));
      dirty = true;
      return;
    }
    pose.offset[2] += dy * 0.02 * zpp;  // towards the viewer, through the zero-parallax plane
    live.set_pose(pose);
  };
  window->on_key = [&](int key, int) {
    switch (key) {
      case GLFW_KEY_Q: case GLFW_KEY_ESCAPE: window->close(); break;
      case GLFW_KEY_1: mode = Mode::Eia; break;
      case GLFW_KEY_2: mode = Mode::View; break;
      case GLFW_KEY_3: mode = Mode::References; no_references(); break;
      case GLFW_KEY_4: mode = Mode::Viewer; break;
      case GLFW_KEY_H: std::printf("%s\n", kKeys); break;
      case GLFW_KEY_R: pose = ViewPose{}, eye = home; live.set_pose(pose); break;
      case GLFW_KEY_EQUAL: case GLFW_KEY_KP_ADD: pose.splat_scale *= 1.25; live.set_pose(pose); break;
      case GLFW_KEY_MINUS: case GLFW_KEY_KP_SUBTRACT: pose.splat_scale /= 1.25; live.set_pose(pose); break;
      case GLFW_KEY_LEFT_BRACKET: case GLFW_KEY_RIGHT_BRACKET: case GLFW_KEY_M:
        live.set_settings(*settings_after_key(live.settings(), key));
        break;
      case GLFW_KEY_C: {
        const ColorMode next = ColorMode((int(live.color_mode()) + 1) % 5);  // ColorMode's five, in order
        std::fprintf(stderr, "parallax view: colour %s\n", color_mode_name(next));
        live.set_color_mode(next);
        break;
      }
      case GLFW_KEY_LEFT: case GLFW_KEY_RIGHT: case GLFW_KEY_UP: case GLFW_KEY_DOWN: {
        const int dx = key == GLFW_KEY_LEFT ? -1 : key == GLFW_KEY_RIGHT ? 1 : 0, dy = key == GLFW_KEY_UP ? -1 : key == GLFW_KEY_DOWN ? 1 : 0;
        if (mode == Mode::Viewer) {  // the eye by a tenth of the panel's width
          eye.x += 0.1 * zpp * dx, eye.y -= 0.1 * zpp * dy;
        } else {
          view.a = std::clamp(view.a + dx, 0, d.views_x() - 1);
          view.b = std::clamp(view.b + dy, 0, d.views_y() - 1);
        }
        break;
      }
      case GLFW_KEY_P: {
        char name[64];
        const std::time_t now = std::time(nullptr);
        std::strftime(name, sizeof name, "parallax-%Y%m%d-%H%M%S.png", std::localtime(&now));
        const Status st = write_png(name, window->read_pixels());
        std::fprintf(stderr, "parallax view: %s\n", st.ok() ? (std::string("saved ") + name).c_str() : st.message().c_str());
        break;
      }
      default: return;
    }
    dirty = true;
  };
  if (args.screenshot.empty()) std::printf("%s\n", kKeys);
  double fps = 0, last_title = 0;
  std::size_t last_serial = 0;
  while (!window->should_close()) {
    window->poll(0.005);
    const bool got = live.newest(frame);
    if (got) {
      const double now = glfwGetTime();
      fps = 0.8 * fps + 0.2 * (now > last_title ? double(frame.serial - last_serial) / std::max(1e-3, now - last_title) : 0);
      if (now - last_title > 0.5) {
        window->set_title(title(mode, frame, fps, live.settings()));
        last_title = now;
        last_serial = frame.serial;
      }
    }
    if (got || dirty) window->show(compose(mode, frame, d, view, eye), true);
    if (!args.screenshot.empty() && frame.serial == std::size_t(args.frames) && frame.serial > 0) {
      const Status st = write_png(args.screenshot, window->read_pixels());
      if (!st.ok()) return fail(st.message());
      return 0;
    }
    if (got || dirty) window->swap();
    dirty = false;
    if (live.finished() && !live.error().ok()) return fail(live.error().message());
    if (const std::string n = live.take_notice(); !n.empty()) std::fprintf(stderr, "parallax view: %s\n", n.c_str());
  }
  return 0;
}

}  // namespace

Run add_view(CLI::App& app) {
  auto args = std::make_shared<ViewArgs>();
  CLI::App* cmd = app.add_subcommand("view", "A window that renders frames continuously (the EIA, a view, the references); H lists the keys");
  add_input_options(cmd, args->input, "Point cloud or sequence (as for render); default: the animated default scene");
  add_connect_options(cmd, args->input.connect);
  add_display_option(cmd, args->display);
  add_render_options(cmd, args->render);
  cmd->add_option("--monitor", args->monitor, "Monitor for --fullscreen (0: the primary)")->check(CLI::Range(0, 64))->capture_default_str();
  cmd->add_flag("--fullscreen", args->fullscreen, "Full-screen at the monitor's resolution: the EIA pixel for pixel when it is the panel's");
  add_enum_option<Mode>(cmd, "--mode", args->mode,
                        {{"eia", Mode::Eia}, {"view", Mode::View}, {"references", Mode::References}, {"viewer", Mode::Viewer}},
                        "What to show first: eia, view, references, viewer (the simulated viewer)");
  cmd->add_option("--eye", args->eye, "The simulated viewer's eye X,Y,Z (metres; default: the centre viewpoint)");
  cmd->add_option("--view", args->view, "The view the view mode shows first, A,B (default: the centre)");
  cmd->add_option("--frames", args->frames, "Render this many frames, then stop (with --screenshot: save and exit)")->check(CLI::Range(1, 1000000));
  cmd->add_option("--screenshot", args->screenshot, "After --frames N frames, save what the window shows as PNG and exit")->needs("--frames");
  return [args] { return run_view(*args); };
}

}  // namespace px::cli
