// A window that shows images (GLFW, OpenGL 3.3 core through libepoxy): the EIA pixel for
// pixel when the window is its size, scaled otherwise, from host memory or straight from a GL
// buffer that a context sharing the window's wrote (show_buffer: the GL backend's EIA, nothing
// read back). Input arrives through the callbacks during poll(). One per process, used from
// the thread that opened it.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <utility>

#include "core/image.h"
#include "core/point_cloud.h"
#include "core/status.h"

namespace px {

// One view of an EIA (show_buffer): view (a, b) of lenses_x x lenses_y lenses of lens_px_x x
// lens_px_y pixels, the pixel under each lens at the view's offset (Display::eia_pixel).
struct EiaView {
  int lenses_x = 0, lenses_y = 0, lens_px_x = 1, lens_px_y = 1, a = 0, b = 0;
};

struct WindowOptions {
  int width = 1280, height = 720;  // the window's size when not full-screen
  std::string title = "parallax";
  int monitor = 0;                 // which monitor (glfwGetMonitors order) for full-screen
  bool fullscreen = false;         // full-screen at the monitor's current video mode
  // The context made through EGL with OpenGL 4.5 core (GLFW_EGL_CONTEXT_API), so that a GL
  // backend's context can share its objects (egl_context()); where the driver gives none,
  // the plain 3.3 context, and egl_context() is null.
  bool share_gl = false;
};

class Window {
 public:
  // Fails with one line saying what is missing (no display, no OpenGL 3.3, a shader error
  // naming the shader and line, no such monitor).
  static StatusOr<std::unique_ptr<Window>> open(const WindowOptions& options);
  ~Window();
  Window(const Window&) = delete;
  Window& operator=(const Window&) = delete;

  bool should_close() const;
  void close();
  // Handles input for up to timeout_s seconds (0: what is pending), calling the callbacks.
  void poll(double timeout_s);
  void set_title(const std::string& title);
  // Draws image centred: at the largest whole scale that fits (1: pixel for pixel), or
  // shrunk to fit when it is larger than the window (nearest texel). upload: image changed
  // since the last call.
  void show(const Image<Rgba8>& image, bool upload);
  // The same for a width x height image in buffer object `buffer` (RGBA8, rows from the top)
  // of a context that shares the window's (egl_context()), finished there: drawn from the
  // buffer itself (a buffer texture), or copied into the window's texture on the GPU where it
  // exceeds GL_MAX_TEXTURE_BUFFER_SIZE. Nothing comes to the host. The draw has finished when
  // it returns, so the buffer may then be written again. view: only that view of the EIA, as
  // show() draws the view extract_view() takes out of it.
  void show_buffer(unsigned buffer, int width, int height, const EiaView* view = nullptr);
  // What show() drew (before swap()), rows from the top.
  Image<Rgba8> read_pixels() const;
  // Puts what show() drew on screen.
  void swap();
  std::pair<int, int> framebuffer_size() const;
  // The monitor's size in pixels (full-screen) or the window's.
  std::pair<int, int> monitor_size() const;
  // The EGLDisplay and EGLContext of a share_gl window made through EGL (for GlShareGroup);
  // null otherwise, and egl_unavailable() says why (empty when share_gl was not asked).
  void* egl_display() const;
  void* egl_context() const;
  const std::string& egl_unavailable() const;

  std::function<void(int key, int mods)> on_key;
  std::function<void(double dx, double dy, int button)> on_drag;  // button 0 left, 1 right
  std::function<void(double dy)> on_scroll;

  struct Impl;

 private:
  Window();
  std::unique_ptr<Impl> impl_;
};

}  // namespace px
