#include "gl/resources.h"

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <string_view>

#include <epoxy/gl.h>

#include "core/status.h"

namespace px {

GlBuffer::~GlBuffer() {
  if (id_) glDeleteBuffers(1, &id_);
}

namespace {
std::atomic<std::uint64_t> written{0};  // gl_bytes_written's
std::atomic<std::uint64_t> mapped{0};   // gl_mapped_bytes_written's
std::atomic<std::uint64_t> made{0};     // gl_buffers_made's
std::atomic<std::uint64_t> reads{0};    // gl_buffer_reads'
std::atomic<std::uint64_t> dispatches{0};  // gl_dispatches'
}  // namespace

bool GlBuffer::reserve(std::size_t bytes) {
  bytes = std::max<std::size_t>(bytes, 16);
  if (id_ && bytes <= capacity_) return false;
  if (id_) glDeleteBuffers(1, &id_);
  glCreateBuffers(1, &id_);
  glNamedBufferData(id_, GLsizeiptr(bytes), nullptr, GL_DYNAMIC_DRAW);
  capacity_ = bytes;
  ++made;
  return true;
}

GlUploadRing::~GlUploadRing() {
  for (void*& f : fences_)
    if (f) glDeleteSync(static_cast<GLsync>(f));
  if (id_) {
    glUnmapNamedBuffer(id_);
    glDeleteBuffers(1, &id_);
  }
}

void GlUploadRing::wait(std::size_t r) {
  if (!fences_[r]) return;
  const GLsync f = static_cast<GLsync>(fences_[r]);
  // (the first wait flushes the commands before the fence, so that it can signal)
  for (GLbitfield flags = GL_SYNC_FLUSH_COMMANDS_BIT;; flags = 0) {
    const GLenum got = glClientWaitSync(f, flags, GLuint64(1000000000));
    if (got == GL_ALREADY_SIGNALED || got == GL_CONDITION_SATISFIED || got == GL_WAIT_FAILED) break;
  }
  glDeleteSync(f);
  fences_[r] = nullptr;
}

namespace {
// PARALLAX_GL_UPLOAD_RING=0: GlUploadRing::put writes through glNamedBufferSubData instead (the
// path before the ring, for comparing the two in one binary).
bool ring_on() {
  static const bool on = [] {
    const char* v = std::getenv("PARALLAX_GL_UPLOAD_RING");
    return !(v && std::string_view(v) == "0");
  }();
  return on;
}
}  // namespace

void GlUploadRing::begin(std::size_t bytes) {
  PX_ASSERT(!open_);
  open_ = true;
  direct_ = !ring_on();
  if (direct_) return;
  bytes = (std::max<std::size_t>(bytes, 16) + 15) & ~std::size_t(15);
  if (bytes > region_) {
    // A new storage: the old one's copies finish on the GPU whatever happens to it here
    // (a buffer deleted while the GPU reads it lives until it is done).
    for (void*& f : fences_)
      if (f) {
        glDeleteSync(static_cast<GLsync>(f));
        f = nullptr;
      }
    if (id_) {
      glUnmapNamedBuffer(id_);
      glDeleteBuffers(1, &id_);
    }
    region_ = (bytes + bytes / 8 + 255) & ~std::size_t(255);
    const GLbitfield flags = GL_MAP_WRITE_BIT | GL_MAP_PERSISTENT_BIT | GL_MAP_COHERENT_BIT;
    glCreateBuffers(1, &id_);
    glNamedBufferStorage(id_, GLsizeiptr(kRegions * region_), nullptr, flags);
    map_ = static_cast<std::byte*>(glMapNamedBufferRange(id_, 0, GLsizeiptr(kRegions * region_), flags));
    PX_ASSERT(map_ != nullptr);  // (a GL 4.5 context maps persistently: ARB_buffer_storage is core)
    ++made;
  }
  current_ = (current_ + 1) % kRegions;
  wait(current_);
  used_ = 0;
  limit_ = bytes;
}

void GlUploadRing::put(const void* data, std::size_t bytes, GlBuffer& dst, std::size_t dst_offset) {
  if (direct_) {
    dst.write(data, bytes, dst_offset);
    return;
  }
  PX_ASSERT(open_ && used_ + bytes <= limit_ && dst_offset + bytes <= dst.capacity());
  if (bytes == 0) return;
  const std::size_t at = current_ * region_ + used_;
  std::memcpy(map_ + at, data, bytes);  // the upload: coherent, seen by the copy issued next
  glCopyNamedBufferSubData(id_, dst.id(), GLintptr(at), GLintptr(dst_offset), GLsizeiptr(bytes));
  used_ += (bytes + 15) & ~std::size_t(15);
  written += bytes;
  mapped += bytes;
}

void GlUploadRing::end() {
  PX_ASSERT(open_);
  open_ = false;
  if (!direct_ && used_ > 0) fences_[current_] = glFenceSync(GL_SYNC_GPU_COMMANDS_COMPLETE, 0);
}

std::uint64_t gl_mapped_bytes_written() { return mapped.load(); }

std::uint64_t gl_buffers_made() { return made.load(); }

void GlBuffer::write(const void* data, std::size_t bytes, std::size_t offset) {
  glNamedBufferSubData(id_, GLintptr(offset), GLsizeiptr(bytes), data);
  written += bytes;
}

std::uint64_t gl_bytes_written() { return written.load(); }

void GlBuffer::copy(const GlBuffer& src, std::size_t src_offset, std::size_t dst_offset, std::size_t bytes) {
  if (bytes) glCopyNamedBufferSubData(src.id_, id_, GLintptr(src_offset), GLintptr(dst_offset), GLsizeiptr(bytes));
}

void GlBuffer::read(void* out, std::size_t bytes) const {
  glGetNamedBufferSubData(id_, 0, GLsizeiptr(bytes), out);
  ++reads;
}

std::uint64_t gl_buffer_reads() { return reads.load(); }

std::uint64_t gl_dispatches() { return dispatches.load(); }

void GlBuffer::fill(std::uint32_t value, std::size_t bytes) {
  glClearNamedBufferSubData(id_, GL_R32UI, 0, GLsizeiptr(bytes), GL_RED_INTEGER, GL_UNSIGNED_INT, &value);
}

void GlBuffer::fill(std::uint32_t low, std::uint32_t high, std::size_t bytes) {
  const std::uint32_t pattern[2] = {low, high};  // a little-endian uint64
  glClearNamedBufferSubData(id_, GL_RG32UI, 0, GLsizeiptr(bytes), GL_RG_INTEGER, GL_UNSIGNED_INT, pattern);
}

void GlBuffer::bind(unsigned binding) const { glBindBufferBase(GL_SHADER_STORAGE_BUFFER, binding, id_); }

void bind_in_order(std::initializer_list<const GlBuffer*> buffers) {
  GLuint k = 0;
  for (const GlBuffer* b : buffers) b->bind(k++);
}

namespace {
void barrier(Visible visible) {
  glMemoryBarrier(visible == Visible::ToCopies     ? GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT
                  : visible == Visible::ToCommands ? GL_SHADER_STORAGE_BARRIER_BIT | GL_COMMAND_BARRIER_BIT
                                                   : GL_SHADER_STORAGE_BARRIER_BIT);
}
}  // namespace

void dispatch(unsigned x, unsigned y, unsigned z, Visible visible) {
  glDispatchCompute(x, y, z);
  ++dispatches;
  barrier(visible);
}

void dispatch_indirect(const GlBuffer& sizes, std::size_t offset, Visible visible) {
  glBindBuffer(GL_DISPATCH_INDIRECT_BUFFER, sizes.id());
  glDispatchComputeIndirect(GLintptr(offset));
  ++dispatches;
  barrier(visible);
}

void gpu_finish() { glFinish(); }

std::int64_t max_storage_block() {
  GLint64 block = 0;
  glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &block);
  return block;
}

GpuStageClock::~GpuStageClock() {
  if (!queries_.empty()) glDeleteQueries(GLsizei(queries_.size()), queries_.data());
}

void GpuStageClock::start() {
  used_ = 0;
  stages_.clear();
  stamp();
}

void GpuStageClock::mark(const char* name) {
  stamp();
  stages_.push_back(name);
}

void GpuStageClock::finish(StageTimer& timer) {
  times_.resize(used_);
  for (std::size_t i = 0; i < used_; ++i) glGetQueryObjectui64v(queries_[i], GL_QUERY_RESULT, &times_[i]);
  for (std::size_t i = 0; i < stages_.size(); ++i)
    timer.add(stages_[i], double(times_[i + 1] >= times_[i] ? times_[i + 1] - times_[i] : 0) * 1e-6);
}

void GpuStageClock::stamp() {
  if (used_ == queries_.size()) {
    GLuint q = 0;
    glGenQueries(1, &q);
    queries_.push_back(q);
  }
  glQueryCounter(queries_[used_++], GL_TIMESTAMP);
}

}  // namespace px
