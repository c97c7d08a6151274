// A GL test program's one context (GlContext: one per process), made on first use; a failure
// to make it fails the test that asked, in GlContext::create's words.
#pragma once

#include <cstdlib>
#include <memory>

#include <gtest/gtest.h>

#include "gl/context.h"
#include "gl/gl_backend.h"
#include "render/render_settings.h"

namespace px::test {

inline std::shared_ptr<GlContext> context() {
  static StatusOr<std::shared_ptr<GlContext>> ctx = GlContext::create();
  if (!ctx.ok()) ADD_FAILURE() << ctx.status().message();
  return ctx.ok() ? ctx.value() : nullptr;
}

// The animated scene's settings for the GPU level-of-detail tests: method m, the per-frame
// level of detail (the sort builder), a background of its own.
inline RenderSettings per_frame_lod_settings(Method m) {
  RenderSettings s;
  s.method = m;
  s.lod.enabled = true;
  s.lod.per_frame = true;
  s.lod.method = LodMethod::Sort;
  s.background = pack_rgba(10, 20, 30);
  return s;
}

// A GL backend on the test context that builds moving points' levels on the GPU
// (PARALLAX_GL_GPU_LOD=1 while it is made) and, with select, chooses each view's level and
// chunks there too (PARALLAX_GL_GPU_SELECT=1).
inline StatusOr<std::unique_ptr<FrameBackend>> make_gpu_lod_backend(const Display& d, const RenderSettings& s, bool select = false) {
  setenv("PARALLAX_GL_GPU_LOD", "1", 1);
  if (select) setenv("PARALLAX_GL_GPU_SELECT", "1", 1);
  auto backend = make_gl_backend(context(), d, s.supersample, s.method);
  unsetenv("PARALLAX_GL_GPU_LOD");
  unsetenv("PARALLAX_GL_GPU_SELECT");
  return backend;
}

}  // namespace px::test
