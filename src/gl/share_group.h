// A window's GL context lent to the GL backends that render its frames (parallax view,
// docs/gpu.md "The window"): each backend's context is made on the window's EGL display and
// shares its objects, and each frame's EIA is interleaved into a buffer of the group's, which
// the window draws from as it is (FrameBackend::shared_eia): nothing is read back to show it.
// The buffers are the group's, not a backend's, so that a frame outlives the backend that
// rendered it (a finished stream's last frame stays on screen; M and [ ] make a new backend).
//
// Threads: made, and destroyed, on the window's thread with the window's context current there
// (its destructor deletes the buffers in that context); a backend takes buffers and counts its
// read-backs from the renderer's thread.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "core/image.h"
#include "core/status.h"
#include "gl/context.h"
#include "gl/resources.h"
#include "render/frame_backend.h"

namespace px {

// GPU -> host transfers of data (a buffer's bytes read into host memory), counted: what a
// frame costs in read-backs. The stage clock's timestamp queries are not counted.
struct GlReadBacks {
  std::uint64_t calls = 0, bytes = 0;
  friend bool operator==(const GlReadBacks&, const GlReadBacks&) = default;
};

class GlShareGroup {
 public:
  // egl_display, egl_context: the window's EGLDisplay (initialised) and EGLContext, which
  // outlive the group.
  GlShareGroup(void* egl_display, void* egl_context) : display_(egl_display), context_(egl_context) {}
  // Deletes the EIA buffers: on the window's thread with its context current, once every
  // backend made on the group and every DeviceEia handle of it have gone.
  ~GlShareGroup();
  GlShareGroup(const GlShareGroup&) = delete;
  GlShareGroup& operator=(const GlShareGroup&) = delete;

  // A context of the group for the calling thread (a backend's: GlContext::create_shared).
  StatusOr<std::shared_ptr<GlContext>> make_context() const { return GlContext::create_shared(display_, context_); }

  // One EIA buffer and what its margin was cleared to (the backend's: gl_backend.cpp).
  struct EiaSlot {
    DeviceEia eia;      // as handed out: eia.buffer is buffer.id()
    GlBuffer buffer;
    Rgba8 background = 0;
    std::size_t px = 0;  // the margin cleared for an EIA of this many pixels (0: not yet)
  };
  // A buffer that no one else holds (neither a backend nor a handle to its EIA), made when
  // every one is held: at most one a backend plus the handles in flight (LiveRenderer: the
  // newest frame's and the window's). Its contents are a former frame's.
  std::shared_ptr<EiaSlot> take_eia();
  std::size_t eia_buffers() const;  // made so far

  // The read-backs of every backend made on the group, since it was made.
  void count_read_back(std::size_t bytes) {
    calls_.fetch_add(1, std::memory_order_relaxed);
    bytes_.fetch_add(bytes, std::memory_order_relaxed);
  }
  GlReadBacks read_backs() const { return {calls_.load(), bytes_.load()}; }

 private:
  void* display_;
  void* context_;
  mutable std::mutex mutex_;
  std::vector<std::shared_ptr<EiaSlot>> slots_;
  std::atomic<std::uint64_t> calls_{0}, bytes_{0};
};

}  // namespace px
