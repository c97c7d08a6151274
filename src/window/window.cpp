#include "window/window.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <GLFW/glfw3.h>
#define GLFW_EXPOSE_NATIVE_EGL
#include <GLFW/glfw3native.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "window/shaders.h"

namespace px {
namespace {

std::string g_glfw_error;

void glfw_error(int, const char* description) { g_glfw_error = description ? description : "unknown error"; }

// Compiles shaders/NAME; an error names the shader and repeats the driver's log (which
// gives the line as 0(LINE) or 0:LINE).
StatusOr<GLuint> compile(const char* name, GLenum type) {
  const char* source = shader_source(name);
  if (!source) return Status::error(std::string("shader ") + name + " is not built into the program");
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &source, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {0};
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    std::string text(log);
    std::replace(text.begin(), text.end(), '\n', ' ');
    glDeleteShader(s);
    return Status::error(std::string("shaders/") + name + ": " + text);
  }
  return s;
}

}  // namespace

struct Window::Impl {
  GLFWwindow* window = nullptr;
  GLuint program = 0, texture = 0, vao = 0;
  GLuint buffer_texture = 0;  // show_buffer's view of a shared buffer (texture unit 1)
  GLint max_buffer_texels = 0;
  int tex_w = 0, tex_h = 0;
  bool egl = false;           // made through EGL (share_gl)
  std::string egl_unavailable;
  // The eia_w x eia_h image (or view: one view of it, an EIA) at the largest whole scale that
  // fits the framebuffer, centred; from the texture, or from the buffer texture.
  void draw(int eia_w, int eia_h, bool from_buffer, const EiaView* view = nullptr);
  double last_x = 0, last_y = 0;
  int monitor_w = 0, monitor_h = 0;
};

Window::Window() : impl_(std::make_unique<Impl>()) {}

Window::~Window() {
  if (impl_->window) {
    glfwMakeContextCurrent(impl_->window);
    if (impl_->program) glDeleteProgram(impl_->program);
    if (impl_->texture) glDeleteTextures(1, &impl_->texture);
    if (impl_->vao) glDeleteVertexArrays(1, &impl_->vao);
    if (impl_->buffer_texture) glDeleteTextures(1, &impl_->buffer_texture);
    glfwDestroyWindow(impl_->window);
  }
  // No glfwTerminate(): it unloads the GL driver (Mesa's is dlopen()ed), and what the driver
  // keeps for the process would then show as leaks of an unknown module under LeakSanitizer.
  // One window per process, so the process's exit releases the rest.
}

StatusOr<std::unique_ptr<Window>> Window::open(const WindowOptions& o) {
  glfwSetErrorCallback(glfw_error);
  if (!glfwInit())
    return Status::error("cannot open a window: " + g_glfw_error + " (no display? set DISPLAY, or run under xvfb-run)");
  std::unique_ptr<Window> w(new Window());
  Impl& m = *w->impl_;
  GLFWmonitor* monitor = nullptr;
  int count = 0;
  GLFWmonitor** monitors = glfwGetMonitors(&count);
  if (o.fullscreen) {
    if (o.monitor < 0 || o.monitor >= count)
      return Status::error("monitor " + std::to_string(o.monitor) + ": there are " + std::to_string(count) + " monitor(s)");
    monitor = monitors[o.monitor];
  }
  if (count > 0) {
    const GLFWvidmode* mode = glfwGetVideoMode(monitor ? monitor : monitors[0]);
    m.monitor_w = mode->width;
    m.monitor_h = mode->height;
  }
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  int width = o.width, height = o.height;
  if (monitor) {
    const GLFWvidmode* mode = glfwGetVideoMode(monitor);
    width = mode->width;
    height = mode->height;
  }
  if (o.share_gl) {  // through EGL, 4.5 core: a GL backend's context shares its objects
    glfwWindowHint(GLFW_CONTEXT_CREATION_API, GLFW_EGL_CONTEXT_API);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
    m.window = glfwCreateWindow(width, height, o.title.c_str(), monitor, nullptr);
    if (m.window) {
      m.egl = glfwGetEGLContext(m.window) != EGL_NO_CONTEXT;
    } else {
      m.egl_unavailable = "no OpenGL 4.5 core window through EGL: " + g_glfw_error;
    }
  }
  if (!m.window) {
    glfwWindowHint(GLFW_CONTEXT_CREATION_API, GLFW_NATIVE_CONTEXT_API);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    m.window = glfwCreateWindow(width, height, o.title.c_str(), monitor, nullptr);
  }
  if (!m.window) return Status::error("cannot open a window with OpenGL 3.3 core: " + g_glfw_error);
  glfwMakeContextCurrent(m.window);
  glfwSwapInterval(1);
  glfwSetWindowUserPointer(m.window, w.get());
  glfwSetKeyCallback(m.window, [](GLFWwindow* win, int key, int, int action, int mods) {
    auto* self = static_cast<Window*>(glfwGetWindowUserPointer(win));
    if ((action == GLFW_PRESS || action == GLFW_REPEAT) && self->on_key) self->on_key(key, mods);
  });
  glfwSetCursorPosCallback(m.window, [](GLFWwindow* win, double x, double y) {
    auto* self = static_cast<Window*>(glfwGetWindowUserPointer(win));
    Impl& im = *self->impl_;
    const double dx = x - im.last_x, dy = y - im.last_y;
    im.last_x = x;
    im.last_y = y;
    const bool left = glfwGetMouseButton(win, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
    const bool right = glfwGetMouseButton(win, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS;
    if ((left || right) && self->on_drag) self->on_drag(dx, dy, right ? 1 : 0);
  });
  glfwSetScrollCallback(m.window, [](GLFWwindow* win, double, double dy) {
    auto* self = static_cast<Window*>(glfwGetWindowUserPointer(win));
    if (self->on_scroll) self->on_scroll(dy);
  });
  PX_ASSIGN_OR_RETURN(const GLuint vs, compile("present.vert", GL_VERTEX_SHADER));
  PX_ASSIGN_OR_RETURN(const GLuint fs, compile("present.frag", GL_FRAGMENT_SHADER));
  m.program = glCreateProgram();
  glAttachShader(m.program, vs);
  glAttachShader(m.program, fs);
  glLinkProgram(m.program);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint linked = 0;
  glGetProgramiv(m.program, GL_LINK_STATUS, &linked);
  if (!linked) return Status::error("shaders present.vert + present.frag do not link");
  glGenVertexArrays(1, &m.vao);
  glGenTextures(1, &m.texture);
  glBindTexture(GL_TEXTURE_2D, m.texture);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glGenTextures(1, &m.buffer_texture);
  glGetIntegerv(GL_MAX_TEXTURE_BUFFER_SIZE, &m.max_buffer_texels);
  glUseProgram(m.program);
  glUniform1i(glGetUniformLocation(m.program, "image"), 0);
  glUniform1i(glGetUniformLocation(m.program, "pixels"), 1);
  return w;
}

bool Window::should_close() const { return glfwWindowShouldClose(impl_->window); }
void Window::close() { glfwSetWindowShouldClose(impl_->window, GLFW_TRUE); }
void Window::poll(double timeout_s) {
  if (timeout_s > 0) glfwWaitEventsTimeout(timeout_s);
  else glfwPollEvents();
}
void Window::set_title(const std::string& title) { glfwSetWindowTitle(impl_->window, title.c_str()); }

std::pair<int, int> Window::framebuffer_size() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(impl_->window, &w, &h);
  return {w, h};
}

std::pair<int, int> Window::monitor_size() const { return {impl_->monitor_w, impl_->monitor_h}; }

void* Window::egl_display() const { return impl_->egl ? glfwGetEGLDisplay() : nullptr; }
void* Window::egl_context() const { return impl_->egl ? glfwGetEGLContext(impl_->window) : nullptr; }
const std::string& Window::egl_unavailable() const { return impl_->egl_unavailable; }

void Window::show(const Image<Rgba8>& image, bool upload) {
  Impl& m = *impl_;
  glBindTexture(GL_TEXTURE_2D, m.texture);
  if (image.width > 0 && image.height > 0 && (upload || m.tex_w != image.width || m.tex_h != image.height)) {
    // Rgba8 is R in the lowest byte: RGBA bytes in memory on this little-endian machine.
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, image.width, image.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, image.data.data());
    m.tex_w = image.width;
    m.tex_h = image.height;
  }
  m.draw(image.width, image.height, false);
}

void Window::show_buffer(unsigned buffer, int width, int height, const EiaView* view) {
  Impl& m = *impl_;
  const bool direct = std::int64_t(width) * height <= m.max_buffer_texels;
  if (width > 0 && height > 0) {
    if (direct) {
      glActiveTexture(GL_TEXTURE1);
      glBindTexture(GL_TEXTURE_BUFFER, m.buffer_texture);
      glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA8, buffer);  // (the buffer's current storage, every frame)
      glActiveTexture(GL_TEXTURE0);
    } else {  // the plain way: a copy into the texture, buffer to texture on the GPU
      glBindTexture(GL_TEXTURE_2D, m.texture);
      glBindBuffer(GL_PIXEL_UNPACK_BUFFER, buffer);
      glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width, height, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
      glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
      m.tex_w = width;
      m.tex_h = height;
    }
  }
  m.draw(width, height, direct, view);
}

void Window::Impl::draw(int eia_w, int eia_h, bool from_buffer, const EiaView* view) {
  PX_ASSERT(!view || (view->lenses_x * view->lens_px_x <= eia_w && view->lenses_y * view->lens_px_y <= eia_h &&
                      view->a >= 0 && view->a < view->lens_px_x && view->b >= 0 && view->b < view->lens_px_y));
  const int image_w = view ? view->lenses_x : eia_w, image_h = view ? view->lenses_y : eia_h;
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window, &fw, &fh);
  glViewport(0, 0, fw, fh);
  glClearColor(0.1f, 0.1f, 0.1f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  if (fw <= 0 || fh <= 0 || image_w <= 0 || image_h <= 0) return;  // minimised, or nothing yet
  const double fit = std::min(double(fw) / image_w, double(fh) / image_h);
  const double scale = fit >= 1.0 ? std::floor(fit) : fit;
  const double ox = std::floor((fw - image_w * scale) / 2), oy = std::floor((fh - image_h * scale) / 2);
  glUseProgram(program);
  glUniform1i(glGetUniformLocation(program, "from_buffer"), from_buffer ? 1 : 0);
  glUniform2i(glGetUniformLocation(program, "buffer_size"), eia_w, eia_h);
  glUniform1i(glGetUniformLocation(program, "one_view"), view ? 1 : 0);
  if (view) {
    glUniform2i(glGetUniformLocation(program, "view_size"), view->lenses_x, view->lenses_y);
    glUniform2i(glGetUniformLocation(program, "lens_px"), view->lens_px_x, view->lens_px_y);
    glUniform2i(glGetUniformLocation(program, "view"), view->a, view->b);
  }
  glUniform2f(glGetUniformLocation(program, "origin"), float(ox), float(oy));
  glUniform1f(glGetUniformLocation(program, "scale"), float(scale));
  glUniform1f(glGetUniformLocation(program, "window_height"), float(fh));
  glUniform4f(glGetUniformLocation(program, "outside"), 0.1f, 0.1f, 0.1f, 1.0f);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, texture);
  glBindVertexArray(vao);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glFinish();  // (show_buffer's contract: the buffer is read before it returns)
}

void Window::swap() { glfwSwapBuffers(impl_->window); }

Image<Rgba8> Window::read_pixels() const {
  const auto [fw, fh] = framebuffer_size();
  Image<Rgba8> flipped(fw, fh), out(fw, fh);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, fw, fh, GL_RGBA, GL_UNSIGNED_BYTE, flipped.data.data());
  for (int y = 0; y < fh; ++y)
    std::copy_n(&flipped.at(0, fh - 1 - y), fw, &out.at(0, y));
  return out;
}

}  // namespace px
