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

// A persistent mapped upload ring (docs/gpu.md "A moving frame's points: one upload"): one
// buffer of three regions, its storage made once (glNamedBufferStorage, GL_MAP_WRITE_BIT |
// GL_MAP_PERSISTENT_BIT | GL_MAP_COHERENT_BIT) and mapped once for its life, into which a
// frame's points are written by the host straight from their arrays (the upload's one host
// copy: no driver staging copy, as glNamedBufferSubData may make, and nothing allocated a
// frame), then copied on the GPU into the buffers the shaders read
// (glCopyNamedBufferSubData). A region is fenced (glFenceSync) after the copies out of it are
// issued, and written again only once the GPU has done them (glClientWaitSync): with three
// regions the host fills one while the GPU may still copy out of the other two. Grows (a new
// storage, the counter below) only when a frame needs more than a region holds: to that
// frame's need and an eighth more. PARALLAX_GL_UPLOAD_RING=0 writes through glNamedBufferSubData
// instead (the path before it, to compare the two in one binary). Sizes and offsets in bytes.
class GlUploadRing {
 public:
  static constexpr std::size_t kRegions = 3;
  GlUploadRing() = default;
  GlUploadRing(const GlUploadRing&) = delete;
  GlUploadRing& operator=(const GlUploadRing&) = delete;
  ~GlUploadRing();

  // Starts a frame's upload of at most `bytes` (in pieces of any size; each piece starts on
  // a 16-byte boundary of the region, so `bytes` counts 15 more a piece) into the next region, once
  // the GPU has done the copies out of it.
  void begin(std::size_t bytes);
  // `bytes` of data into the region, then onto the GPU into dst at dst_offset (dst holds them).
  void put(const void* data, std::size_t bytes, GlBuffer& dst, std::size_t dst_offset);
  template <typename T>
  void put(const std::vector<T>& v, GlBuffer& dst, std::size_t dst_offset_elems = 0) {
    if (!v.empty()) put(v.data(), v.size() * sizeof(T), dst, dst_offset_elems * sizeof(T));
  }
  // Ends the frame's upload: the region fenced after its copies.
  void end();
  std::size_t region_bytes() const { return region_; }
  // The bytes a region must hold for `pieces` pieces of `bytes` in all (begin's rule).
  static std::size_t need(std::size_t bytes, std::size_t pieces) { return bytes + 15 * pieces; }

 private:
  void wait(std::size_t r);
  unsigned id_ = 0;
  std::size_t region_ = 0;     // bytes a region
  std::byte* map_ = nullptr;   // the whole buffer, mapped for its life
  std::size_t current_ = kRegions - 1, used_ = 0, limit_ = 0;
  bool open_ = false, direct_ = false;  // direct_: PARALLAX_GL_UPLOAD_RING=0 (glNamedBufferSubData, as before)
  void* fences_[kRegions] = {};  // GLsync, one a region (null: none pending)
};

// Bytes written from the host into GL buffers (GlBuffer::write, upload, and GlUploadRing::put)
// by this process since it started, on every thread: declared in gl/gl_backend.h for the commands.
std::uint64_t gl_bytes_written();
// Of those, the bytes written into upload rings' mappings (GlUploadRing::put).
std::uint64_t gl_mapped_bytes_written();
// GL buffer storage made by this process since it started (a GlBuffer made or grown, an
// upload ring made or grown), on every thread: the test that a steady frame allocates none.
std::uint64_t gl_buffers_made();
// GlBuffer::read calls (each waits for the GPU's work on the buffer) by this process since it
// started, on every thread.
std::uint64_t gl_buffer_reads();
// Compute dispatches (dispatch, dispatch_indirect) issued by this process since it started,
// on every thread.
std::uint64_t gl_dispatches();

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
