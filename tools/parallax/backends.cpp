#include "backends.h"

#include "gl/context.h"
#include "gl/gl_backend.h"

namespace px::cli {

namespace {
// The process's one GL context (GlContextUse::kProcess), made by the first backend that needs it.
std::shared_ptr<GlContext>& gl_context() {
  static std::shared_ptr<GlContext> ctx;
  return ctx;
}
}  // namespace

BackendFactory backend_factory(Backend b, const Display& d, GlContextUse use, std::shared_ptr<GlShareGroup> share) {
  if (b == Backend::Cpu) return [](const RenderSettings&) { return StatusOr<std::unique_ptr<FrameBackend>>(std::unique_ptr<FrameBackend>()); };
  return [d, use, share](const RenderSettings& s) -> StatusOr<std::unique_ptr<FrameBackend>> {
    std::shared_ptr<GlContext> ctx;
    if (share) {
      PX_ASSERT(use == GlContextUse::kPerBackend);
      PX_ASSIGN_OR_RETURN(ctx, share->make_context());
    } else if (use == GlContextUse::kPerBackend) {
      PX_ASSIGN_OR_RETURN(ctx, GlContext::create());
    } else {
      std::shared_ptr<GlContext>& shared = gl_context();
      if (!shared) {
        PX_ASSIGN_OR_RETURN(shared, GlContext::create());
      }
      ctx = shared;
    }
    StatusOr<std::unique_ptr<FrameBackend>> made = make_gl_backend(std::move(ctx), d, s.supersample, s.method, share);
    if (!made.ok())  // the backend's words (a buffer the driver cannot hold); the options that sized it
      return Status::error("--backend gl --supersample " + std::to_string(s.supersample) + ": " + made.status().message());
    return made;
  };
}

nlohmann::json backend_json(Backend b) {
  nlohmann::json j{{"name", backend_name(b)}};
  if (const std::shared_ptr<GlContext>& ctx = gl_context(); b == Backend::Gl && ctx) {
    const GlInfo& i = ctx->info();
    j["renderer"] = i.renderer;
    j["version"] = i.version;
    j["egl_platform"] = i.platform;
    j["atomic_int64"] = i.atomic_int64;
    j["stage_clock"] = "gl_timestamp";  // the stages the GPU runs are timed by its timestamp queries (gl_backend.cpp)
  }
  return j;
}

}  // namespace px::cli
