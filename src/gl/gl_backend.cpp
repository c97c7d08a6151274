// The GL backend's stages: what each frame runs on the GPU, in the order it runs (render_mvr,
// render_warped), over the plumbing of gl/resources.h (buffers, dispatches, the stage clock)
// and gl/program.h (programs and their uniforms). No GL call is made here directly.
#include "gl/gl_backend.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <initializer_list>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <tbb/parallel_for.h>

#include "gl/gl_prr.h"
#include "gl/gpu_lod.h"
#include "gl/gpu_motion.h"
#include "gl/program.h"
#include "gl/resources.h"
#include "holes/holes.h"
#include "lod/lod_view.h"
#include "render/prr_internal.h"
#include "render/warp_plan.h"
#include "splat/splat.h"

namespace px {
namespace {

// Buffer bindings, as the shaders declare them.
enum Binding : unsigned {
  kPoints = 0,  // 0..7: u0 v0 du dv rx ry q colour
  kSegments = 8,
  kSlopes = 9,
  kKeys = 10,   // 64-bit keys, or the 32-bit path's depth
  kColor = 11,  // the 32-bit path's colour
  kViews = 12,
  kIds = 13,
  kEia = 14,
  kPlan = 15,  // the warp plan's point-dependent values (PlanValues)
};

// Bytes as whole MiB, rounded up, for messages.
std::string mib(std::size_t b) { return std::to_string((b + (1 << 20) - 1) >> 20) + " MiB"; }

// At most this many subsample bytes per batch of views (and no more than the driver's
// largest storage block): 256 MiB.
constexpr std::size_t kBatchBytes = std::size_t(256) << 20;
// Items (point, view) per splat dispatch stay below 2^31, counted in uint.
constexpr std::size_t kMaxItems = std::size_t(1) << 31;
// Views per batch: the resolve and interleave dispatch one workgroup layer per view, and
// every driver allows at least 65,535 workgroups along z.
constexpr std::size_t kMaxSlots = 65535;

// A view's table for holes.comp and warp_resolve.comp: its slopes from each reference, its index,
// the order hole filling tries the references in, its column in the batch.
struct ViewInfo {
  float dsx[4], dsy[4];
  std::uint32_t index, order, column, pad;
};

// The warp plan's point-dependent values as the shaders read them (warp_plan.comp's Plan): the
// depth range, the background plane behind it, the guard band.
struct PlanValues {
  float q_min = 0, q_max = 0, q_background = 0, pad0 = 0;
  std::int32_t guard_x = 0, guard_y = 0, pad1 = 0, pad2 = 0;
  friend bool operator==(const PlanValues&, const PlanValues&) = default;
};

// A level's points: its last chunk range's end (a level built on the GPU has none on the host).
std::size_t points_of(const LodLevel& level) { return level.chunk_begin.empty() ? level.points.size() : level.chunk_begin.back(); }

class GlBackend final : public FrameBackend {
 public:
  GlBackend(std::shared_ptr<GlContext> ctx, std::shared_ptr<GlShareGroup> share) : ctx_(std::move(ctx)), share_(std::move(share)) {}

  Status init() {
    int64_ = ctx_->info().atomic_int64;
    const std::vector<std::string> k64 = {"GL_ARB_gpu_shader_int64", "GL_NV_shader_atomic_int64", "KEY64"};
    if (int64_) {
      PX_ASSIGN_OR_RETURN(splat_, compile_builtin("splat.comp", k64));
      PX_ASSIGN_OR_RETURN(resolve_, compile_builtin("resolve.comp", {"GL_ARB_gpu_shader_int64", "KEY64"}));
      PX_ASSIGN_OR_RETURN(resolve32_, compile_builtin("resolve.comp"));  // (PRR's 32-bit keys)
    } else {
      PX_ASSIGN_OR_RETURN(splat_, compile_builtin("splat.comp", {"DEPTH_PASS"}));
      PX_ASSIGN_OR_RETURN(splat_color_, compile_builtin("splat.comp", {"COLOR_PASS"}));
      PX_ASSIGN_OR_RETURN(resolve_, compile_builtin("resolve.comp"));
    }
    PX_ASSIGN_OR_RETURN(interleave_, compile_builtin("interleave.comp"));
    if (int64_) {
      PX_ASSIGN_OR_RETURN(reference_, compile_builtin("reference.comp", {"GL_ARB_gpu_shader_int64", "KEY64"}));
    } else {
      PX_ASSIGN_OR_RETURN(reference_, compile_builtin("reference.comp"));
    }
    PX_ASSIGN_OR_RETURN(warp_, compile_builtin("warp.comp"));
    PX_ASSIGN_OR_RETURN(holes_, compile_builtin("holes.comp"));
    PX_ASSIGN_OR_RETURN(no_holes_, compile_builtin("holes.comp", {"NO_HOLES"}));
    PX_ASSIGN_OR_RETURN(warp_resolve_, compile_builtin("warp_resolve.comp"));
    PX_ASSIGN_OR_RETURN(area_downsample_, compile_builtin("area_downsample.comp"));
    PX_ASSIGN_OR_RETURN(area_split_, compile_builtin("area_split.comp"));
    PX_ASSIGN_OR_RETURN(area_warp_, compile_builtin("area_warp.comp"));
    PX_ASSIGN_OR_RETURN(area_resolve_, compile_builtin("area_resolve.comp"));
    PX_ASSIGN_OR_RETURN(prepare_, compile_builtin("prepare.comp"));
    PX_ASSIGN_OR_RETURN(warp_plan_, compile_builtin("warp_plan.comp"));
    const char* each = std::getenv("PARALLAX_GL_UPLOAD_EACH_FRAME");
    resident_ok_ = !(each && std::string(each) == "1");
    const char* gpu_lod = std::getenv("PARALLAX_GL_GPU_LOD");
    if (resident_ok_ && gpu_lod && std::string(gpu_lod) == "1") {
      PX_ASSIGN_OR_RETURN(gpu_lod_, GpuLodBuilder::make());
      const char* motion = std::getenv("PARALLAX_GL_GPU_MOTION");
      if (!(motion && std::string(motion) == "0")) {
        PX_ASSIGN_OR_RETURN(gpu_motion_, GpuSceneMotion::make());
      }
      const char* select = std::getenv("PARALLAX_GL_GPU_SELECT");
      if (select && std::string(select) == "1") PX_RETURN_IF_ERROR(init_gpu_select());
    }
    max_block_ = std::size_t(std::max<std::int64_t>(max_storage_block(), 1 << 20));
    batch_bytes_ = std::min(kBatchBytes, max_block_);
    PX_RETURN_IF_ERROR(prr_.init());
    prr_.set_max_block(max_block_);
    return ok_status();
  }

  // Whether frames of d at supersample S by method m fit the storage blocks.
  Status fits(const Display& d, int S, Method m) const {
    if (warps(m)) {
      // The four references in one array (with the largest guard band, a quarter of the view
      // each side: reference_margin), and every view's depth kept for the next frame.
      const int rw = (d.lenses_x() + 2 * (d.lenses_x() / 4)) * S, rh = (d.lenses_y() + 2 * (d.lenses_y() / 4)) * S;
      const std::size_t refs = 4 * std::size_t(rw) * std::size_t(rh) * 4;
      const std::size_t depths = std::size_t(d.view_count()) * std::size_t(d.lenses_x()) * d.lenses_y() * 4;
      if (refs > max_block_)
        return Status::error("GL backend: the four references (up to " + std::to_string(rw) + " x " + std::to_string(rh) +
                             " subsamples each with their guard band, " + mib(refs) +
                             ") exceed the driver's largest storage block (" + mib(max_block_) + "); lower the supersampling");
      if (depths > max_block_)
        return Status::error("GL backend: every view's depth for hole filling (" + std::to_string(d.view_count()) + " views of " +
                             std::to_string(d.lenses_x()) + " x " + std::to_string(d.lenses_y()) + ", " + mib(depths) +
                             ") exceeds the driver's largest storage block (" + mib(max_block_) + ")");
    }
    const std::size_t view = std::size_t(d.lenses_x()) * S * std::size_t(d.lenses_y()) * S * (int64_ ? 8 : 4);
    if (view > max_block_)
      return Status::error("GL backend: one view's supersampled target (" + std::to_string(d.lenses_x() * S) + " x " +
                           std::to_string(d.lenses_y() * S) + " subsamples, " + mib(view) +
                           ") exceeds the driver's largest storage block (" + mib(max_block_) + "); lower the supersampling");
    const std::size_t eia = std::size_t(d.panel_px_x) * d.panel_px_y * 4;
    if (eia > max_block_)
      return Status::error("GL backend: the EIA (" + std::to_string(d.panel_px_x) + " x " + std::to_string(d.panel_px_y) + ", " +
                           mib(eia) + ") exceeds the driver's largest storage block (" + mib(max_block_) + ")");
    return ok_status();
  }

  const char* name() const override { return "gl"; }
  std::uint64_t uploaded_point_bytes() const { return uploaded_bytes_ + (gpu_lod_ ? gpu_lod_->uploaded_bytes() : 0); }
  GlReadBacks read_backs() const { return {read_calls_.load(), read_bytes_.load()}; }

  GlGpuSelection gpu_selection() const {
    GlGpuSelection r;
    if (!frame_gpu_select_) return r;
    const std::size_t n = cameras_.size();
    std::vector<std::array<std::uint32_t, 8>> choices(n);
    choices_buf_.read(choices.data(), n * 32);
    std::uint32_t counts[5];
    counts_buf_.read(counts, sizeof counts);
    std::vector<std::array<std::uint32_t, 4>> segments(counts[0]);
    if (counts[0] > 0) segments_buf_.read(segments.data(), segments.size() * 16);
    for (std::size_t i = 0; i < n; ++i) r.cameras.push_back({int(choices[i][0]), choices[i][1], {}, cameras_[i][0], cameras_[i][1]});
    r.margin = gpu_select_margin_;
    r.batch_first = batch_first_;
    r.batch_size = batch_size_;
    for (const auto& seg : segments) {
      GlGpuSelection::Camera& c = r.cameras.at(batch_first_ + seg[0]);
      const std::size_t b = seg[1] - resident_.base.at(std::size_t(c.level));
      c.ranges.emplace_back(b, b + seg[2]);
    }
    return r;
  }
  bool supports(const RenderSettings&) const override { return true; }  // (every method, either quality)

  // Per-frame levels on the GPU (gpu_lod.h) with PARALLAX_GL_GPU_LOD=1, where it builds them
  // (else null: the host's builder); upload_lod then copies the levels the views chose on the GPU.
  const Lod* build_lod_on_device(const PointCloud& cloud, const LodBuildOptions& options) override {
    if (!gpu_lod_ || !gpu_lod_->build(cloud, options).ok()) return nullptr;  // (what it cannot build: the host's)
    return &gpu_lod_->shape();
  }

  // The default scene moved on the GPU (gpu_motion.h) into the GPU builder's input, its levels
  // built from there, with PARALLAX_GL_GPU_LOD=1 (and not PARALLAX_GL_GPU_MOTION=0).
  bool moves_scene_on_device() const override { return gpu_motion_ != nullptr; }
  const Lod* build_moved_lod_on_device(const SceneMotion& motion, const PointCloud& placed, const LodBuildOptions& options,
                                       const FinestCellRule& finest) override {
    if (!gpu_motion_ || !gpu_motion_->move(motion, placed, *gpu_lod_).ok()) return nullptr;
    if (!gpu_lod_->build_from_input(placed, options, &finest).ok()) return nullptr;
    return &gpu_lod_->shape();
  }
  std::uint64_t motion_bytes() const { return gpu_motion_ ? gpu_motion_->uploaded_bytes() : 0; }

  SplatCount render_mvr(const FrameJob& job) override {
    last_prr_ = false;
    const ViewPoints& points = job.points;
    const Display& d = job.d;
    const RenderSettings& s = job.settings;
    const std::span<const ViewId> views = job.views;
    const bool to_eia = job.to_eia;
    const ColorSink* const sink = job.sink;
    StageTimer& stages = job.stages;
    const Progress& progress = job.progress;
    const int S = s.supersample;
    PX_ASSERT(points.supersample() == S);
    const int Lx = d.lenses_x(), Ly = d.lenses_y(), sw = Lx * S, sh = Ly * S;
    const std::size_t view_px = std::size_t(Lx) * Ly, sub_px = std::size_t(sw) * sh;

    cameras_.clear();
    for (const ViewId v : views) cameras_.push_back({d.slope_x(v.a), d.slope_y(v.b)});
    const SplatCount splatted = select_and_upload(job, {}, stages);

    {
      clock_.start();
      prepare_levels(job);
      const std::size_t per_view = sub_px * 8;  // 64-bit keys, or 32-bit depth + colour
      const std::size_t slots = std::min({std::max<std::size_t>(1, batch_bytes_ / per_view), views.size(), kMaxSlots,
                                          frame_gpu_select_ ? gpu_select_slots() : kMaxSlots});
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
        stages.time("tables", [&] {
          while (last < views.size() && last - first < slots) {
            if (frame_gpu_select_) {  // (slots keeps the items below kMaxItems)
              slopes_.push_back({float(cameras_[last][0]), float(cameras_[last][1])});
            } else {
              if (items + selections_[last].points() >= kMaxItems && last > first) break;
              add_segments(last, std::uint32_t(last - first), items);
            }
            ids_.push_back({views[last].a, views[last].b});
            ++last;
          }
        });
        if (frame_gpu_select_) splat_batch_selected_on_gpu(s, sw, sh, {}, first, last - first);
        else splat_batch(s, sw, sh, {}, last - first, items);
        resolve_batch(s, Lx, Ly, last - first);
        if (to_eia) interleave_batch(d, last - first);
        if (sink) {
          read_back(views_, readback_.data(), (last - first) * view_px * 4);
          for (std::size_t i = first; i < last; ++i)
            (*sink)(views[i], std::span<const Rgba8>(readback_.data() + (i - first) * view_px, view_px));
        }
        first = last;
        if (progress) {
          gpu_finish();  // a batch is done when the GPU has done it
          progress(last, views.size());
        }
      }
      clock_.mark("splat");
      gpu_finish();  // the frame's time is the GPU's work, not its submission
      clock_.finish(stages);
    }
    return splatted;
  }

  // PRR (gl/gl_prr.h): the table on the host, the CPU's (its grid decides how far beyond the
  // frame the points are selected); the selection uploaded as MVR's is, for one camera at slope
  // 0; the voxels binned and, a batch of views at a time, retraced into 32-bit keys, which
  // MVR's 32-bit resolve box-filters (a key's colour in its low 24 bits, kEmpty the
  // background) and its interleave writes into the EIA. Reads nothing back: the voxel list is
  // sized from an upper bound the host knows, the dispatches from the count on the GPU, and the
  // report's counts stay there until read_prr_counts (GlPrr::stats).
  std::optional<std::size_t> render_prr(const FrameJob& job, const PrrOptions& options, PrrWorkspace& workspace) override {
    last_prr_ = true;
    const ViewPoints& points = job.points;
    const Display& d = job.d;
    const RenderSettings& s = job.settings;
    const std::span<const ViewId> views = job.views;
    const ColorSink* const sink = job.sink;
    StageTimer& stages = job.stages;
    PX_ASSERT(points.supersample() == s.supersample);
    const PrrTable t = prr_table(workspace, points, d, s.supersample, options.voxel_px, stages);
    const int Lx = d.lenses_x(), Ly = d.lenses_y();
    const std::size_t view_px = std::size_t(Lx) * Ly, sub_px = std::size_t(t.fine->lenses_x()) * t.fine->lenses_y();
    cameras_.assign(1, {0.0, 0.0});
    select_and_upload(job, t.margin, stages);
    clock_.start();
    prepare_levels(job);
    segments_.clear();
    slopes_.clear();
    std::size_t items = 0;
    if (frame_gpu_select_) {  // (the camera's segments and counts on the GPU, the bin sized from them)
      segments_on_gpu(0, 1);
      bind_selected_points();
      segments_buf_.bind(kSegments);
      prr_.bin_counted(t, options.color, double(points.supersample()), counts_buf_);
    } else {
      add_segments(0, 0, items);
      if (items > 0) {
        segments_buf_.reserve(segments_.size() * sizeof(segments_[0]));
        segments_buf_.upload(segments_);
        for (unsigned k = 0; k < 8; ++k) points_[k].bind(kPoints + k);
        segments_buf_.bind(kSegments);
      }
      prr_.bin(t, options.color, double(points.supersample()), segments_.size(), items);
    }
    clock_.mark("prr_bin");
    // The voxels occupied are at most the grid's cells (each listed once). Not the points
    // binned: a point as large as a voxel or larger lights every voxel of its slab whose centre
    // its ellipse holds. The list sized from that bound, its dispatches on the GPU
    // (GlPrr::list_voxels); only where the bound's list would not fit the driver's largest
    // block is the count read back (8 bytes) to size it.
    const PrrGrid& g = *t.grid;
    std::size_t bound = std::size_t(g.nk) * std::size_t(g.nu) * std::size_t(g.nv);
    if (!frame_gpu_select_ && items == 0) bound = 0;  // (nothing binned)
    if (!prr_.fits(bound)) {
      std::uint32_t counts[2] = {0, 0};  // points binned, voxels occupied
      read_back(prr_.counts(), counts, sizeof(counts));
      bound = counts[1];
    }
    const std::size_t slots = std::min({std::max<std::size_t>(1, batch_bytes_ / (sub_px * 4)), views.size(), kMaxSlots});
    const std::size_t last = views.empty() ? 0 : views.size() - (views.size() - 1) / slots * slots;
    prr_.list_voxels(t, options.color, bound, slots, last);
    keys_.reserve(slots * sub_px * 4);
    views_.reserve(slots * view_px * 4);
    if (job.to_eia) prepare_eia(d, s.background);
    if (sink) readback_.resize(slots * view_px);
    const GlProgram& resolve = int64_ ? resolve32_ : resolve_;
    for (std::size_t first = 0; first < views.size();) {
      const std::size_t n = std::min(slots, views.size() - first);
      ids_.clear();
      for (std::size_t i = first; i < first + n; ++i) ids_.push_back({views[i].a, views[i].b});
      ids_buf_.reserve(ids_.size() * sizeof(ids_[0]));
      ids_buf_.upload(ids_);
      ids_buf_.bind(kIds);
      keys_.fill(prr_isa::kEmpty, n * sub_px * 4);
      prr_.retrace(t, keys_, n);
      clock_.mark("prr_retrace");
      keys_.bind(kKeys);  // (the keys as resolve.comp's depth, kEmpty the empty one, and as its colour)
      keys_.bind(kColor);
      views_.bind(kViews);
      resolve.use();
      resolve.set("u_view", Lx, Ly);
      resolve.set("u_s", t.S);
      resolve.set("u_empty", prr_isa::kEmpty);
      resolve.set("u_background", s.background);
      dispatch(groups(std::size_t(Lx), 8), groups(std::size_t(Ly), 8), unsigned(n), Visible::ToCopies);
      if (job.to_eia) interleave_batch(d, n);
      if (sink) {
        read_back(views_, readback_.data(), n * view_px * 4);
        for (std::size_t i = first; i < first + n; ++i)
          (*sink)(views[i], std::span<const Rgba8>(readback_.data() + (i - first) * view_px, view_px));
      }
      clock_.mark("resolve");
      first += n;
      if (job.progress) {
        gpu_finish();  // a batch is done when the GPU has done it
        job.progress(first, views.size());
      }
    }
    prr_.clear(options.color);
    clock_.mark("prr_bin");
    gpu_finish();  // the frame's time is the GPU's work, not its submission
    clock_.finish(stages);
    return std::nullopt;
  }

  PrrStats read_prr_counts() override {
    std::uint32_t counts[2] = {0, 0};  // points binned, voxels occupied
    read_back(prr_.stats(), counts, sizeof(counts));
    return {.points = counts[0], .voxels = counts[1]};
  }

  WarpStats render_warped(const FrameJob& job) override {
    last_prr_ = false;
    PX_ASSERT(job.plan && warps(job.settings.method));
    // Everything the frame is warped with comes from the plan (warp_plan.h), as the CPU's does.
    const WarpPlan& plan = *job.plan;
    const ViewPoints& points = job.points;
    const Display& d = job.d;
    const RenderSettings& s = job.settings;
    const std::span<const ViewId> views = job.views;
    const bool to_eia = job.to_eia;
    const ColorSink* const sink = job.sink;
    StageTimer& stages = job.stages;
    const Progress& progress = job.progress;
    const bool area = plan.area, single = plan.single, paper = plan.paper;
    const int R = plan.R, S = plan.S;
    PX_ASSERT(points.supersample() == R);
    const int Lx = d.lenses_x(), Ly = d.lenses_y();
    PX_ASSERT(!job.keep || views.size() == std::size_t(d.view_count()));
    const WarpGeometry& g = plan.g;
    const int W = g.W, H = g.H;
    // The references' guard band (dibr's one reference at the centre has none), subsamples:
    // each is RW x RH, its view's frame at (margin.x, margin.y). What is splatted, at R x:
    // SW x SH with the margin splat_margin (high: the references; fast: their fine versions,
    // downsampled to RW x RH); the horizontal pass's rows are FW wide (high: W).
    const Margin mv = plan.guard, margin = plan.margin, splat_margin = plan.splat_margin;
    const int RW = plan.ref_w, RH = plan.ref_h, SW = plan.splat_w, SH = plan.splat_h, FW = plan.row_w;
    const std::size_t sub = std::size_t(W) * H, view_px = std::size_t(Lx) * Ly;
    const std::size_t ref_sub = std::size_t(RW) * RH, splat_sub = std::size_t(SW) * SH;  // a reference, splatted
    const std::size_t mid_sub = std::size_t(FW) * SH;   // an intermediate
    const std::size_t layer_sub = std::size_t(Lx) * SH;  // the area warp's: one layer of an intermediate
    const float join_fine = plan.join_fine;              // the area warp's: at the fine references' footprint
    const std::size_t n_refs = plan.n_refs;
    const int next = 1 - prev_;  // this frame's references and depths; prev_: the previous frame's
    const bool has_prev = job.use_previous && have_prev_;

    // The references: the corner views (dibr: the grid's centre), splatted like MVR's views.
    cameras_.clear();
    ref_slopes_.resize(n_refs);
    for (std::size_t i = 0; i < n_refs; ++i) {
      cameras_.push_back({plan.refs[i].sx, plan.refs[i].sy});
      ref_slopes_[i].sx = plan.refs[i].sx;
      ref_slopes_[i].sy = plan.refs[i].sy;
    }
    WarpStats st;
    const SplatCount splatted = select_and_upload(job, splat_margin, stages);
    st.points_splatted = splatted.points;
    st.splatted_on_device = splatted.on_device;
    // (growing loses a buffer's contents: the previous frame's keep theirs, as they are not
    // this frame's)
    for (GlBuffer* b : {&ref_q_[next], &ref_c_[next]}) b->reserve(n_refs * ref_sub * 4);
    // (the previous frame's are bound for hole filling, read only when there is one)
    for (GlBuffer* b : {&ref_q_[prev_], &ref_c_[prev_]}) b->reserve(1);
    ref_dims_[next] = {RW, RH, margin.x, margin.y};
    if (area)
      for (GlBuffer* b : {&fine_q_, &fine_c_}) b->reserve(n_refs * splat_sub * 4);
    GlBuffer& splat_q = area ? fine_q_ : ref_q_[next];
    GlBuffer& splat_c = area ? fine_c_ : ref_c_[next];
    for (GlBuffer& b : depth_) b.reserve(std::size_t(d.view_count()) * view_px * 4);
    clock_.start();
    prepare_levels(job);
    plan_values(job, plan);  // (a dispatch, on the GPU's clock as part of "references"; or 32 bytes written)
    {
      segments_.clear();
      slopes_.clear();
      std::size_t items = 0;
      if (frame_gpu_select_) {
        for (std::size_t i = 0; i < n_refs; ++i) slopes_.push_back({float(cameras_[i][0]), float(cameras_[i][1])});
      } else {
        for (std::size_t i = 0; i < n_refs; ++i) add_segments(i, std::uint32_t(i), items);
      }
      keys_.reserve(n_refs * splat_sub * (int64_ ? 8 : 4));
      if (!int64_) color_.reserve(n_refs * splat_sub * 4);
      if (frame_gpu_select_) splat_batch_selected_on_gpu(s, SW, SH, splat_margin, 0, n_refs);
      else splat_batch(s, SW, SH, splat_margin, n_refs, items);
      keys_.bind(kKeys);
      if (!int64_) color_.bind(kColor);
      splat_q.bind(0);
      splat_c.bind(1);
      plan_buf_.bind(kPlan);
      reference_.use();
      reference_.set("u_count", unsigned(n_refs * splat_sub));
      if (!int64_) {
        reference_.set("u_empty", depth_key(std::numeric_limits<float>::infinity()));
        reference_.set("u_background", s.background);
      }
      dispatch(groups(n_refs * splat_sub, 64), 1, 1);
      if (area) downsample_references(RW, RH, R, n_refs, next);
      clock_.mark("references");
    }

    // Columns of views, ascending, each with its rows (ViewColumns: as the CPU's stages walk them).
    columns_.assign(views, d.views_x());
    const auto& columns = columns_.columns;
    const std::size_t used = columns.size();

    // A batch: as many views' targets (and filled copies) as fit the block, and as many
    // columns' horizontal pairs.
    const std::size_t per_px = area ? sizeof(AreaPixelScratch) : 4;  // (the area warp's largest per-pixel buffer)
    const std::size_t slots = std::min({std::max<std::size_t>(1, batch_bytes_ / (sub * per_px)), views.size(), kMaxSlots});
    const std::size_t column_fit =
        std::min({std::max<std::size_t>(1, batch_bytes_ / (2 * mid_sub * 4)), kMaxSlots / 2, std::max<std::size_t>(1, used)});
    for (GlBuffer* b : {&t_q_, &t_c_, &f_q_, &f_c_}) b->reserve(slots * sub * 4);
    for (GlBuffer* b : {&h_q_, &h_c_, &h_tq_, &h_tc_}) b->reserve(column_fit * 2 * mid_sub * 4);
    if (area) {
      for (GlBuffer* b : {&layer_q_, &layer_c_}) b->reserve(column_fit * 4 * layer_sub * 4);
      area_q_.reserve(slots * sub * 4);
      area_c_.reserve(slots * sub * 16);
      area_scratch_.reserve(slots * sub * sizeof(AreaPixelScratch));
    }
    // The intermediates' spacing (the area warp's: two layers a reference pair).
    const std::size_t pair_stride = area ? 2 * layer_sub : mid_sub;
    views_.reserve(slots * view_px * 4);
    stats_buf_.reserve(5 * 4);
    stats_buf_.fill(0, 5 * 4);
    if (to_eia) prepare_eia(d, s.background);
    if (sink) readback_.resize(slots * view_px);
    // Both passes' jobs and every view's info and id, the whole frame's in one buffer each,
    // left on the GPU while the plan's and the display's values they come from stay.
    stages.time("tables", [&] { make_tables(d, plan, views, {slots, column_fit}); });

    const std::size_t per_column = single ? 1 : 2;  // horizontal jobs: a reference pair each
    std::size_t done = 0;
    for (std::size_t c0 = 0; c0 < used; c0 += column_fit) {
      const std::size_t c1 = std::min(used, c0 + column_fit);
      // Horizontal pass: each column's top pair (and bottom pair) of references to the column.
      // Every reference row, the margin's too (the vertical pass brings them onto the view),
      // each to the view's width; written transposed: W columns of RH. The area warp's: FW
      // wide rows, then split into two layers of view pixels, transposed.
      const std::size_t h_first = c0 * per_column, h_jobs = (c1 - c0) * per_column;
      if (area) {
        run_warp(splat_q, splat_c, h_q_, h_c_, h_tq_, h_tc_, h_jobs_buf_, h_first, h_jobs, splat_sub, mid_sub, SH, SW, FW,
                 splat_margin.x, unsigned(FW), 1, join_fine, false);
        split_layers_batch(c1 - c0, single, SH, Lx, R, g.join, mid_sub);
      } else {
        run_warp(ref_q_[next], ref_c_[next], h_q_, h_c_, h_tq_, h_tc_, h_jobs_buf_, h_first, h_jobs, ref_sub, mid_sub, RH, RW, W,
                 margin.x, 1, unsigned(RH), g.join, paper);
      }
      clock_.mark("warp_horizontal");

      batch_views_.clear();
      for (std::size_t c = c0; c < c1; ++c)
        for (const int b : columns[c].second) batch_views_.push_back({columns[c].first, b});
      for (std::size_t first = 0; first < batch_views_.size(); first += slots) {
        const std::size_t n = std::min(slots, batch_views_.size() - first);
        // Vertical pass: each view from its column's top and bottom intermediate (the frame's
        // views `done` on in the tables).
        // (the filled targets are the merge's scratch until hole filling writes them)
        if (area) area_warp_batch(s, g, Lx, Ly, SH, layer_sub, R, float(mv.y), join_fine, done, n, pair_stride, sub);
        else
          run_warp(h_q_, h_c_, t_q_, t_c_, f_q_, f_c_, v_jobs_buf_, done, n, pair_stride, sub, W, RH, H, margin.y, unsigned(H), 1,
                   g.join, paper);
        clock_.mark("warp_vertical");

        fill_batch(s, g, S, Lx, Ly, n_refs, done, n, has_prev, next);
        clock_.mark("fill_holes");

        resolve_warped_batch(area, S, Lx, Ly, done, n, next);
        if (to_eia) interleave_views(d, view_ids_buf_, done, n);
        if (sink) {
          read_back(views_, readback_.data(), n * view_px * 4);
          for (std::size_t i = 0; i < n; ++i)
            (*sink)(batch_views_[first + i], std::span<const Rgba8>(readback_.data() + i * view_px, view_px));
        }
        clock_.mark("resolve");
        done += n;
        if (progress) {
          gpu_finish();  // a batch is done when the GPU has done it
          progress(done, views.size());
        }
      }
    }
    gpu_finish();  // the frame's time is the GPU's work, not its submission
    clock_.finish(stages);
    st.holes_on_device = true;  // (read back when asked for: read_hole_counts)
    if (job.keep) {
      prev_ = next;
      have_prev_ = true;
    }
    return st;
  }

 private:
  // View v's slopes from each reference and the order hole filling tries them in
  // (nearest_references), as holes.comp reads them (its column set by the caller): made for
  // every view of the grid when the references' slopes are new, then looked up (they depend on
  // the display alone, not on the frame).
  ViewInfo view_info_of(const Display& d, ViewId v, std::size_t n_refs) {
    if (info_cameras_ != cameras_ || view_info_all_.size() != std::size_t(d.view_count())) {
      info_cameras_ = cameras_;
      view_info_all_.assign(std::size_t(d.view_count()), ViewInfo{});
      for (int b = 0; b < d.views_y(); ++b)
        for (int a = 0; a < d.views_x(); ++a) {
          const double sx = d.slope_x(a), sy = d.slope_y(b);
          ViewInfo& info = view_info_all_[ViewId{a, b}.index(d.views_x())];
          for (std::size_t r = 0; r < n_refs; ++r) {
            info.dsx[r] = float(sx - cameras_[r][0]);
            info.dsy[r] = float(sy - cameras_[r][1]);
          }
          std::array<int, 4> order;
          const std::size_t k = nearest_references(ref_slopes_, sx, sy, order);
          for (std::size_t r = 0; r < k; ++r) info.order |= std::uint32_t(order[r]) << (2 * r);
          info.index = std::uint32_t(ViewId{a, b}.index(d.views_x()));
        }
    }
    return view_info_all_[v.index(d.views_x())];
  }

  // The frame's tables (make_tables) are made anew when any of these differs from the last
  // frame's: the views, the display's slopes, the plan's references and slopes, and the
  // batches (views a batch, columns a horizontal pass). A job names its sources and target by
  // index, the samples between them uniforms of the dispatch: the guard band, which sizes the
  // references and intermediates, changes none of it.
  struct TableSizes {
    std::size_t slots, column_fit;
    friend bool operator==(const TableSizes&, const TableSizes&) = default;
  };
  struct TablesKey {
    std::vector<ViewId> views;
    std::vector<double> slopes;     // every column's, then every row's
    std::array<double, 10> refs{};  // the references' slopes, the top and bottom pairs'
    float kx_rows = 0, ky = 0;
    std::size_t n_refs = 0, views_x = 0;
    bool single = false;
    TableSizes sizes{};
    friend bool operator==(const TablesKey&, const TablesKey&) = default;
  };

  // Both passes' jobs and every view's info (holes.comp, the resolves) and id (interleave.comp)
  // for the whole frame, in the order render_warped walks them: a column batch's horizontal
  // jobs from its first column's (a job a reference pair), then each batch of views' vertical
  // jobs, info and id from the frame's views before it. Made and uploaded (table_bytes_) only
  // when their key is new: a steady frame of an unchanged display and settings uploads none.
  void make_tables(const Display& d, const WarpPlan& plan, std::span<const ViewId> views, const TableSizes& z) {
    TablesKey& key = key_now_;
    key.views.assign(views.begin(), views.end());
    key.slopes.clear();
    for (int a = 0; a < d.views_x(); ++a) key.slopes.push_back(d.slope_x(a));
    for (int b = 0; b < d.views_y(); ++b) key.slopes.push_back(d.slope_y(b));
    for (std::size_t r = 0; r < 4; ++r) {
      key.refs[2 * r] = plan.refs[r].sx;
      key.refs[2 * r + 1] = plan.refs[r].sy;
    }
    key.refs[8] = plan.sy_top;
    key.refs[9] = plan.sy_bottom;
    key.kx_rows = plan.kx_rows;
    key.ky = plan.g.ky;
    key.n_refs = plan.n_refs;
    key.views_x = std::size_t(d.views_x());
    key.single = plan.single;
    key.sizes = z;
    if (tables_made_ && key == tables_key_) return;
    std::swap(tables_key_, key_now_);  // (both keep their memory)
    tables_made_ = true;

    const bool single = plan.single;
    const auto& columns = columns_.columns;
    const std::vector<int>& slot = columns_.slot;
    const std::size_t used = columns.size();
    const std::size_t pairs[2][2] = {{index_of(Corner::TopLeft), index_of(Corner::TopRight)},
                                     {index_of(Corner::BottomLeft), index_of(Corner::BottomRight)}};
    h_jobs_.clear();
    v_jobs_.clear();
    view_info_.clear();
    view_ids_.clear();
    for (std::size_t c0 = 0; c0 < used; c0 += z.column_fit) {
      const std::size_t c1 = std::min(used, c0 + z.column_fit);
      for (std::size_t c = c0; c < c1; ++c) {
        const double sx = d.slope_x(columns[c].first);
        for (std::size_t p = 0; p < (single ? 1u : 2u); ++p) {
          const std::size_t ra = single ? 0 : pairs[p][0], rb = single ? 0 : pairs[p][1];
          const PassSources ps = plan.horizontal(sx, p == 0);
          h_jobs_.push_back({std::uint32_t(ra), std::uint32_t(rb), std::uint32_t((c - c0) * 2 + p), !single, ps.shift_a,
                             ps.shift_b, ps.weight_b, 0.0f});
        }
      }
      std::size_t k = 0;  // the column batch's views so far
      for (std::size_t c = c0; c < c1; ++c)
        for (const int b : columns[c].second) {
          const ViewId v{columns[c].first, b};
          const std::size_t i = k++ % z.slots;  // its slot in its batch of views
          const std::size_t column = std::size_t(slot[std::size_t(v.a)]) - c0;
          const PassSources ps = plan.vertical(d.slope_y(v.b));
          v_jobs_.push_back({std::uint32_t(column * 2), std::uint32_t(column * 2 + 1), std::uint32_t(i), !single, ps.shift_a,
                             ps.shift_b, ps.weight_b, 0.0f});
          ViewInfo info = view_info_of(d, v, plan.n_refs);
          info.column = std::uint32_t(column);
          view_info_.push_back(info);
          view_ids_.push_back({v.a, v.b});
        }
    }
    const auto put = [&](GlBuffer& b, const auto& v) {
      b.reserve(v.size() * sizeof(v[0]));
      b.upload(v);
      table_bytes_ += v.size() * sizeof(v[0]);
    };
    put(h_jobs_buf_, h_jobs_);
    put(v_jobs_buf_, v_jobs_);
    put(view_info_buf_, view_info_);
    put(view_ids_buf_, view_ids_);
  }

  // The plan's point-dependent values where the shaders read them (plan_buf_, binding kPlan).
  // A level of detail kept on the GPU (the GPU builder's, whose chunk boxes are there; or a
  // still cloud's, its boxes uploaded once with it): reduced there from its chunk boxes under
  // the frame's pose (warp_plan.comp: LodViewPoints' depth range, warp_geometry's background
  // plane and reference_margin's guard band, the host's arithmetic), nothing uploaded. Other
  // points (their depth range on the host): the host plan's values, written when they change.
  // (The host's plan still sizes the references and every dispatch over them, and the views'
  // selection culls with its guard band: docs/gpu.md.)
  void plan_values(const FrameJob& job, const WarpPlan& plan) {
    if (plan_buf_.reserve(sizeof(PlanValues))) plan_written_.reset();  // (made anew: nothing of it is left)
    const Lod* lod = frame_resident_ ? resident_.lod : nullptr;
    const bool on_gpu = lod && gpu_lod_ && lod == &gpu_lod_->shape();
    if (lod && (on_gpu || !job.settings.lod.per_frame)) {
      const Display& d = job.d;
      std::size_t slots = 0;
      if (on_gpu) {
        slots = gpu_lod_->chunk_slots();
        bind_in_order({&gpu_lod_->chunk_min(), &gpu_lod_->chunk_max()});
      } else {
        if (boxes_version_ != resident_.version || boxes_lod_ != lod) {  // a still cloud's boxes, once
          boxes_.clear();
          for (const Bounds& b : lod->chunk_bounds) boxes_.insert(boxes_.end(), b.min.begin(), b.min.end());
          for (const Bounds& b : lod->chunk_bounds) boxes_.insert(boxes_.end(), b.max.begin(), b.max.end());
          const std::size_t half = boxes_.size() / 2 * 4;
          box_lo_.reserve(half);
          box_hi_.reserve(half);
          box_lo_.write(boxes_.data(), half);
          box_hi_.write(boxes_.data() + boxes_.size() / 2, half);
          uploaded_bytes_ += 2 * half;
          boxes_version_ = resident_.version;
          boxes_lod_ = lod;
        }
        slots = lod->chunk_bounds.size();
        bind_in_order({&box_lo_, &box_hi_});
      }
      plan_buf_.bind(kPlan);
      const PointPose& pose = job.pose;
      const int vx = d.views_x() - 1, vy = d.views_y() - 1;
      const double baseline[2] = {std::fabs(d.slope_x(vx) - d.slope_x(0)), std::fabs(d.slope_y(vy) - d.slope_y(0))};
      const double px_per_m[2] = {d.lenses_x() / d.zpp_width_m(), d.lenses_y() / d.zpp_height_m()};
      warp_plan_.use();
      warp_plan_.set("u_slots", unsigned(slots));
      warp_plan_.set("u_ordered", on_gpu ? 1 : 0);
      warp_plan_.set("u_posed", pose.identity() ? 0 : 1);
      warp_plan_.set("u_r", std::span<const double>(pose.r));
      warp_plan_.set("u_t", std::span<const double>(pose.t));
      warp_plan_.set("u_distance", d.viewing_distance_m);
      warp_plan_.set("u_near", kNearPlaneM);
      warp_plan_.set("u_parallel", d.infinite_distance() ? 1 : 0);
      warp_plan_.set("u_join", plan.g.join);
      warp_plan_.set("u_guard", job.settings.guard_band && !plan.single ? 1 : 0);
      warp_plan_.set("u_baseline", std::span<const double>(baseline));
      warp_plan_.set("u_px_per_m", std::span<const double>(px_per_m));
      warp_plan_.set("u_cap", d.lenses_x() / 4, d.lenses_y() / 4);
      dispatch(1, 1, 1, Visible::ToCopies);
      plan_written_.reset();
      plan_on_gpu_ = true;
      return;
    }
    const auto [q_min, q_max] = job.points.depth_range();
    PlanValues v;
    v.q_min = q_min;
    v.q_max = q_max;
    v.q_background = plan.g.q_background;
    v.guard_x = plan.guard.x;
    v.guard_y = plan.guard.y;
    plan_on_gpu_ = false;
    if (plan_written_ && *plan_written_ == v) return;
    plan_buf_.write(&v, sizeof v);
    table_bytes_ += sizeof v;
    plan_written_ = v;
  }

 public:
  // The last warped frame's hole counts (render_warped left them on the GPU), read back.
  HoleStats read_hole_counts() override {
    PX_ASSERT(stats_buf_.capacity() >= 5 * 4);
    std::uint32_t counts[5];
    read_back(stats_buf_, counts, sizeof(counts));
    return HoleStats{counts[0], counts[1], counts[2], counts[3], counts[4]};
  }
  // The last frame's points splatted where the GPU chose the cameras' points (select_on_gpu
  // summed them over the cameras), read back: 8 bytes.
  // PRR's: the points its bin counted (read_prr_counts).
  std::size_t read_points_splatted() override {
    if (last_prr_) return read_prr_counts().points;
    PX_ASSERT(splatted_buf_.capacity() >= 8);
    std::uint32_t words[2];  // low, high
    read_back(splatted_buf_, words, sizeof(words));
    return std::size_t(words[0]) | std::size_t(words[1]) << 32;
  }
  std::uint64_t table_bytes() const { return table_bytes_; }
  // The plan values the last warped frame's shaders read (not counted as a read-back: for tests).
  GlPlanValues plan_values_read() const {
    PlanValues v;
    plan_buf_.read(&v, sizeof v);
    return {v.q_min, v.q_max, v.q_background, {v.guard_x, v.guard_y}, plan_on_gpu_};
  }

 private:
  // One warp.comp dispatch over `count` jobs of `jobs` from job `first`: a job `lines` lines
  // of m source samples into n target samples (source sample `origin` on the target's first),
  // from the sources (sq, sc; src samples from one to the next) into (oq, oc; dst samples
  // apart), source b's warp in (tq, tc) before the merge.
  void run_warp(GlBuffer& sq, GlBuffer& sc, GlBuffer& oq, GlBuffer& oc, GlBuffer& tq, GlBuffer& tc, GlBuffer& jobs,
                std::size_t first, std::size_t count, std::size_t src, std::size_t dst, int lines, int m, int n, int origin,
                unsigned out_line, unsigned out_step, float join, bool paper) {
    if (count == 0) return;
    bind_in_order({&sq, &sc, &oq, &oc, &tq, &tc, &jobs});
    warp_.use();
    warp_.set("u_first", unsigned(first));
    warp_.set("u_src", unsigned(src));
    warp_.set("u_dst", unsigned(dst));
    warp_.set("u_lines", lines);
    warp_.set("u_m", m);
    warp_.set("u_n", n);
    warp_.set("u_origin", origin);
    warp_.set("u_out_line", out_line);
    warp_.set("u_out_step", out_step);
    warp_.set("u_join", join);
    warp_.set("u_paper", paper ? 1 : 0);
    dispatch(groups(std::size_t(lines), 64), unsigned(count), 1);
  }

  // holes.comp over a batch of n warped targets (t_q_, t_c_) into the filled ones (f_q_, f_c_),
  // the frame's views from `first` on.
  void fill_batch(const RenderSettings& s, const WarpGeometry& g, int S, int Lx, int Ly, std::size_t n_refs, std::size_t first,
                  std::size_t n, bool has_prev, int next) {
    GlBuffer* bound[11] = {&t_q_, &t_c_, &f_q_, &f_c_, &ref_q_[next], &ref_c_[next], &ref_q_[prev_], &ref_c_[prev_],
                           &depth_[prev_], &view_info_buf_, &stats_buf_};
    for (unsigned k = 0; k < 11; ++k) bound[k]->bind(k);
    plan_buf_.bind(kPlan);
    const bool fill = s.method != Method::MdibrNoHoles;
    const GlProgram& prog = fill ? holes_ : no_holes_;
    prog.use();
    prog.set("u_size", g.W, g.H);
    prog.set("u_background", s.background);
    if (fill) {
      prog.set("u_view", Lx, Ly);
      prog.set("u_s", S);
      prog.set("u_refs", int(n_refs));
      prog.set("u_ref", ref_dims_[next]);
      prog.set("u_prev_ref", ref_dims_[prev_]);
      prog.set("u_has_prev", has_prev ? 1 : 0);
      prog.set("u_k", g.kx, g.ky);
      prog.set("u_tol", g.join);
      prog.set("u_first", unsigned(first));
    }
    dispatch(groups(std::size_t(g.W) * g.H, 64), unsigned(n), 1);
  }

  // warp_resolve.comp (area: the area warp's area_resolve.comp) over a batch of n filled
  // targets, the frame's views from `first` on: the views (views_) and their depths for the
  // next frame (depth_[next]).
  void resolve_warped_batch(bool area, int S, int Lx, int Ly, std::size_t first, std::size_t n, int next) {
    const GlProgram& prog = area ? area_resolve_ : warp_resolve_;
    t_q_.bind(0);
    f_q_.bind(2);
    f_c_.bind(3);
    if (area) area_c_.bind(4);  // (area_resolve's: the warp's premultiplied colours)
    view_info_buf_.bind(9);
    depth_[next].bind(11);
    views_.bind(kViews);
    plan_buf_.bind(kPlan);
    prog.use();
    prog.set("u_view", Lx, Ly);
    if (!area) prog.set("u_s", S);
    prog.set("u_first", unsigned(first));
    dispatch(groups(std::size_t(Lx), 8), groups(std::size_t(Ly), 8), unsigned(n), Visible::ToCopies);
  }

  // The area warp's references at view resolution (area_downsample.comp): fine_q_/fine_c_, f x
  // finer, into ref_q_[next]/ref_c_[next], n_refs of w x h (their margin included).
  void downsample_references(int w, int h, int f, std::size_t n_refs, int next) {
    bind_in_order({&fine_q_, &fine_c_, &ref_q_[next], &ref_c_[next]});
    const std::size_t count = n_refs * std::size_t(w) * h;
    area_downsample_.use();
    area_downsample_.set("u_size", w, h);
    area_downsample_.set("u_f", f);
    area_downsample_.set("u_count", unsigned(count));
    dispatch(groups(count, 64), 1, 1);
  }

  // The area warp's layers (area_split.comp) of a batch of `columns` columns' horizontal pass
  // (h_q_/h_c_: a reference pair's rows mid_sub apart, `rows` of pixels x f) into layer_q_ /
  // layer_c_ (a pair's two layers 2 x pixels x rows apart); dibr: the top pair alone.
  void split_layers_batch(std::size_t columns, bool single, int rows, int pixels, int f, float join, std::size_t mid_sub) {
    bind_in_order({&h_q_, &h_c_, &layer_q_, &layer_c_});
    area_split_.use();
    area_split_.set("u_rows", rows);
    area_split_.set("u_pixels", pixels);
    area_split_.set("u_f", f);
    area_split_.set("u_join", join);
    area_split_.set("u_pair_step", single ? 2u : 1u);
    PX_ASSERT(mid_sub == std::size_t(rows) * pixels * f);
    dispatch(groups(std::size_t(rows) * pixels, 64), unsigned(columns * (single ? 1 : 2)), 1);
  }

  // The area warp's vertical pass and coverage rule (area_warp.comp) over the frame's vertical
  // jobs `first` to first + n, a job a view: its column's layers (layer_q_/layer_c_, lines of
  // `len` samples, layer_sub from front to back, src from a pair's to the next) into the
  // views' premultiplied warp (area_q_/area_c_) and the targets hole filling reads (t_q_/t_c_),
  // dst samples a view.
  void area_warp_batch(const RenderSettings& s, const WarpGeometry& g, int Lx, int Ly, int len, std::size_t layer_sub, int f,
                       float origin, float join_fine, std::size_t first, std::size_t n, std::size_t src, std::size_t dst) {
    if (n == 0) return;
    bind_in_order({&layer_q_, &layer_c_, &area_q_, &area_c_, &area_scratch_, &v_jobs_buf_, &t_q_, &t_c_});
    plan_buf_.bind(kPlan);
    const GlProgram& prog = area_warp_;
    prog.use();
    prog.set("u_first", unsigned(first));
    prog.set("u_src", unsigned(src));
    prog.set("u_dst", unsigned(dst));
    prog.set("u_lines", Lx);
    prog.set("u_len", len);
    prog.set("u_layer", unsigned(layer_sub));
    prog.set("u_n", Ly);
    prog.set("u_f", f);
    prog.set("u_origin", origin);
    prog.set("u_join", g.join);
    prog.set("u_join_fine", join_fine);
    prog.set("u_background", s.background);
    dispatch(groups(std::size_t(Lx), 64), unsigned(n), 1);
  }

 public:
  void read_view_depths(const Display& d, std::vector<float>& depth) override {
    PX_ASSERT(have_prev_);
    depth.resize(std::size_t(d.view_count()) * std::size_t(d.lenses_x()) * d.lenses_y());
    PX_ASSERT(depth.size() * 4 <= depth_[prev_].capacity());
    read_back(depth_[prev_], depth.data(), depth.size() * 4);
  }

  void read_eia(Image<Rgba8>& eia) override {
    PX_ASSERT(eia.data.size() * 4 <= eia_buffer().capacity());
    read_back(eia_buffer(), eia.data.data(), eia.data.size() * 4);
  }

  // The EIA's buffer, left where it is for the share group's window (the frame renderer's
  // last frame has finished on the GPU: each ends with glFinish).
  std::shared_ptr<const DeviceEia> shared_eia() const override {
    if (!slot_) return nullptr;
    return std::shared_ptr<const DeviceEia>(slot_, &slot_->eia);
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
      views_.write(v.color.data() + first * view_px, n * view_px * 4);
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

  // The EIA's buffer: the share group's this frame took, or the backend's own.
  GlBuffer& eia_buffer() { return slot_ ? slot_->buffer : eia_; }
  const GlBuffer& eia_buffer() const { return slot_ ? slot_->buffer : eia_; }

  void prepare_eia(const Display& d, Rgba8 background) {
    const std::size_t px = std::size_t(d.panel_px_x) * d.panel_px_y;
    if (share_) {  // a buffer no handle holds: the frames the window may still draw stay as they are
      slot_.reset();
      slot_ = share_->take_eia();
    }
    Rgba8& cleared = slot_ ? slot_->background : eia_background_;
    std::size_t& cleared_px = slot_ ? slot_->px : eia_px_;
    // The margin under no whole lens is never written by a view: cleared when the buffer is
    // made or the background changes, not every frame.
    if (eia_buffer().reserve(px * 4) || cleared != background || cleared_px != px) {
      eia_buffer().fill(background, px * 4);
      cleared = background;
      cleared_px = px;
    }
    if (slot_) slot_->eia = {eia_buffer().id(), d.panel_px_x, d.panel_px_y};
  }

  // bytes of b into out, counted (GlReadBacks: the backend's, and its share group's).
  void read_back(const GlBuffer& b, void* out, std::size_t bytes) const {
    b.read(out, bytes);
    read_calls_.fetch_add(1, std::memory_order_relaxed);
    read_bytes_.fetch_add(bytes, std::memory_order_relaxed);
    if (share_) share_->count_read_back(bytes);
  }

  // Each camera's points (the level of detail's choice and culling run on the host, as for
  // the CPU backend) into selections_, then what the GPU lacks of them uploaded. A level of
  // detail (job.points a LodViewPoints of a versioned job) is kept on the GPU: its levels'
  // display-space points uploaded once for a points_version (upload_lod), the levels the
  // views chose prepared there under the frame's pose (prepare_levels), so a frame of a still
  // cloud, turned or not, uploads no point. Other points (every point, prepared on the host)
  // are uploaded when their version or pose is new: every point set a view selected, once.
  // Returns the points selected, summed over the cameras (the GPU's choice: summed there,
  // read_points_splatted).
  SplatCount select_and_upload(const FrameJob& job, Margin margin, StageTimer& stages) {
    const ViewPoints& points = job.points;
    const auto* lod = resident_ok_ && job.points_version ? dynamic_cast<const LodViewPoints*>(&points) : nullptr;
    // The GPU builder's levels, chosen on the GPU (select_on_gpu, from prepare_levels): nothing
    // selected here, the levels read where the builder wrote them (nothing copied: upload_lod)
    // and prepared into the resident arrays (levels that do not fit are upload_lod's error).
    frame_gpu_select_ = lod && gpu_select_ && &lod->lod() == &gpu_lod_->shape();
    if (lod && !frame_gpu_select_ && !fits_whole(lod->lod())) lod = nullptr;  // (then the levels the views chose, prepared on the host)
    frame_resident_ = lod != nullptr;
    if (frame_gpu_select_) {
      gpu_select_view_ = lod;
      gpu_select_margin_ = margin;
      stages.time("upload", [&] { upload_lod(lod->lod(), job.points_version, true); });
      return {0, true};  // (the points splatted are summed on the GPU: read back when asked for)
    }
    PX_ASSERT(!lod || lod->has_tables());  // (the GPU builder's tables stay there only for select_on_gpu)
    std::size_t splatted = 0;
    stages.time("select", [&] {
      if (selections_.size() < cameras_.size()) selections_.resize(cameras_.size());
      tbb::parallel_for(std::size_t(0), cameras_.size(), [&](std::size_t i) {
        if (lod) lod->select_ranges(cameras_[i][0], cameras_[i][1], margin, selections_[i]);
        else points.select(cameras_[i][0], cameras_[i][1], margin, selections_[i]);
      });
      for (std::size_t i = 0; i < cameras_.size(); ++i) splatted += selections_[i].points();
    });
    stages.time("upload", [&] {
      if (lod) upload_lod(lod->lod(), job.points_version, !job.settings.lod.per_frame);
      else upload_selected(job.points_version, job.pose);
    });
    return {splatted, false};
  }

  // Whether every level of lod fits one storage block an array (a large scan's hierarchy may
  // not, where the levels its views choose do).
  bool fits_whole(const Lod& lod) const {
    std::size_t total = 0;
    for (const LodLevel& level : lod.levels) total += points_of(level);
    return total * 4 <= max_block_ && total <= std::numeric_limits<std::uint32_t>::max();
  }

  // Not split into several blocks yet: an exhausted resource, one line through main's handler
  // (the backend cannot go on with this frame).
  void check_points(std::size_t total, const char* what) const {
    if (total * 4 > max_block_ || total > std::numeric_limits<std::uint32_t>::max())
      throw std::length_error(std::string("GL backend: the frame's ") + std::to_string(total) + " " + what + " (" +
                              mib(total * 4) + " an attribute) exceed the driver's largest storage block (" + mib(max_block_) +
                              "); a coarser level of detail splats fewer, the CPU any number");
  }

  // The levels of lod (x, y, z, radius into raw_, colour into points_[7]; level l from
  // resident_.base[l] in each) that are not there yet for this version: whole (a still
  // cloud's hierarchy, built once: every level on its first frame, none after), or only those
  // the cameras chose (points that change every frame: no level uploaded that no view splats).
  void upload_lod(const Lod& lod, std::uint64_t version, bool whole) {
    if (resident_.version != version || resident_.lod != &lod) {
      std::size_t total = 0;
      resident_.base.clear();
      for (const LodLevel& level : lod.levels) {
        resident_.base.push_back(total);
        total += points_of(level);
      }
      check_points(total, "level-of-detail points");
      if (!frame_gpu_select_)  // (the GPU's choice prepares the levels from the builder's arrays)
        for (auto& b : raw_) grow(b, total * 4);
      for (auto& b : points_) grow(b, total * 4);
      resident_.version = version;
      resident_.lod = &lod;
      resident_.uploaded.assign(lod.levels.size(), 0);
      resident_.prepared.assign(lod.levels.size(), 0);
      uploaded_version_ = 0;  // (the point buffers no longer hold the other path's upload)
    }
    // The levels to upload: every level (whole), or those the cameras chose, each once.
    levels_.clear();
    const auto want = [&](std::size_t l) {
      if (resident_.uploaded[l]) return;
      resident_.uploaded[l] = 1;
      levels_.push_back(l);
    };
    if (whole) {
      for (std::size_t l = 0; l < lod.levels.size(); ++l) want(l);
    } else {
      for (std::size_t i = 0; i < cameras_.size(); ++i)
        if (!selections_[i].ranges.empty()) want(std::size_t(selections_[i].level));
    }
    if (levels_.empty()) return;
    if (gpu_lod_ && &lod == &gpu_lod_->shape()) {  // its points on the GPU already: copied there
      for (const std::size_t l : levels_) {
        const std::size_t base = resident_.base[l];
        if (frame_gpu_select_) {  // (read where the builder wrote them: bind_points, prepare_levels)
          PX_ASSERT(gpu_lod_->base(l) == base);
          continue;
        }
        const std::size_t from = gpu_lod_->base(l) * 4, bytes = gpu_lod_->points_in_level(l) * 4;
        for (std::size_t k = 0; k < 4; ++k) raw_[k].copy(gpu_lod_->points()[k], from, base * 4, bytes);
        points_[7].copy(gpu_lod_->points()[4], from, base * 4, bytes);
      }
      return;
    }
    std::size_t bytes = 0;
    for (const std::size_t l : levels_) {
      const PointCloud& c = lod.levels[l].points;
      PX_ASSERT(c.radius.size() == c.size() && c.color.size() == c.size());
      bytes += c.size() * 20;
    }
    uploaded_bytes_ += bytes;
    if (whole) {  // a still cloud's hierarchy, once: written where it stays (no ring kept its size)
      for (const std::size_t l : levels_) {
        const PointCloud& c = lod.levels[l].points;
        const std::size_t base = resident_.base[l];
        raw_[0].upload(c.x, base);
        raw_[1].upload(c.y, base);
        raw_[2].upload(c.z, base);
        raw_[3].upload(c.radius, base);
        points_[7].upload(c.color, base);
      }
      return;
    }
    // A frame's levels: from their arrays into the upload ring (the one host copy), and on
    // the GPU into raw_ and points_[7].
    ring_.begin(GlUploadRing::need(bytes, 5 * levels_.size()));
    for (const std::size_t l : levels_) {
      const PointCloud& c = lod.levels[l].points;
      const std::size_t base = resident_.base[l];
      ring_.put(c.x, raw_[0], base);
      ring_.put(c.y, raw_[1], base);
      ring_.put(c.z, raw_[2], base);
      ring_.put(c.radius, raw_[3], base);
      ring_.put(c.color, points_[7], base);
    }
    ring_.end();
  }

  // A point buffer grown to hold `bytes`, with an eighth more (within the largest storage
  // block), so that frames of about one size (a stream's) do not remake it as they vary; made
  // (16 bytes) even for no points, as the shaders bind it.
  void grow(GlBuffer& b, std::size_t bytes) {
    if (!b.id() || bytes > b.capacity()) b.reserve(std::max(bytes, std::min(bytes + bytes / 8, max_block_)));
  }

  // Every point set a camera selected, each once, into the point buffers (sets_: each set's
  // first index), unless the same sets of the same version under the same pose are there.
  void upload_selected(std::uint64_t version, const PointPose& pose) {
    sets_.clear();
    std::size_t total = 0;
    for (std::size_t i = 0; i < cameras_.size(); ++i) {
      const SplatPoints* p = selections_[i].pts;
      if (!p || std::any_of(sets_.begin(), sets_.end(), [&](const auto& e) { return e.first == p; })) continue;
      sets_.emplace_back(p, total);
      total += p->size();
    }
    resident_.version = 0;  // (the point buffers no longer hold a resident level of detail)
    if (resident_ok_ && version && version == uploaded_version_ && pose == uploaded_pose_ && sets_ == uploaded_sets_ &&
        total == uploaded_total_)
      return;
    check_points(total, "selected points");
    for (auto& b : points_) grow(b, total * 4);
    ring_.begin(GlUploadRing::need(total * 32, 8 * sets_.size()));  // (the one host copy: into the ring)
    for (const auto& [p, base] : sets_) {
      const std::vector<float>* arrays[7] = {&p->u0, &p->v0, &p->du, &p->dv, &p->rx, &p->ry, &p->q};
      for (int k = 0; k < 7; ++k) ring_.put(*arrays[k], points_[std::size_t(k)], base);
      ring_.put(p->color, points_[7], base);
    }
    ring_.end();
    uploaded_bytes_ += total * 32;
    uploaded_version_ = version;
    uploaded_pose_ = pose;
    uploaded_sets_ = sets_;
    uploaded_total_ = total;
  }

  // The resident level of detail's levels this frame's cameras chose, prepared on the GPU
  // under the job's pose (prepare.comp: prepare_splat_points()'s arithmetic) where they are
  // not yet: each level once a pose. Timed as the GPU's stage "prepare_levels".
  void prepare_levels(const FrameJob& job) {
    if (!frame_resident_) return;
    const Display& d = job.d;
    const int supersample = job.points.supersample();
    if (frame_gpu_select_) {
      select_on_gpu(job);
      std::fill(resident_.prepared.begin(), resident_.prepared.end(), 0);  // (each frame's chosen levels, on the GPU)
      resident_.supersample = 0;
    }
    if (!(resident_.pose == job.pose) || resident_.supersample != supersample) {
      std::fill(resident_.prepared.begin(), resident_.prepared.end(), 0);
      resident_.pose = job.pose;
      resident_.supersample = supersample;
    }
    bool set = false;
    for (std::size_t i = 0; i < (frame_gpu_select_ ? resident_.lod->levels.size() : cameras_.size()); ++i) {
      // (the GPU's choice: every level, each dispatched by the size LEVELS wrote, none where no camera chose it)
      const std::size_t l = frame_gpu_select_ ? i : std::size_t(selections_[i].level);
      if (!frame_gpu_select_ && (selections_[i].ranges.empty() || resident_.prepared[l])) continue;
      resident_.prepared[l] = !frame_gpu_select_;
      const std::size_t count = points_of(resident_.lod->levels[l]);
      if (count == 0) continue;
      if (!set) {
        // prepare_splat_points()'s constants, the same expressions in double.
        const PointPose& pose = job.pose;
        const double S = supersample;
        const double kx = d.lenses_x() * S / d.zpp_width_m();
        const double ky = d.lenses_y() * S / d.zpp_height_m();
        const double cx = 0.5 * d.lenses_x() * S - d.tile_x_m() * kx, cy = 0.5 * d.lenses_y() * S + d.tile_y_m() * ky;
        const double k[2] = {kx, ky}, c[2] = {cx, cy};
        // (the GPU's choice: its levels' x, y, z and radius where the GPU builder wrote them)
        const std::array<GlBuffer, 5>* built = frame_gpu_select_ ? &gpu_lod_->points() : nullptr;
        bind_in_order({&points_[0], &points_[1], &points_[2], &points_[3], &points_[4], &points_[5], &points_[6],
                       built ? &(*built)[0] : &raw_[0], built ? &(*built)[1] : &raw_[1], built ? &(*built)[2] : &raw_[2],
                       built ? &(*built)[3] : &raw_[3]});
        prepare_.use();
        prepare_.set("u_posed", pose.identity() ? 0 : 1);
        prepare_.set("u_r", std::span<const double>(pose.r));
        prepare_.set("u_t", std::span<const double>(pose.t));
        prepare_.set("u_splat_scale", pose.splat_scale);
        prepare_.set("u_k", std::span<const double>(k));
        prepare_.set("u_c", std::span<const double>(c));
        prepare_.set("u_distance", d.viewing_distance_m);
        prepare_.set("u_near", kNearPlaneM);
        prepare_.set("u_parallel", d.infinite_distance() ? 1 : 0);
        set = true;
      }
      prepare_.set("u_first", unsigned(resident_.base[l]));
      prepare_.set("u_count", unsigned(count));
      if (frame_gpu_select_) dispatch_indirect(prepare_sizes_buf_, 12 * l);
      else dispatch(groups(count, 64), 1, 1);
    }
    clock_.mark("prepare_levels");
  }

  // Camera i's selected ranges as segments of batch slot `slot`, its slopes after them;
  // items counts the batch's (point, view) items.
  void add_segments(std::size_t i, std::uint32_t slot, std::size_t& items) {
    const ViewSelection& sel = selections_[i];
    if (frame_resident_ ? !sel.ranges.empty() : sel.pts != nullptr) {
      const std::size_t base = frame_resident_ ? resident_.base[std::size_t(sel.level)] : base_of(sel.pts);
      for (const auto& [b, e] : sel.ranges)
        if (e > b) {
          segments_.push_back({slot, std::uint32_t(base + b), std::uint32_t(e - b), std::uint32_t(items)});
          items += e - b;
        }
    }
    slopes_.push_back({float(cameras_[i][0]), float(cameras_[i][1])});
  }

  // Clears a batch of supersampled targets (sw x sh, the view's frame at `margin`) and splats
  // its segments into them.
  void splat_batch(const RenderSettings& s, int sw, int sh, Margin margin, std::size_t slots, std::size_t items) {
    clear_targets(s, slots * std::size_t(sw) * sh);
    if (items > 0) {
      segments_buf_.reserve(segments_.size() * sizeof(segments_[0]));
      segments_buf_.upload(segments_);
      slopes_buf_.reserve(slopes_.size() * sizeof(slopes_[0]));
      slopes_buf_.upload(slopes_);
      for (unsigned k = 0; k < 8; ++k) points_[k].bind(kPoints + k);
      segments_buf_.bind(kSegments);
      slopes_buf_.bind(kSlopes);
      keys_.bind(kKeys);
      if (!int64_) color_.bind(kColor);
      const unsigned g = std::min<unsigned>(groups(items, 64), 65535);
      for (const GlProgram* p : {&splat_, &splat_color_}) {
        if (!p->id()) continue;
        p->use();
        p->set("u_segments", unsigned(segments_.size()));
        p->set("u_items", unsigned(items));
        p->set("u_size", sw, sh);
        p->set("u_offset", float(margin.x), float(margin.y));
        dispatch(g, 1, 1);
      }
    }
  }

  // A batch's `sub` subsamples cleared for the splat.
  void clear_targets(const RenderSettings& s, std::size_t sub) {
    const std::uint32_t empty = depth_key(std::numeric_limits<float>::infinity());
    if (int64_) {
      keys_.fill(s.background, empty, sub * 8);  // colour low, depth high
    } else {
      keys_.fill(empty, sub * 4);
      color_.fill(0xffffffffu, sub * 4);  // no colour yet: above every colour for the colour pass's atomicMin
    }
  }

  // PARALLAX_GL_GPU_SELECT=1 (with PARALLAX_GL_GPU_LOD=1): the GPU builder's levels chosen on
  // the GPU (lod_select.comp), their chunk tables left there.
  Status init_gpu_select() {
    PX_ASSIGN_OR_RETURN(select_tables_, compile_builtin("lod_select.comp", {"TABLES"}));
    PX_ASSIGN_OR_RETURN(select_, compile_builtin("lod_select.comp", {"SELECT"}));
    PX_ASSIGN_OR_RETURN(select_levels_, compile_builtin("lod_select.comp", {"LEVELS"}));
    PX_ASSIGN_OR_RETURN(select_pack_, compile_builtin("lod_select.comp", {"PACK"}));
    PX_ASSIGN_OR_RETURN(select_emit_, compile_builtin("lod_select.comp", {"EMIT"}));
    if (int64_) {
      PX_ASSIGN_OR_RETURN(splat_counted_, compile_builtin("splat.comp", {"GL_ARB_gpu_shader_int64", "GL_NV_shader_atomic_int64",
                                                                         "KEY64", "COUNTED"}));
    } else {
      PX_ASSIGN_OR_RETURN(splat_counted_, compile_builtin("splat.comp", {"DEPTH_PASS", "COUNTED"}));
      PX_ASSIGN_OR_RETURN(splat_color_counted_, compile_builtin("splat.comp", {"COLOR_PASS", "COUNTED"}));
    }
    gpu_select_ = true;
    gpu_lod_->set_tables_on_host(false);
    return ok_status();
  }

  // Views a batch may hold when the GPU chooses: their items (at most the finest level's
  // points each) below kMaxItems, their segments (at most one per two chunks each) within a
  // storage block.
  std::size_t gpu_select_slots() const {
    std::size_t most = 1;
    for (const LodLevel& level : resident_.lod->levels) most = std::max(most, points_of(level));
    const std::size_t per_view = 16 * (gpu_lod_->chunks_occupied() / 2 + 1);
    return std::max<std::size_t>(1, std::min((kMaxItems - 1) / most, max_block_ / per_view));
  }

  // Each camera's level and chunks on the GPU (lod_select.comp TABLES, SELECT, LEVELS): the
  // occupied chunks' reach under the pose and each level's ranges and radii from the builder's
  // tables, then every camera's choice, then each level's prepare.comp size and the points the
  // cameras chose, summed (splatted_buf_: read back only when the report is asked for,
  // read_points_splatted). Only the levels' bases, counts and cells (16 bytes a level) and,
  // when they change, the cameras' slopes go up; nothing comes back. Timed as the GPU's stage
  // "gpu_select".
  void select_on_gpu(const FrameJob& job) {
    const LodViewPoints& view = *gpu_select_view_;
    const Lod& lod = *resident_.lod;
    const Display& d = job.d;
    const std::size_t levels = lod.levels.size(), nocc = gpu_lod_->chunks_occupied();
    level_table_.clear();
    for (std::size_t l = 0; l < levels; ++l) {
      const auto cell = std::bit_cast<std::array<std::uint32_t, 2>>(double(lod.levels[l].cell));
      level_table_.push_back({std::uint32_t(resident_.base[l]), std::uint32_t(points_of(lod.levels[l])), cell[0], cell[1]});
    }
    levels_buf_.reserve(levels * 16);
    levels_buf_.upload(level_table_);
    reach_buf_.reserve(nocc * 48);
    begin_buf_.reserve(levels * (nocc + 1) * 4);
    radius_px_buf_.reserve(levels * nocc * 4);
    // LodViewPoints' constants (and box_reach's), the same expressions in double.
    const PointPose& pose = view.pose();
    const double S = view.supersample();
    const double kx = d.lenses_x() * S / d.zpp_width_m(), ky = d.lenses_y() * S / d.zpp_height_m();
    const double cx = 0.5 * d.lenses_x() * S - d.tile_x_m() * kx, cy = 0.5 * d.lenses_y() * S + d.tile_y_m() * ky;
    const double k[2] = {kx, ky}, c[2] = {cx, cy};
    bind_in_order({&gpu_lod_->chunk_min(), &gpu_lod_->chunk_max(), &gpu_lod_->chunk_first(), &levels_buf_,
                   &gpu_lod_->chunk_radius(), &reach_buf_, &begin_buf_, &radius_px_buf_});
    const GlProgram& t = select_tables_;
    t.use();
    t.set("u_levels", unsigned(levels));
    t.set("u_nocc", unsigned(nocc));
    t.set("u_slots", unsigned(GpuLodBuilder::chunk_slots()));
    t.set("u_posed", pose.identity() ? 0 : 1);
    t.set("u_r", std::span<const double>(pose.r));
    t.set("u_t", std::span<const double>(pose.t));
    t.set("u_splat_scale", pose.splat_scale);
    t.set("u_k", std::span<const double>(k));
    t.set("u_c", std::span<const double>(c));
    t.set("u_k_max", std::max(kx, ky));
    t.set("u_distance", d.viewing_distance_m);
    t.set("u_near", kNearPlaneM);
    t.set("u_parallel", d.infinite_distance() ? 1 : 0);
    dispatch(1, 1, 1);
    // Every camera's choice.
    if (select_cameras_ != cameras_) {
      select_cameras_ = cameras_;
      std::vector<std::array<float, 2>> slopes;
      for (const auto& cam : cameras_) slopes.push_back({float(cam[0]), float(cam[1])});
      camera_slopes_buf_.reserve(slopes.size() * 8);
      camera_slopes_buf_.upload(slopes);
    }
    choices_buf_.reserve(cameras_.size() * 32);
    chosen_buf_.reserve(levels * 4);
    chosen_buf_.fill(0u, levels * 4);
    bind_in_order({&reach_buf_, &begin_buf_, &radius_px_buf_, &levels_buf_, &camera_slopes_buf_, &choices_buf_, &chosen_buf_});
    const Margin margin = gpu_select_margin_;
    const LodSelection& sel = view.selection();
    select_.use();
    select_.set("u_levels", unsigned(levels));
    select_.set("u_nocc", unsigned(nocc));
    gpu_select_size_ = {float(d.lenses_x() * view.supersample()), float(d.lenses_y() * view.supersample())};
    select_.set("u_size", gpu_select_size_[0], gpu_select_size_[1]);
    select_.set("u_margin", float(margin.x), float(margin.y));
    select_.set("u_px_per_m", d.lenses_x() / d.zpp_width_m());
    select_.set("u_tolerance", sel.tolerance_px);
    select_.set("u_budget", unsigned(std::min<std::size_t>(sel.budget, std::numeric_limits<std::uint32_t>::max())));
    for (std::size_t first = 0; first < cameras_.size(); first += kMaxSlots) {
      select_.set("u_first", unsigned(first));
      dispatch(unsigned(std::min(kMaxSlots, cameras_.size() - first)), 1, 1);
    }
    prepare_sizes_buf_.reserve(levels * 12);
    splatted_buf_.reserve(8);
    levels_buf_.bind(3);
    choices_buf_.bind(5);
    chosen_buf_.bind(6);
    prepare_sizes_buf_.bind(7);
    splatted_buf_.bind(8);
    select_levels_.use();
    select_levels_.set("u_levels", unsigned(levels));
    select_levels_.set("u_cameras", unsigned(cameras_.size()));
    dispatch(1, 1, 1, Visible::ToCommands);
    clock_.mark("gpu_select");
  }

  // A batch of `slots` cameras from camera `first`, chosen on the GPU (select_on_gpu): its
  // targets cleared, its segments and counts made there (segments_on_gpu), and the splat
  // dispatched by the count (splat.comp COUNTED).
  void splat_batch_selected_on_gpu(const RenderSettings& s, int sw, int sh, Margin margin, std::size_t first, std::size_t slots) {
    clear_targets(s, slots * std::size_t(sw) * sh);
    segments_on_gpu(first, slots);
    slopes_buf_.reserve(slopes_.size() * sizeof(slopes_[0]));
    slopes_buf_.upload(slopes_);
    bind_selected_points();
    segments_buf_.bind(kSegments);
    slopes_buf_.bind(kSlopes);
    keys_.bind(kKeys);
    if (!int64_) color_.bind(kColor);
    counts_buf_.bind(13);
    for (const GlProgram* p : {&splat_counted_, &splat_color_counted_}) {
      if (!p->id()) continue;
      p->use();
      p->set("u_size", sw, sh);
      p->set("u_offset", float(margin.x), float(margin.y));
      dispatch_indirect(counts_buf_, 8);
    }
  }

  // The splat's points when the GPU chooses: the prepared arrays, the colours where the GPU
  // builder wrote them (its levels are not copied: upload_lod).
  void bind_selected_points() const {
    for (unsigned k = 0; k < 7; ++k) points_[k].bind(kPoints + k);
    gpu_lod_->points()[4].bind(kPoints + 7);
  }

  // A batch of `slots` cameras from camera `first`, chosen on the GPU: its segments (into
  // segments_buf_) and counts (counts_buf_: segments, items, then the workgroups of 64 items,
  // at most 65,535) written there (lod_select.comp PACK, EMIT).
  void segments_on_gpu(std::size_t first, std::size_t slots) {
    batch_first_ = first;
    batch_size_ = slots;
    const std::size_t nocc = gpu_lod_->chunks_occupied();
    counts_buf_.reserve(5 * 4);
    choices_buf_.bind(5);
    counts_buf_.bind(8);
    select_pack_.use();
    select_pack_.set("u_first", unsigned(first));
    select_pack_.set("u_count", unsigned(slots));
    dispatch(1, 1, 1, Visible::ToCommands);
    segments_buf_.reserve(slots * 16 * (nocc / 2 + 1));
    bind_in_order({&reach_buf_, &begin_buf_, &radius_px_buf_, &levels_buf_, &camera_slopes_buf_, &choices_buf_});
    segments_buf_.bind(8);
    select_emit_.use();
    select_emit_.set("u_nocc", unsigned(nocc));
    select_emit_.set("u_first", unsigned(first));
    select_emit_.set("u_size", gpu_select_size_[0], gpu_select_size_[1]);
    select_emit_.set("u_margin", float(gpu_select_margin_.x), float(gpu_select_margin_.y));
    dispatch(unsigned(slots), 1, 1);
  }

  // MVR's box filter of a splatted batch into views_.
  void resolve_batch(const RenderSettings& s, int Lx, int Ly, std::size_t slots) {
    const std::uint32_t empty = depth_key(std::numeric_limits<float>::infinity());
    keys_.bind(kKeys);
    if (!int64_) color_.bind(kColor);
    views_.bind(kViews);
    resolve_.use();
    resolve_.set("u_view", Lx, Ly);
    resolve_.set("u_s", s.supersample);
    if (!int64_) {
      resolve_.set("u_empty", empty);
      resolve_.set("u_background", s.background);
    }
    dispatch(groups(std::size_t(Lx), 8), groups(std::size_t(Ly), 8), unsigned(slots), Visible::ToCopies);
  }

  void interleave_batch(const Display& d, std::size_t slots) {
    ids_buf_.reserve(ids_.size() * sizeof(ids_[0]));
    ids_buf_.upload(ids_);
    interleave_views(d, ids_buf_, 0, slots);
  }

  // views_'s `slots` views into the EIA, their ids those of `ids` from `first` on.
  void interleave_views(const Display& d, const GlBuffer& ids, std::size_t first, std::size_t slots) {
    views_.bind(kViews);
    ids.bind(kIds);
    eia_buffer().bind(kEia);
    interleave_.use();
    interleave_.set("u_first", unsigned(first));
    interleave_.set("u_view", d.lenses_x(), d.lenses_y());
    interleave_.set("u_lens", d.lens_px_x, d.lens_px_y);
    interleave_.set("u_panel_w", d.panel_px_x);
    dispatch(groups(std::size_t(d.lenses_x()), 8), groups(std::size_t(d.lenses_y()), 8), unsigned(slots), Visible::ToCopies);
  }

  std::shared_ptr<GlContext> ctx_;
  // A window's (view): the EIA goes into its buffers (slot_: this frame's), which outlive the backend.
  std::shared_ptr<GlShareGroup> share_;
  std::shared_ptr<GlShareGroup::EiaSlot> slot_;
  mutable std::atomic<std::uint64_t> read_calls_{0}, read_bytes_{0};  // read_backs(), read from other threads
  GpuStageClock clock_;
  bool int64_ = false;
  std::size_t batch_bytes_ = kBatchBytes, max_block_ = kBatchBytes;
  GlProgram splat_, splat_color_, resolve_, resolve32_, interleave_;
  GlPrr prr_;  // PRR's programs, table and voxels (gl_prr.h)
  GlProgram reference_, warp_, holes_, no_holes_, warp_resolve_;
  GlProgram area_downsample_, area_split_, area_warp_, area_resolve_, prepare_, warp_plan_;
  // The warping methods': the references (this frame's and the previous frame's: the two
  // swap when a frame is kept), the horizontal pass's column pairs and their merge scratch,
  // a batch of targets and their filled copies (the vertical pass's merge scratch first),
  // every view's depth (the previous frame's and this one's), the jobs, the views, the hole
  // counts.
  std::array<GlBuffer, 2> ref_q_, ref_c_, depth_;
  std::array<std::array<int, 4>, 2> ref_dims_{};  // each pair's width, height, margin x, y (subsamples)
  int prev_ = 0;             // ref_q_[prev_], depth_[prev_]: the previous frame's
  bool have_prev_ = false;   // a frame was kept
  GlBuffer h_q_, h_c_, h_tq_, h_tc_, t_q_, t_c_, f_q_, f_c_, stats_buf_;
  // The frame's tables (make_tables), kept while their key is the same, and the plan's
  // point-dependent values (plan_values), with a still level of detail's chunk boxes.
  GlBuffer h_jobs_buf_, v_jobs_buf_, view_info_buf_, view_ids_buf_, plan_buf_, box_lo_, box_hi_;
  // The area warp's (fast quality): the references splatted R x finer than the views (the
  // view-resolution ones above are downsampled from them), the horizontal pass's layers, a
  // batch of views' premultiplied warps and their per-pixel scratch (area_warp.comp).
  GlBuffer fine_q_, fine_c_, layer_q_, layer_c_, area_q_, area_c_, area_scratch_;
  std::vector<std::array<double, 2>> cameras_;  // per frame: the slopes splatted
  std::vector<ReferenceView> ref_slopes_;       // the references' slopes alone (no images), for their order
  std::array<GlBuffer, 8> points_;  // the splat's: u0 v0 du dv rx ry q colour
  // A level of detail kept on the GPU (select_and_upload): its levels' display-space x, y, z and
  // radius (raw_; the colour in points_[7]), prepared into points_[0..6] per pose.
  std::array<GlBuffer, 4> raw_;
  // Moving points' upload (upload_lod, upload_selected): written into its mapping, copied on the GPU.
  GlUploadRing ring_;
  std::vector<std::size_t> levels_;  // upload_lod's, per frame
  struct Resident {
    std::uint64_t version = 0;      // FrameJob::points_version uploaded; 0: none
    const Lod* lod = nullptr;
    std::vector<std::size_t> base;  // each level's first point in the buffers
    std::vector<char> uploaded;     // each level
    std::vector<char> prepared;     // each level, under pose at supersample
    PointPose pose;
    int supersample = 0;
  } resident_;
  bool frame_resident_ = false;  // this frame's points are resident_'s
  // PARALLAX_GL_GPU_LOD=1 makes this: per-frame levels built on the GPU, not on the host.
  std::unique_ptr<GpuLodBuilder> gpu_lod_;
  std::unique_ptr<GpuSceneMotion> gpu_motion_;  // with it, unless PARALLAX_GL_GPU_MOTION=0
  // PARALLAX_GL_GPU_SELECT=1 (with it) makes this true: its levels chosen on the GPU
  // (select_on_gpu), the programs and buffers for it: the levels' table, the chunks' reach,
  // each level's ranges and radii, every camera's slopes and choice, the levels chosen and
  // their prepare sizes and the points they chose (summed: a 64-bit count as its low and high
  // words), a batch's counts (segments, items, the splat's workgroups).
  bool gpu_select_ = false;
  bool frame_gpu_select_ = false;  // this frame's
  bool last_prr_ = false;          // the last render was PRR's (read_points_splatted reads its counts)
  const LodViewPoints* gpu_select_view_ = nullptr;
  Margin gpu_select_margin_;
  std::array<float, 2> gpu_select_size_{};  // the views' size the choice culls by, subpixels
  std::size_t batch_first_ = 0, batch_size_ = 0;  // the last batch's cameras (gl_gpu_selection)
  GlProgram select_tables_, select_, select_levels_, select_pack_, select_emit_, splat_counted_, splat_color_counted_;
  GlBuffer levels_buf_, reach_buf_, begin_buf_, radius_px_buf_, camera_slopes_buf_, choices_buf_, chosen_buf_, prepare_sizes_buf_,
      splatted_buf_, counts_buf_;
  std::vector<std::array<std::uint32_t, 4>> level_table_;
  std::vector<std::array<double, 2>> select_cameras_;  // the slopes camera_slopes_buf_ holds
  // PARALLAX_GL_UPLOAD_EACH_FRAME=1 makes this false: the levels prepared on the host and the
  // selected points uploaded every frame (the path before the hierarchy was kept on the GPU,
  // for comparing the two on one machine).
  bool resident_ok_ = true;
  // What the point buffers hold without a resident level of detail: its version, pose and sets.
  std::uint64_t uploaded_version_ = 0;
  PointPose uploaded_pose_;
  std::vector<std::pair<const SplatPoints*, std::size_t>> uploaded_sets_;
  std::size_t uploaded_total_ = 0;
  std::uint64_t uploaded_bytes_ = 0;  // point data written to the GPU, since the backend was made
  GlBuffer segments_buf_, slopes_buf_, keys_, color_, views_, ids_buf_, eia_;
  Rgba8 eia_background_ = 0;
  std::size_t eia_px_ = 0;
  // Per frame, kept for their memory.
  std::vector<ViewSelection> selections_;
  std::vector<std::pair<const SplatPoints*, std::size_t>> sets_;  // each point set and its first index
  std::vector<std::array<std::uint32_t, 4>> segments_;
  std::vector<std::array<float, 2>> slopes_;
  std::vector<std::array<std::int32_t, 2>> ids_;
  std::vector<Rgba8> readback_;
  // The warping methods' per-frame tables.
  struct Job {  // warp.comp's and area_warp.comp's: the sources and the target by index (make_tables)
    std::uint32_t a, b, out, has_b;
    float shift_a, shift_b, weight_b, pad;
  };
  struct AreaPixelScratch {  // area_warp.comp's, a target pixel's (not warp/area_warp.h's AreaScratch)
    float c2[4], cb[4];
    float q2, qb, lo, hi;
  };
  std::vector<Job> h_jobs_, v_jobs_;
  std::vector<ViewInfo> view_info_;
  std::vector<std::array<std::int32_t, 2>> view_ids_;
  TablesKey tables_key_, key_now_;
  bool tables_made_ = false;
  std::uint64_t table_bytes_ = 0;           // the tables' and the plan values' bytes written, since the backend was made
  std::optional<PlanValues> plan_written_;  // what the host wrote into plan_buf_ last (none since the GPU did)
  bool plan_on_gpu_ = false;                // the last frame's plan values were reduced on the GPU
  std::vector<float> boxes_;                // a still level of detail's chunk boxes: every least corner, then every greatest
  std::uint64_t boxes_version_ = 0;
  const Lod* boxes_lod_ = nullptr;
  std::vector<ViewInfo> view_info_all_;               // every view's (view_info_of), for these references:
  std::vector<std::array<double, 2>> info_cameras_;  // their slopes
  ViewColumns columns_;
  std::vector<ViewId> batch_views_;
};

// The GL backend behind backend (the accessors below are for the GL backend's own).
const GlBackend& as_gl(const FrameBackend& backend) {
  PX_ASSERT(std::string_view(backend.name()) == "gl");
  return static_cast<const GlBackend&>(backend);
}

}  // namespace

StatusOr<std::unique_ptr<FrameBackend>> make_gl_backend(std::shared_ptr<GlContext> ctx, const Display& d, int supersample,
                                                        Method method, std::shared_ptr<GlShareGroup> share) {
  auto b = std::make_unique<GlBackend>(std::move(ctx), std::move(share));
  PX_RETURN_IF_ERROR(b->init());
  PX_RETURN_IF_ERROR(b->fits(d, supersample, method));
  return std::unique_ptr<FrameBackend>(std::move(b));
}

std::uint64_t gl_point_bytes_uploaded(const FrameBackend& backend) { return as_gl(backend).uploaded_point_bytes(); }

std::uint64_t gl_motion_bytes_uploaded(const FrameBackend& backend) { return as_gl(backend).motion_bytes(); }

GlGpuSelection gl_gpu_selection(const FrameBackend& backend) { return as_gl(backend).gpu_selection(); }

GlReadBacks gl_read_backs(const FrameBackend& backend) { return as_gl(backend).read_backs(); }

std::uint64_t gl_table_bytes_uploaded(const FrameBackend& backend) { return as_gl(backend).table_bytes(); }

GlPlanValues gl_warp_plan_values(const FrameBackend& backend) { return as_gl(backend).plan_values_read(); }

StatusOr<Image<Rgba8>> gl_interleave(std::shared_ptr<GlContext> ctx, const Display& d, const ViewSet& views, Rgba8 background) {
  GlBackend b(std::move(ctx), nullptr);
  PX_RETURN_IF_ERROR(b.init());
  PX_RETURN_IF_ERROR(b.fits(d, 1, Method::Mvr));
  return b.interleave_all(d, views, background);
}

}  // namespace px
