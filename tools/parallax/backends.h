// Where a command's frames render: the one backend factory of every command (render, bench,
// eval, view), and what report.json says of the backend.
#pragma once

#include <memory>

#include <nlohmann/json.hpp>

#include "display/display.h"
#include "gl/share_group.h"
#include "options.h"
#include "render/frame_backend.h"

namespace px::cli {

// Which GL context a gl backend renders in.
enum class GlContextUse {
  kProcess,     // the process's one context, made on the first call (on that thread) and kept (render, bench, eval)
  kPerBackend,  // a context of the backend's own, made on the calling thread and freed with it: a
                // renderer thread's (view), since a context current on a thread that has ended is never freed
};

// The factory of frame renderers' backends on b for frames of d: for cpu, null backends (the
// CPU never touches GL); for gl, a backend of the settings' method and supersample with its
// shaders compiled, or one line saying what is missing, or that the display's buffers exceed
// the driver's limits (naming the options that sized them).
// share: a window's (view; with kPerBackend): each gl backend's context shares the window's
// objects and its EIA stays in a buffer of the group's for the window to draw.
BackendFactory backend_factory(Backend b, const Display& d, GlContextUse use = GlContextUse::kProcess,
                               std::shared_ptr<GlShareGroup> share = nullptr);

// {"name": "cpu"}, or for gl also the renderer, version, EGL platform, whether the splat
// uses 64-bit atomics and how its stages are timed ("stage_clock"): report.json, bench's JSON
// and quality.json. After a backend of the process's context was made.
nlohmann::json backend_json(Backend b);

}  // namespace px::cli
