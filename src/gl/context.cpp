#include "gl/context.h"

#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include <dlfcn.h>
#include <link.h>

#include <epoxy/egl.h>
#include <epoxy/gl.h>

namespace px {
namespace {

bool has_extension(const char* list, std::string_view name) {
  if (!list) return false;
  std::string_view all(list);
  for (std::size_t pos = 0; (pos = all.find(name, pos)) != std::string_view::npos; pos += name.size()) {
    const bool starts = pos == 0 || all[pos - 1] == ' ';
    const bool ends = pos + name.size() == all.size() || all[pos + name.size()] == ' ';
    if (starts && ends) return true;
  }
  return false;
}

bool has_gl_extension(std::string_view name) {
  GLint n = 0;
  glGetIntegerv(GL_NUM_EXTENSIONS, &n);
  for (GLint i = 0; i < n; ++i) {
    const char* e = reinterpret_cast<const char*>(glGetStringi(GL_EXTENSIONS, GLuint(i)));
    if (e && name == e) return true;
  }
  return false;
}

std::string egl_error() {
  char buf[32];
  std::snprintf(buf, sizeof buf, "EGL error 0x%04x", unsigned(eglGetError()));
  return buf;
}

// An initialised display on the first platform that gives one, or why none did.
StatusOr<EGLDisplay> open_display(std::string& platform) {
  const char* only = std::getenv("PARALLAX_GL_PLATFORM");
  const std::string want = only ? only : "";
  if (!want.empty() && want != "device" && want != "surfaceless")
    return Status::error("PARALLAX_GL_PLATFORM=" + want + ": expected device or surfaceless");
  // Client extensions (EGL 1.5 / EGL_EXT_client_extensions): the platforms this EGL offers.
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!client) return Status::error("GL backend: EGL has no client extensions (EGL_EXT_client_extensions), so no headless platform");
  std::string tried;
  if ((want.empty() || want == "device") && has_extension(client, "EGL_EXT_platform_device") &&
      has_extension(client, "EGL_EXT_device_enumeration")) {
    tried += " EGL_EXT_platform_device";
    EGLDeviceEXT devices[16];
    EGLint count = 0;
    if (eglQueryDevicesEXT(16, devices, &count)) {
      for (EGLint i = 0; i < count; ++i) {
        // Mesa lists its software device too; a device without a DRM node or NVIDIA's is
        // still usable, the first that initialises wins.
        EGLDisplay dpy = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
        EGLint maj = 0, min = 0;
        if (dpy != EGL_NO_DISPLAY && eglInitialize(dpy, &maj, &min)) {
          platform = "device";
          return dpy;
        }
      }
    }
  }
  if ((want.empty() || want == "surfaceless") && has_extension(client, "EGL_MESA_platform_surfaceless")) {
    tried += " EGL_MESA_platform_surfaceless";
    EGLDisplay dpy = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    EGLint maj = 0, min = 0;
    if (dpy != EGL_NO_DISPLAY && eglInitialize(dpy, &maj, &min)) {
      platform = "surfaceless";
      return dpy;
    }
  }
  if (tried.empty())
    return Status::error(std::string("GL backend: EGL offers no headless platform") +
                         (want.empty() ? "" : " allowed by PARALLAX_GL_PLATFORM=" + want) +
                         " (neither EGL_EXT_platform_device nor EGL_MESA_platform_surfaceless)");
  return Status::error("GL backend: no EGL display could be initialised (tried" + tried + "): " + egl_error());
}

// Keeps every Mesa DRI driver that eglInitialize loaded (swrast_dri.so for llvmpipe, the
// *_dri.so of a hardware driver) mapped until the process ends, as the driver of a process's
// first display is in most GL programs. Without it eglTerminate unloads the driver, and with
// it the only pointer to memory the driver keeps for the process's life: Mesa 22.3's CPU
// topology (util_cpu_caps.L3_affinity_mask, 128 bytes a L3 cache, allocated only on AMD Zen
// processors and never freed). LeakSanitizer then reports that block as a direct leak at exit,
// from a module it can no longer name: "<unknown module>", or whichever library was mapped at
// that address later (libpcl_io on one machine). Pinned, the block stays reachable from the
// driver's data, and a second context does not load the driver (and LLVM) again. NVIDIA's
// EGL has no DRI driver; nothing is pinned there.
void keep_dri_drivers_loaded() {
  std::vector<std::string> drivers;
  dl_iterate_phdr(
      [](dl_phdr_info* info, std::size_t, void* out) {
        const std::string_view name = info->dlpi_name ? info->dlpi_name : "";
        if (name.ends_with("_dri.so")) static_cast<std::vector<std::string>*>(out)->emplace_back(name);
        return 0;
      },
      &drivers);
  // Outside dl_iterate_phdr, which holds the loader's lock. RTLD_NOLOAD: only the library
  // already loaded, promoted to RTLD_NODELETE; the handle is never closed, on purpose.
  for (const std::string& d : drivers) dlopen(d.c_str(), RTLD_LAZY | RTLD_NOLOAD | RTLD_NODELETE);
}

}  // namespace

StatusOr<std::shared_ptr<GlContext>> GlContext::create() {
  // libepoxy loads libEGL on the first EGL call; without it there is nothing to call.
  if (!epoxy_has_egl())
    return Status::error("GL backend: no EGL library (libEGL.so.1) could be loaded; install the GL driver (Mesa: libegl1, libgl1-mesa-dri)");
  std::shared_ptr<GlContext> ctx(new GlContext());
  PX_ASSIGN_OR_RETURN(EGLDisplay dpy, open_display(ctx->info_.platform));
  ctx->display_ = dpy;
  keep_dri_drivers_loaded();
  PX_RETURN_IF_ERROR(ctx->make(EGL_NO_CONTEXT));
  return ctx;
}

StatusOr<std::shared_ptr<GlContext>> GlContext::create_shared(void* egl_display, void* egl_context) {
  PX_ASSERT(egl_display && egl_context);
  if (!epoxy_has_egl()) return Status::error("GL backend: no EGL library (libEGL.so.1) could be loaded");
  std::shared_ptr<GlContext> ctx(new GlContext());
  ctx->display_ = egl_display;
  ctx->owns_display_ = false;
  ctx->info_.platform = "shared";
  keep_dri_drivers_loaded();
  PX_RETURN_IF_ERROR(ctx->make(egl_context));
  return ctx;
}

Status GlContext::make(void* share) {
  EGLDisplay dpy = display_;
  const char* ext = eglQueryString(dpy, EGL_EXTENSIONS);
  if (!has_extension(ext, "EGL_KHR_surfaceless_context"))
    return Status::error("GL backend: the EGL display has no EGL_KHR_surfaceless_context (a context without a surface)");
  if (!eglBindAPI(EGL_OPENGL_API)) return Status::error("GL backend: EGL cannot bind desktop OpenGL: " + egl_error());
  // No config where EGL_KHR_no_config_context allows it (Mesa's surfaceless and device
  // displays list none for desktop GL), else the first OpenGL one.
  EGLConfig config = EGL_NO_CONFIG_KHR;
  if (!has_extension(ext, "EGL_KHR_no_config_context")) {
    const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLint configs = 0;
    if (!eglChooseConfig(dpy, config_attribs, &config, 1, &configs) || configs < 1)
      return Status::error("GL backend: the EGL display has neither EGL_KHR_no_config_context nor an OpenGL config: " + egl_error());
  }
  const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
                            EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  EGLContext c = eglCreateContext(dpy, config, static_cast<EGLContext>(share), attribs);
  if (c == EGL_NO_CONTEXT)
    return Status::error(std::string("GL backend: the driver gives no OpenGL 4.5 core context") +
                         (share != EGL_NO_CONTEXT ? " sharing the window's" : "") + " (" + egl_error() +
                         "); OpenGL 4.5 with compute shaders is needed");
  context_ = c;
  if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, c))
    return Status::error("GL backend: the OpenGL context cannot be made current without a surface: " + egl_error());
  GlInfo& info = info_;
  const auto str = [](GLenum e) {
    const GLubyte* s = glGetString(e);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string("unknown");
  };
  info.renderer = str(GL_RENDERER);
  info.version = str(GL_VERSION);
  glGetIntegerv(GL_MAJOR_VERSION, &info.major);
  glGetIntegerv(GL_MINOR_VERSION, &info.minor);
  if (info.major * 10 + info.minor < 45)
    return Status::error("GL backend: " + info.renderer + " gives OpenGL " + info.version + "; 4.5 (core, with compute shaders) is needed");
  // PARALLAX_GL_NO_INT64=1: the 32-bit path even where 64-bit atomics exist; else
  // PARALLAX_GL_INT64_FORCE=1: the 64-bit path even where the driver lists neither extension
  // (its shaders then fail to compile where it has none: how gpu-bench.sh's fallback is tested).
  const auto env_is_1 = [](const char* name) {
    const char* v = std::getenv(name);
    return v && std::strcmp(v, "1") == 0;
  };
  info.atomic_int64 = !env_is_1("PARALLAX_GL_NO_INT64") &&
                      (env_is_1("PARALLAX_GL_INT64_FORCE") ||
                       (has_gl_extension("GL_NV_shader_atomic_int64") && has_gl_extension("GL_ARB_gpu_shader_int64")));
  return ok_status();
}

GlContext::~GlContext() {
  if (!display_) return;
  // (a shared context's display is the window's, whose context may be current here)
  const bool current = !context_ || eglGetCurrentContext() == context_;
  if (current) eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  if (context_) eglDestroyContext(display_, context_);
  if (owns_display_) eglTerminate(display_);
  if (current) eglReleaseThread();
}

std::string GlContext::describe() const {
  return info_.renderer + ", OpenGL " + info_.version + ", EGL " + info_.platform + ", " +
         (info_.atomic_int64 ? "64-bit atomics (one splat pass)" : "32-bit atomics (splat depth pass + colour pass)");
}

}  // namespace px
