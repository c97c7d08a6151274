#include "gl/resources.h"

#include <algorithm>
#include <atomic>

#include <epoxy/gl.h>

namespace px {

GlBuffer::~GlBuffer() {
  if (id_) glDeleteBuffers(1, &id_);
}

bool GlBuffer::reserve(std::size_t bytes) {
  bytes = std::max<std::size_t>(bytes, 16);
  if (id_ && bytes <= capacity_) return false;
  if (id_) glDeleteBuffers(1, &id_);
  glCreateBuffers(1, &id_);
  glNamedBufferData(id_, GLsizeiptr(bytes), nullptr, GL_DYNAMIC_DRAW);
  capacity_ = bytes;
  return true;
}

namespace {
std::atomic<std::uint64_t> written{0};  // gl_bytes_written's
std::atomic<std::uint64_t> reads{0};    // gl_buffer_reads'
}  // namespace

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
  barrier(visible);
}

void dispatch_indirect(const GlBuffer& sizes, std::size_t offset, Visible visible) {
  glBindBuffer(GL_DISPATCH_INDIRECT_BUFFER, sizes.id());
  glDispatchComputeIndirect(GLintptr(offset));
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
