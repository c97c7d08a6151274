#include "gl/gl_backend.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include <epoxy/gl.h>
#include <tbb/parallel_for.h>

#include "gl/program.h"
#include "splat/splat.h"

namespace px {
namespace {

// Buffer bindings, as the shaders declare them.
enum Binding : GLuint {
  kPoints = 0,  // 0..7: u0 v0 du dv rx ry q colour
  kSegments = 8,
  kSlopes = 9,
  kKeys = 10,   // 64-bit keys, or the 32-bit path's depth
  kColor = 11,  // the 32-bit path's colour
  kViews = 12,
  kIds = 13,
  kEia = 14,
};

// A shader storage buffer that only grows; its contents are lost when it does.
struct Buffer {
  GLuint id = 0;
  std::size_t capacity = 0;
  Buffer() = default;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  ~Buffer() {
    if (id) glDeleteBuffers(1, &id);
  }
  // Returns true when the storage was made anew.
  bool reserve(std::size_t bytes) {
    bytes = std::max<std::size_t>(bytes, 16);
    if (id && bytes <= capacity) return false;
    if (id) glDeleteBuffers(1, &id);
    glCreateBuffers(1, &id);
    glNamedBufferData(id, GLsizeiptr(bytes), nullptr, GL_DYNAMIC_DRAW);
    capacity = bytes;
    return true;
  }
  template <typename T>
  void upload(const std::vector<T>& v, std::size_t offset_elems = 0) {
    if (!v.empty()) glNamedBufferSubData(id, GLintptr(offset_elems * sizeof(T)), GLsizeiptr(v.size() * sizeof(T)), v.data());
  }
  void bind(GLuint binding) const { glBindBufferBase(GL_SHADER_STORAGE_BUFFER, binding, id); }
};

GLuint groups(std::size_t n, std::size_t size) { return GLuint((n + size - 1) / size); }

// At most this many subsample bytes per batch of views (and no more than the driver's
// largest storage block): 256 MiB.
constexpr std::size_t kBatchBytes = std::size_t(256) << 20;
// Items (point, view) per splat dispatch stay below 2^31, counted in uint.
constexpr std::size_t kMaxItems = std::size_t(1) << 31;
// Views per batch: the resolve and interleave dispatch one workgroup layer per view, and
// every driver allows at least 65,535 workgroups along z.
constexpr std::size_t kMaxSlots = 65535;

class GlBackend final : public FrameBackend {
 public:
  explicit GlBackend(std::shared_ptr<GlContext> ctx) : ctx_(std::move(ctx)) {}

  Status init() {
    int64_ = ctx_->info().atomic_int64;
    const std::vector<std::string> k64 = {"GL_ARB_gpu_shader_int64", "GL_NV_shader_atomic_int64", "KEY64"};
    if (int64_) {
      PX_ASSIGN_OR_RETURN(splat_, compile_builtin("splat.comp", k64));
      PX_ASSIGN_OR_RETURN(resolve_, compile_builtin("resolve.comp", {"GL_ARB_gpu_shader_int64", "KEY64"}));
    } else {
      PX_ASSIGN_OR_RETURN(splat_, compile_builtin("splat.comp", {"DEPTH_PASS"}));
      PX_ASSIGN_OR_RETURN(splat_color_, compile_builtin("splat.comp", {"COLOR_PASS"}));
      PX_ASSIGN_OR_RETURN(resolve_, compile_builtin("resolve.comp"));
    }
    PX_ASSIGN_OR_RETURN(interleave_, compile_builtin("interleave.comp"));
    GLint64 block = 0;
    glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &block);
    max_block_ = std::size_t(std::max<GLint64>(block, 1 << 20));
    batch_bytes_ = std::min(kBatchBytes, max_block_);
    return ok_status();
  }

  // Whether frames of d at supersample S fit the storage blocks.
  Status fits(const Display& d, int S) const {
    const auto mib = [](std::size_t b) { return std::to_string((b + (1 << 20) - 1) >> 20) + " MiB"; };
    const std::size_t view = std::size_t(d.lenses_x()) * S * std::size_t(d.lenses_y()) * S * (int64_ ? 8 : 4);
    if (view > max_block_)
      return Status::error("GL backend: one view's supersampled target (" + std::to_string(d.lenses_x() * S) + " x " +
                           std::to_string(d.lenses_y() * S) + " subsamples, " + mib(view) +
                           ") exceeds the driver's largest storage block (" + mib(max_block_) + "); lower --supersample");
    const std::size_t eia = std::size_t(d.panel_px_x) * d.panel_px_y * 4;
    if (eia > max_block_)
      return Status::error("GL backend: the EIA (" + std::to_string(d.panel_px_x) + " x " + std::to_string(d.panel_px_y) + ", " +
                           mib(eia) + ") exceeds the driver's largest storage block (" + mib(max_block_) + ")");
    return ok_status();
  }

  const char* name() const override { return "gl"; }
  bool supports(Method m) const override { return m == Method::Mvr; }

  std::size_t render_mvr(const ViewPoints& points, const Display& d, const RenderSettings& s, std::span<const ViewId> views,
                         bool to_eia, const ColorSink* sink, StageTimer& stages, const Progress& progress) override {
    const int S = s.supersample;
    PX_ASSERT(points.supersample() == S);
    const int Lx = d.lenses_x(), Ly = d.lenses_y(), sw = Lx * S, sh = Ly * S;
    const std::size_t view_px = std::size_t(Lx) * Ly, sub_px = std::size_t(sw) * sh;

    // Each view's points (the level of detail's choice runs on the CPU, as for the CPU backend).
    std::size_t splatted = 0;
    stages.time("select", [&] {
      if (selections_.size() < views.size()) selections_.resize(views.size());
      tbb::parallel_for(std::size_t(0), views.size(), [&](std::size_t i) {
        points.select(d.slope_x(views[i].a), d.slope_y(views[i].b), selections_[i]);
      });
      for (std::size_t i = 0; i < views.size(); ++i) splatted += selections_[i].points();
    });

    // Every point set a view selected, uploaded once into the point buffers.
    stages.time("upload", [&] {
      sets_.clear();
      std::size_t total = 0;
      for (std::size_t i = 0; i < views.size(); ++i) {
        const SplatPoints* p = selections_[i].pts;
        if (!p || std::any_of(sets_.begin(), sets_.end(), [&](const auto& e) { return e.first == p; })) continue;
        sets_.emplace_back(p, total);
        total += p->size();
      }
      if (total * 4 > max_block_ || total > std::numeric_limits<std::uint32_t>::max())
        panic(__FILE__, __LINE__, "GL backend: the frame's points exceed the driver's largest storage block (not split yet)");
      for (auto& b : points_) b.reserve(total * 4);
      for (const auto& [p, base] : sets_) {
        const std::vector<float>* arrays[7] = {&p->u0, &p->v0, &p->du, &p->dv, &p->rx, &p->ry, &p->q};
        for (int k = 0; k < 7; ++k) points_[std::size_t(k)].upload(*arrays[k], base);
        points_[7].upload(p->color, base);
      }
    });

    stages.time("splat", [&] {
      const std::size_t per_view = sub_px * 8;  // 64-bit keys, or 32-bit depth + colour
      const std::size_t slots = std::min({std::max<std::size_t>(1, batch_bytes_ / per_view), views.size(), kMaxSlots});
      keys_.reserve(slots * sub_px * (int64_ ? 8 : 4));
      if (!int64_) color_.reserve(slots * sub_px * 4);
      views_.reserve(slots * view_px * 4);
      if (to_eia) prepare_eia(d, s.background);
      if (sink) readback_.resize(slots * view_px);
      for (std::size_t first = 0; first < views.size();) {
        // A batch: up to `slots` views, fewer when their items would reach kMaxItems.
        segments_.clear();
        slopes_.clear();
        ids_.clear();
        std::size_t items = 0, last = first;
        while (last < views.size() && last - first < slots) {
          const ViewSelection& sel = selections_[last];
          const std::size_t n = sel.points();
          if (items + n >= kMaxItems && last > first) break;
          const std::uint32_t slot = std::uint32_t(last - first);
          if (sel.pts) {
            const std::size_t base = base_of(sel.pts);
            for (const auto& [b, e] : sel.ranges)
              if (e > b) {
                segments_.push_back({slot, std::uint32_t(base + b), std::uint32_t(e - b), std::uint32_t(items)});
                items += e - b;
              }
          }
          slopes_.push_back({float(d.slope_x(views[last].a)), float(d.slope_y(views[last].b))});
          ids_.push_back({views[last].a, views[last].b});
          ++last;
        }
        splat_batch(s, sw, sh, Lx, Ly, last - first, items);
        if (to_eia) interleave_batch(d, last - first);
        if (sink) {
          glGetNamedBufferSubData(views_.id, 0, GLsizeiptr((last - first) * view_px * 4), readback_.data());
          for (std::size_t i = first; i < last; ++i)
            (*sink)(views[i], std::span<const Rgba8>(readback_.data() + (i - first) * view_px, view_px));
        }
        first = last;
        if (progress) {
          glFinish();  // a batch is done when the GPU has done it
          progress(last, views.size());
        }
      }
      glFinish();  // the frame's time is the GPU's work, not its submission
    });
    return splatted;
  }

  void read_eia(Image<Rgba8>& eia) override {
    PX_ASSERT(eia.data.size() * 4 <= eia_.capacity);
    glGetNamedBufferSubData(eia_.id, 0, GLsizeiptr(eia.data.size() * 4), eia.data.data());
  }

  // The interleave alone (gl_interleave): every view uploaded in batches and interleaved.
  Image<Rgba8> interleave_all(const Display& d, const ViewSet& v, Rgba8 background) {
    PX_ASSERT(v.nx == d.views_x() && v.ny == d.views_y() && v.view_w == d.lenses_x() && v.view_h == d.lenses_y());
    prepare_eia(d, background);
    const std::size_t view_px = v.view_pixels(), count = std::size_t(v.nx) * v.ny;
    const std::size_t slots = std::min({count, std::max<std::size_t>(1, batch_bytes_ / (view_px * 4)), kMaxSlots});
    views_.reserve(slots * view_px * 4);
    for (std::size_t first = 0; first < count; first += slots) {
      const std::size_t n = std::min(slots, count - first);
      glNamedBufferSubData(views_.id, 0, GLsizeiptr(n * view_px * 4), v.color.data() + first * view_px);
      ids_.clear();
      for (std::size_t i = first; i < first + n; ++i) {
        const ViewId id = ViewId::at(i, v.nx);
        ids_.push_back({id.a, id.b});
      }
      interleave_batch(d, n);
    }
    Image<Rgba8> eia(d.panel_px_x, d.panel_px_y);
    read_eia(eia);
    return eia;
  }

 private:
  std::size_t base_of(const SplatPoints* p) const {
    for (const auto& [q, base] : sets_)
      if (q == p) return base;
    PX_ASSERT(false);
    return 0;
  }

  void prepare_eia(const Display& d, Rgba8 background) {
    const std::size_t px = std::size_t(d.panel_px_x) * d.panel_px_y;
    // The margin under no whole lens is never written by a view: cleared when the buffer is
    // made or the background changes, not every frame.
    if (eia_.reserve(px * 4) || eia_background_ != background || eia_px_ != px) {
      glClearNamedBufferSubData(eia_.id, GL_R32UI, 0, GLsizeiptr(px * 4), GL_RED_INTEGER, GL_UNSIGNED_INT, &background);
      eia_background_ = background;
      eia_px_ = px;
    }
  }

  void splat_batch(const RenderSettings& s, int sw, int sh, int Lx, int Ly, std::size_t slots, std::size_t items) {
    const std::size_t sub = slots * std::size_t(sw) * sh;
    const std::uint32_t empty = depth_key(std::numeric_limits<float>::infinity());
    if (int64_) {
      const std::uint32_t pattern[2] = {s.background, empty};  // little-endian uint64: colour low, depth high
      glClearNamedBufferSubData(keys_.id, GL_RG32UI, 0, GLsizeiptr(sub * 8), GL_RG_INTEGER, GL_UNSIGNED_INT, pattern);
    } else {
      const std::uint32_t none = 0xffffffffu;
      glClearNamedBufferSubData(keys_.id, GL_R32UI, 0, GLsizeiptr(sub * 4), GL_RED_INTEGER, GL_UNSIGNED_INT, &empty);
      glClearNamedBufferSubData(color_.id, GL_R32UI, 0, GLsizeiptr(sub * 4), GL_RED_INTEGER, GL_UNSIGNED_INT, &none);
    }
    if (items > 0) {
      segments_buf_.reserve(segments_.size() * sizeof(segments_[0]));
      segments_buf_.upload(segments_);
      slopes_buf_.reserve(slopes_.size() * sizeof(slopes_[0]));
      slopes_buf_.upload(slopes_);
      for (GLuint k = 0; k < 8; ++k) points_[k].bind(kPoints + k);
      segments_buf_.bind(kSegments);
      slopes_buf_.bind(kSlopes);
      keys_.bind(kKeys);
      if (!int64_) color_.bind(kColor);
      const GLuint g = std::min<GLuint>(groups(items, 64), 65535);
      for (const GlProgram* p : {&splat_, &splat_color_}) {
        if (!p->id()) continue;
        glUseProgram(p->id());
        glProgramUniform1ui(p->id(), p->uniform("u_segments"), GLuint(segments_.size()));
        glProgramUniform1ui(p->id(), p->uniform("u_items"), GLuint(items));
        glProgramUniform2i(p->id(), p->uniform("u_size"), sw, sh);
        glDispatchCompute(g, 1, 1);
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
      }
    }
    keys_.bind(kKeys);
    if (!int64_) color_.bind(kColor);
    views_.bind(kViews);
    const GLuint r = resolve_.id();
    glUseProgram(r);
    glProgramUniform2i(r, resolve_.uniform("u_view"), Lx, Ly);
    glProgramUniform1i(r, resolve_.uniform("u_s"), s.supersample);
    if (!int64_) {
      glProgramUniform1ui(r, resolve_.uniform("u_empty"), empty);
      glProgramUniform1ui(r, resolve_.uniform("u_background"), s.background);
    }
    glDispatchCompute(groups(std::size_t(Lx), 8), groups(std::size_t(Ly), 8), GLuint(slots));
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
  }

  void interleave_batch(const Display& d, std::size_t slots) {
    ids_buf_.reserve(ids_.size() * sizeof(ids_[0]));
    ids_buf_.upload(ids_);
    views_.bind(kViews);
    ids_buf_.bind(kIds);
    eia_.bind(kEia);
    const GLuint p = interleave_.id();
    glUseProgram(p);
    glProgramUniform2i(p, interleave_.uniform("u_view"), d.lenses_x(), d.lenses_y());
    glProgramUniform2i(p, interleave_.uniform("u_lens"), d.lens_px_x, d.lens_px_y);
    glProgramUniform1i(p, interleave_.uniform("u_panel_w"), d.panel_px_x);
    glDispatchCompute(groups(std::size_t(d.lenses_x()), 8), groups(std::size_t(d.lenses_y()), 8), GLuint(slots));
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
  }

  std::shared_ptr<GlContext> ctx_;
  bool int64_ = false;
  std::size_t batch_bytes_ = kBatchBytes, max_block_ = kBatchBytes;
  GlProgram splat_, splat_color_, resolve_, interleave_;
  std::array<Buffer, 8> points_;
  Buffer segments_buf_, slopes_buf_, keys_, color_, views_, ids_buf_, eia_;
  Rgba8 eia_background_ = 0;
  std::size_t eia_px_ = 0;
  // Per frame, kept for their memory.
  std::vector<ViewSelection> selections_;
  std::vector<std::pair<const SplatPoints*, std::size_t>> sets_;  // each point set and its first index
  std::vector<std::array<std::uint32_t, 4>> segments_;
  std::vector<std::array<float, 2>> slopes_;
  std::vector<std::array<std::int32_t, 2>> ids_;
  std::vector<Rgba8> readback_;
};

}  // namespace

StatusOr<std::unique_ptr<FrameBackend>> make_gl_backend(std::shared_ptr<GlContext> ctx, const Display& d, int supersample) {
  auto b = std::make_unique<GlBackend>(std::move(ctx));
  PX_RETURN_IF_ERROR(b->init());
  PX_RETURN_IF_ERROR(b->fits(d, supersample));
  return std::unique_ptr<FrameBackend>(std::move(b));
}

StatusOr<Image<Rgba8>> gl_interleave(std::shared_ptr<GlContext> ctx, const Display& d, const ViewSet& views, Rgba8 background) {
  GlBackend b(std::move(ctx));
  PX_RETURN_IF_ERROR(b.init());
  PX_RETURN_IF_ERROR(b.fits(d, 1));
  return b.interleave_all(d, views, background);
}

}  // namespace px
