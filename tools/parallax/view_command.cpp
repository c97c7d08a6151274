// parallax view: a window that renders frames continuously and shows them (docs/viewer.md):
// the EIA, one view of the grid, or the references; the cloud orbited, panned and moved in
// depth with the mouse. --frames N --screenshot FILE renders N frames, saves what the window
// shows and exits (tests, and users with no panel).
#include <GLFW/glfw3.h>

#include <algorithm>
#include <cstdio>
#include <ctime>

#include "commands.h"
#include "io/png_io.h"
#include "window/keys.h"
#include "window/live_renderer.h"
#include "window/screen.h"
#include "window/window.h"

namespace px::cli {
namespace {

using Mode = ScreenMode;

struct ViewArgs {
  InputArgs input;
  RenderOptions render;
  std::string display = "paper", view = "", eye = "", screenshot;
  Mode mode = Mode::Eia;
  int monitor = 0, frames = 0;
  double copc_budget_mb = kDefaultCopcBudgetMb;
  bool fullscreen = false;
};

constexpr const char* kKeys =
    "keys: 1 EIA, 2 one view (arrows choose it), 3 the references, 4 the simulated viewer (drag or arrows move the eye, "
    "scroll its distance); drag: orbit, right-drag: pan, scroll: depth; R reset; P screenshot; + / - splat size; "
    "[ / ] level-of-detail tolerance; M next method; C next colouring (auto, rgb, elevation, intensity, normal, classification, return); H these keys; "
    "Q or Esc quit";

int run_view(const ViewArgs& args) {
  PX_ASSIGN_OR_FAIL(const Display d, load_display(args.display));
  const Mode first_mode = args.mode;
  const Backend backend_kind = args.render.backend;
  ViewId view{d.views_x() / 2, d.views_y() / 2};
  if (!args.view.empty()) {
    PX_ASSIGN_OR_FAIL(view, view_option("--view", args.view, d));
  }
  PX_ASSIGN_OR_FAIL(std::unique_ptr<FrameSource> source, open_source(args.input));
  // As render applies them (a still file's level of detail built once; LiveRenderer turns to
  // per-frame levels while the cloud is posed).
  FrameSettings fs = frame_settings(args.render, *source);
  // A COPC file: read for what the display shows at the first pose (as render reads it), then
  // again under each new pose on a loader thread (source/copc_loader.h).
  PX_ASSIGN_OR_FAIL(source, copc_live_source(std::move(source), args.input, d, fs, args.copc_budget_mb));
  fs.placer.show_tolerance_px.reset();  // (any other still file: read whole, the pose moves)
  const RenderSettings& settings = fs.render;
  // The window at the EIA's size where it fits a common monitor, else halved until it does.
  WindowOptions wo;
  wo.width = d.panel_px_x;
  wo.height = d.panel_px_y;
  while (wo.width > 1600 || wo.height > 1000) wo.width /= 2, wo.height /= 2;
  wo.fullscreen = args.fullscreen;
  wo.monitor = args.monitor;
  wo.share_gl = backend_kind == Backend::Gl;
  StatusOr<std::unique_ptr<Window>> opened = Window::open(wo);
  if (!opened.ok())  // the window's words; a monitor it does not have is --monitor's
    return fail((args.fullscreen && opened.status().message().starts_with("monitor ") ? "--" : "") + opened.status().message());
  std::unique_ptr<Window> window = std::move(opened).value();
  const auto [mw, mh] = window->monitor_size();
  if (args.fullscreen && (mw != d.panel_px_x || mh != d.panel_px_y))
    std::fprintf(stderr, "parallax view: monitor %d is %dx%d but the EIA is %dx%d: shown scaled, not pixel for pixel\n", args.monitor,
                 mw, mh, d.panel_px_x, d.panel_px_y);
  // The GL backend renders on the renderer's thread, in a context of its own made there that
  // shares the window's objects (a window made through EGL): the window draws each frame's
  // EIA, or one view of it, from the buffer the backend wrote; only the simulated viewer needs
  // the EIA's pixels on the host. Where the window has no EGL context, the backend's is
  // headless and each EIA is read back for the window.
  std::shared_ptr<GlShareGroup> share;  // (after the window, before the renderer: it goes in between)
  if (window->egl_context()) share = std::make_shared<GlShareGroup>(window->egl_display(), window->egl_context());
  BackendFactory backend = backend_factory(backend_kind, d, GlContextUse::kPerBackend, share);
  const auto host_pixels = [](Mode m) { return m == Mode::Viewer; };
  const auto no_references = [&] {
    if (backend_kind == Backend::Gl) std::fprintf(stderr, "parallax view: --backend gl keeps the references on the GPU: the EIA is shown\n");
  };
  if (first_mode == Mode::References) no_references();
  LiveRenderer live(*source, d, fs.placer, settings, std::size_t(args.frames), std::move(backend), host_pixels(first_mode));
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
        const ColorMode next = ColorMode((int(live.color_mode()) + 1) % kColorModes);  // in ColorMode's order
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
    live.set_host_eia(host_pixels(mode));
    dirty = true;
  };
  if (args.screenshot.empty()) std::printf("%s\n", kKeys);
  double fps = 0, last_title = 0;
  std::size_t last_serial = 0;
  bool fallback_said = false;
  while (!window->should_close()) {
    window->poll(0.005);
    bool got = live.newest(frame);
    if (got && !fallback_said && backend_kind == Backend::Gl && !share) {  // (once it renders: else its error is the one line)
      std::fprintf(stderr, "parallax view: %s: each EIA is read back for the window\n", window->egl_unavailable().c_str());
      fallback_said = true;
    }
    if (got) {
      const double now = glfwGetTime();
      fps = 0.8 * fps + 0.2 * (now > last_title ? double(frame.serial - last_serial) / std::max(1e-3, now - last_title) : 0);
      if (now - last_title > 0.5) {
        window->set_title(screen_title(mode, frame, fps, live.settings()));
        last_title = now;
        last_serial = frame.serial;
      }
    }
    // A frame whose EIA stayed on the GPU is drawn from there; one the mode needs pixels of
    // comes from the next frame on (set_host_eia), until then the screen stays as it is.
    const bool on_device = frame.device_eia != nullptr;
    const bool drawable = frame.serial == 0 || !on_device || !host_pixels(mode);
    if (!drawable) got = dirty = false;
    if ((got || dirty) && on_device) {
      const EiaView one{d.lenses_x(), d.lenses_y(), d.lens_px_x, d.lens_px_y, view.a, view.b};
      window->show_buffer(frame.device_eia->buffer, frame.device_eia->width, frame.device_eia->height,
                          mode == Mode::View ? &one : nullptr);
    } else if (got || dirty) window->show(compose_screen(mode, frame, d, view, eye), true);
    if (!args.screenshot.empty() && drawable && frame.serial == std::size_t(args.frames) && frame.serial > 0) {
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
  add_render_options(cmd, args->render, kAllRenderOptions | kCopcLevelsOption);
  add_copc_budget_option(cmd, args->copc_budget_mb);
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
