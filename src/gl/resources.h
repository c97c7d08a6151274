// The GL plumbing the backend's stages (gl_backend.cpp) are made of: shader storage buffers,
// compute dispatches and their barriers, the stage clock's timestamp queries and the driver's
// storage block limit (programs and their uniforms: gl/program.h). Needs a current GlContext (gl/context.h) and its thread. No GL
// header here: buffers and queries are plain GL names (unsigned).
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <vector>

#include "core/stage_timer.h"

namespace px {

// A shader storage buffer that only grows; its contents are lost when it does. Sizes and
// offsets in bytes. Neither copied nor moved: the backend holds its buffers for its life.
class GlBuffer {
 public:
  GlBuffer() = default;
  GlBuffer(const GlBuffer&) = delete;
  GlBuffer& operator=(const GlBuffer&) = delete;
  ~GlBuffer();

  unsigned id() const { return id_; }
  std::size_t capacity() const { return capacity_; }
  // At least `bytes` (and 16) of storage; returns true when the storage was made anew.
  bool reserve(std::size_t bytes);
  // v's elements from element offset_elems on (nothing for an empty v).
  template <typename T>
  void upload(const std::vector<T>& v, std::size_t offset_elems = 0) {
    if (!v.empty()) write(v.data(), v.size() * sizeof(T), offset_elems * sizeof(T));
  }
  void write(const void* data, std::size_t bytes, std::size_t offset = 0);
  // `bytes` of src from src_offset to dst_offset here, on the GPU (glCopyNamedBufferSubData).
  void copy(const GlBuffer& src, std::size_t src_offset, std::size_t dst_offset, std::size_t bytes);
  // The first `bytes` into out (which holds them).
  void read(void* out, std::size_t bytes) const;
  // The first `bytes` as 32-bit words of `value` (GL_R32UI), or as 64-bit words of the pair
  // (low, high) (GL_RG32UI).
  void fill(std::uint32_t value, std::size_t bytes);
  void fill(std::uint32_t low, std::uint32_t high, std::size_t bytes);
  // To shader storage binding `binding`.
  void bind(unsigned binding) const;

 private:
  unsigned id_ = 0;
  std::size_t capacity_ = 0;
};

// Bytes written from the host into GL buffers (GlBuffer::write, upload) by this process since
// it started, on every thread: declared in gl/gl_backend.h for the commands.
std::uint64_t gl_bytes_written();
// GlBuffer::read calls (each waits for the GPU's work on the buffer) by this process since it
// started, on every thread.
std::uint64_t gl_buffer_reads();

// Binds buffers to the shader storage bindings 0, 1, ... in their order.
void bind_in_order(std::initializer_list<const GlBuffer*> buffers);

// Whom a dispatch's writes to storage buffers must be visible to once it returns: the later
// dispatches' storage reads, or those and the buffer commands (GlBuffer's read, write and
// fill: GL_BUFFER_UPDATE_BARRIER_BIT) too.
// ToCommands: the later dispatches' storage reads and their indirect sizes
// (GL_COMMAND_BARRIER_BIT: a dispatch that wrote the sizes dispatch_indirect reads).
enum class Visible { ToShaders, ToCopies, ToCommands };
// Runs the program in use (GlProgram::use) over x * y * z workgroups, then the barrier.
void dispatch(unsigned x, unsigned y, unsigned z, Visible visible = Visible::ToShaders);
// The same over the workgroups that `sizes` holds at byte `offset` (three 32-bit words, x y z,
// written there on the GPU: glDispatchComputeIndirect), nothing read back.
void dispatch_indirect(const GlBuffer& sizes, std::size_t offset, Visible visible = Visible::ToShaders);
// Waits until the GPU has done every command issued so far (glFinish).
void gpu_finish();

// Workgroups of `size` items covering n items.
inline unsigned groups(std::size_t n, std::size_t size) { return unsigned((n + size - 1) / size); }

// GL_MAX_SHADER_STORAGE_BLOCK_SIZE: the bytes one shader storage block may span.
std::int64_t max_storage_block();

// Stage times on the GPU's own clock: a timestamp query (GL_TIMESTAMP, core since 3.3) where
// the frame's GPU work starts and where each stage's commands end, read once the frame is
// done. Stages need no glFinish between them (each would drain the GPU's queue and leave it
// idle while the next stage's commands are made); a stage's time is the GPU's time from the
// previous mark to its own, so the stages add up to the frame's GPU time.
class GpuStageClock {
 public:
  GpuStageClock() = default;
  GpuStageClock(const GpuStageClock&) = delete;
  GpuStageClock& operator=(const GpuStageClock&) = delete;
  ~GpuStageClock();
  void start();
  // The commands issued since the last mark were stage `name`'s (a string that outlives the
  // frame: a literal).
  void mark(const char* name);
  // Waits for the last mark and adds every stage's time to timer (milliseconds).
  void finish(StageTimer& timer);

 private:
  void stamp();
  std::vector<unsigned> queries_;  // kept between frames
  std::size_t used_ = 0;
  std::vector<const char*> stages_;
  std::vector<std::uint64_t> times_;  // nanoseconds
};

}  // namespace px
