// A headless OpenGL 4.5 core context for compute (no window, no X server): EGL with
// EGL_EXT_platform_device (NVIDIA's driver) when the client library offers it, else
// EGL_MESA_platform_surfaceless (Mesa: llvmpipe here and in CI). No surface is made: the
// context is current with EGL_NO_SURFACE and everything is drawn into buffers.
//
// EGL and GL are loaded at run time through libepoxy, so a program that never creates a
// context (the CPU backend) never loads them. One context per process, current on the
// thread that created it; every GL object of src/gl is used on that thread only.
#pragma once

#include <memory>
#include <string>

#include "core/status.h"

namespace px {

struct GlInfo {
  std::string platform;  // "device" (EGL_EXT_platform_device), "surfaceless", or "shared" (a window's display)
  std::string renderer;  // GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
  std::string version;   // GL_VERSION
  int major = 0, minor = 0;
  // GL_NV_shader_atomic_int64 + GL_ARB_gpu_shader_int64: the splat's one-pass 64-bit
  // depth|colour atomicMin. Without them it takes two passes with 32-bit atomics.
  bool atomic_int64 = false;
};

class GlContext {
 public:
  // The context, or one line saying what is missing: no EGL library, neither platform, no
  // 4.5 core context, no compute shaders. The environment variable PARALLAX_GL_PLATFORM
  // (device|surfaceless) allows only that platform, and PARALLAX_GL_NO_INT64=1 makes the
  // splat take the 32-bit path even where 64-bit atomics exist (both for tests).
  static StatusOr<std::shared_ptr<GlContext>> create();
  // A context on the EGL display of another one (a window's: gl/share_group.h), sharing its
  // objects (buffers, textures, syncs), current on the calling thread without a surface; or
  // one line saying what the display lacks. The display is the other context's: it stays
  // initialised when this context goes. PARALLAX_GL_NO_INT64 and PARALLAX_GL_INT64_FORCE as for
  // create(); info().platform is "shared".
  static StatusOr<std::shared_ptr<GlContext>> create_shared(void* egl_display, void* egl_context);
  // Released from the thread it is current on when destroyed there (a shared context is
  // destroyed on its renderer's thread; another thread's current context is left alone).
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  const GlInfo& info() const { return info_; }
  // "llvmpipe (...), OpenGL 4.5 (Core Profile) Mesa 22.3.6, EGL surfaceless, 32-bit atomics"
  std::string describe() const;

 private:
  GlContext() = default;
  // The 4.5 core context on display_ (initialised), sharing share's objects (or none), made
  // current; then info_ filled in.
  Status make(void* share);
  void* display_ = nullptr;  // EGLDisplay
  void* context_ = nullptr;  // EGLContext
  bool owns_display_ = true;  // terminated with the context (not another context's display)
  GlInfo info_;
};

}  // namespace px
