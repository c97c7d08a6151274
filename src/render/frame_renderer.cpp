#include "render/frame_renderer.h"

#include <algorithm>
#include <chrono>
#include <functional>
#include <optional>
#include <vector>

#include "render/frame_points.h"
#include "render/mdibr.h"
#include "render/prr.h"
#include "scene/scene.h"

namespace px {

struct FrameRenderer::Impl {
  Display d;
  RenderSettings settings;
  bool keep_views = false;
  Progress progress;
  std::vector<ViewId> all_views;
  LodBuilder lod_builder;  // its memory is reused frame after frame
  std::unique_ptr<FramePoints> points;
  MvrWorkspace mvr;
  WarpWorkspace warp;
  PrrWorkspace prr;  // the voxel-pixel table, kept while the display and the depth range allow
  PreviousFrame prev, next;
  std::unique_ptr<FrameBackend> backend;
  bool backend_prev = false;  // the backend keeps a previous frame to fill holes from
  Image<Rgba8> eia;
  bool eia_on_device = false;  // the backend holds a newer EIA than eia
  bool depth_on_device = false;  // and newer view depths than prev.depth
  ViewSet views;
  FrameReport report;
  PointCloud moved;  // a frame of the default scene moved here (render's motion, where the backend does not)
  std::uint64_t points_version = 0;  // one more for each new FramePoints (a backend's FrameJob::points_version)

  // A frame of the default scene moved on the backend's device, its level of detail built
  // there (the per-frame levels: lod_build_options' per_frame rule, the finest cell from the
  // moved points' nearest depth, found on the device); false where the backend does not.
  bool prepare_moved(const PointCloud& placed, const SceneMotion& motion, const PointPose& pose) {
    const LodPolicy& lod = settings.lod;
    if (!backend || !lod.enabled || !lod.per_frame || lod.method != LodMethod::Sort || placed.radius.size() != placed.size())
      return false;
    LodBuildOptions build;
    build.method = LodMethod::Sort;
    build.keep_input = false;
    points.reset();  // before the backend rebuilds what it points to
    const Lod* built = report.stages.time("lod", [&] {
      return backend->build_moved_lod_on_device(motion, placed, build, finest_cell_rule(d, lod.view.tolerance_px));
    });
    if (!built) return false;
    points = std::make_unique<FramePoints>(*built, d, settings.supersample, lod);
    if (!(points->pose() == pose)) points->set_pose(PointCloud{}, pose, report.stages);
    ++points_version;
    return true;
  }

  // A backend's counts into the report: what it counted, or where it left them (read when asked for).
  void splatted(const SplatCount& n) {
    if (n.on_device) report.points_splatted.on_device(backend.get());
    else report.points_splatted = n.points;
  }
  void warped(const WarpStats& st) {
    if (st.holes_on_device) report.holes.on_device(backend.get());
    else report.holes = st.holes;
    splatted({st.points_splatted, st.splatted_on_device});
  }

  // The frame's points, built again only when they changed; prepared again when the pose did.
  void prepare(const PointCloud& cloud, bool changed, const PointPose& pose) {
    if (points && !changed) {
      if (!(points->pose() == pose)) points->set_pose(cloud, pose, report.stages);
      return;
    }
    points.reset();  // before the builder rebuilds what it points to
    DeviceLodBuild device;
    if (backend) device = [this](const PointCloud& c, const LodBuildOptions& o) { return backend->build_lod_on_device(c, o); };
    points = std::make_unique<FramePoints>(cloud, d, settings.supersample, settings.lod, report.stages, &lod_builder, pose, device);
    ++points_version;
  }

  void start(const PointCloud& cloud, bool changed, const StageTimer* source_stages, const PointPose& pose = {},
             const SceneMotion* motion = nullptr) {
    report.stages.clear();
    if (source_stages) report.stages.add(*source_stages);
    if (!motion || !prepare_moved(cloud, *motion, pose)) {
      const PointCloud* c = &cloud;
      if (motion) {  // moved here
        report.stages.time("motion", [&] { motion->at(moved); });
        c = &moved;
      }
      prepare(*c, changed || motion, pose);
    }
    report.points = cloud.size();
    report.lod = points->lod();
    report.holes.reset();
    report.prr.reset();
  }

  // The same from a level of detail made elsewhere (kept while it is the same one).
  void start_from(const Lod& lod, std::size_t input_points, const StageTimer* source_stages, const PointPose& pose) {
    PX_ASSERT(settings.lod.enabled);
    report.stages.clear();
    if (source_stages) report.stages.add(*source_stages);
    if (!points || points->lod() != &lod) {
      points.reset();
      points = std::make_unique<FramePoints>(lod, d, settings.supersample, settings.lod);
      ++points_version;
    }
    if (!(points->pose() == pose)) points->set_pose(PointCloud{}, pose, report.stages);  // (the level of detail's, not the cloud's)
    report.points = input_points;
    report.lod = &lod;
    report.holes.reset();
    report.prr.reset();
  }
};

namespace {

// PRR on a backend: the points binned into the report, or its counts left on the device.
void render_prr_on(FrameBackend& backend, const FrameJob& job, PrrWorkspace& workspace, FrameReport& report) {
  if (const std::optional<std::size_t> binned = backend.render_prr(job, {}, workspace)) {
    report.points_splatted = *binned;
  } else {
    report.points_splatted.on_device(&backend);
    report.prr.on_device(&backend);
  }
}

}  // namespace

FrameRenderer::FrameRenderer(const Display& d, const RenderSettings& settings, bool keep_views,
                             std::unique_ptr<FrameBackend> backend)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  PX_ASSERT(!backend || backend->supports(settings));
  m.backend = std::move(backend);
  m.d = d;
  m.settings = settings;
  m.keep_views = keep_views;
  m.all_views = all_views(d);
}

FrameRenderer::~FrameRenderer() = default;

const FrameReport& FrameRenderer::render(const PointCloud& cloud, bool changed, const StageTimer* source_stages,
                                         const PointPose& pose, const SceneMotion* motion) {
  const auto t0 = std::chrono::steady_clock::now();
  impl_->start(cloud, changed, source_stages, pose, motion);
  return render_started(t0);
}

bool FrameRenderer::moves_scene_on_device() const { return impl_->backend && impl_->backend->moves_scene_on_device(); }

const FrameReport& FrameRenderer::render(const Lod& lod, std::size_t input_points, const StageTimer* source_stages,
                                         const PointPose& pose) {
  const auto t0 = std::chrono::steady_clock::now();
  impl_->start_from(lod, input_points, source_stages, pose);
  return render_started(t0);
}

const FrameReport& FrameRenderer::render_started(std::chrono::steady_clock::time_point t0) {
  Impl& m = *impl_;
  const Display& d = m.d;
  const RenderSettings& s = m.settings;
  const int Lx = d.lenses_x(), Ly = d.lenses_y(), nx = d.views_x();
  const std::size_t view_px = std::size_t(Lx) * Ly;
  if (m.keep_views && (m.views.nx != nx || m.views.ny != d.views_y() || m.views.view_w != Lx || m.views.view_h != Ly))
    m.views = ViewSet(d);
  if (m.backend) {
    // The backend interleaves on its device (its EIA's margin is the background); views are
    // read back only when kept.
    const auto keep = [&](ViewId v, std::span<const Rgba8> color) { std::copy(color.begin(), color.end(), m.views.view(v).begin()); };
    const ColorSink sink = std::ref(keep);
    const ColorSink* kept = m.keep_views ? &sink : nullptr;
    FrameJob job{.points = m.points->points(), .d = d, .settings = s, .views = m.all_views, .to_eia = true, .sink = kept,
                 .stages = m.report.stages, .progress = m.progress, .points_version = m.points_version,
                 .pose = m.points->pose()};
    if (s.method == Method::Prr) {
      render_prr_on(*m.backend, job, m.prr, m.report);
    } else if (!warps(s.method)) {
      m.splatted(m.backend->render_mvr(job));
    } else {
      const WarpPlan plan = plan_warp(job.points, d, s);
      job.plan = &plan;
      job.use_previous = m.backend_prev;
      job.keep = true;
      const WarpStats st = m.backend->render_warped(job);
      m.backend_prev = true;
      m.depth_on_device = true;
      m.warped(st);
    }
    m.eia_on_device = true;
    m.report.ms = ms_since(t0);
    return m.report;
  }
  if (m.eia.width != d.panel_px_x || m.eia.height != d.panel_px_y) m.eia = Image<Rgba8>(d.panel_px_x, d.panel_px_y, s.background);
  // Pixels under no whole lens (right of and below the last) are background; every other
  // pixel is written by its view.
  m.report.stages.time("interleave", [&] {
    const int lens_w = Lx * d.lens_px_x, lens_h = Ly * d.lens_px_y;
    for (int y = 0; y < m.eia.height; ++y)
      for (int x = y < lens_h ? lens_w : 0; x < m.eia.width; ++x) m.eia.at(x, y) = s.background;
  });
  const auto write_view = [&](ViewId v, std::span<const Rgba8> color) {
    interleave_view(d, v, color, m.eia);
    if (m.keep_views) std::copy(color.begin(), color.end(), m.views.view(v).begin());
  };
  // (sinks by reference: a std::function holding the lambda itself would allocate every frame)
  if (s.method == Method::Prr) {
    m.report.prr = render_prr_eia(m.points->points(), d, s, {}, m.eia, m.report.stages, m.prr);
    m.report.points_splatted = m.report.prr->points;
    if (m.keep_views)
      for (const ViewId v : m.all_views) extract_view(d, m.eia, v, m.views.view(v));
  } else if (!warps(s.method)) {
    m.report.points_splatted = m.report.stages.time(
        "splat", [&] { return render_mvr_views(m.points->points(), d, s, m.all_views, std::ref(write_view), &m.mvr, m.progress); });
  } else {
    m.next.depth.resize(view_px * std::size_t(d.view_count()));
    const auto sink = [&](ViewId v, std::span<const Rgba8> color, std::span<const float> depth) {
      write_view(v, color);
      std::copy(depth.begin(), depth.end(), m.next.depth.begin() + std::ptrdiff_t(v.index(nx) * view_px));
    };
    const WarpPlan plan = plan_warp(m.points->points(), d, s);
    const WarpStats st =
        render_warped_views(m.points->points(), d, s, plan, {}, m.prev, std::ref(sink), m.report.stages, &m.next.refs, &m.warp);
    std::swap(m.prev, m.next);
    m.report.holes = st.holes;
    m.report.points_splatted = st.points_splatted;
  }
  m.report.ms = ms_since(t0);
  return m.report;
}

const FrameReport& FrameRenderer::render_views(const PointCloud& cloud, std::span<const ViewId> views, const ColorSink& sink,
                                               bool changed) {
  const auto t0 = std::chrono::steady_clock::now();
  impl_->start(cloud, changed, nullptr);
  return render_views_started(t0, views, sink);
}

const FrameReport& FrameRenderer::render_views(const Lod& lod, std::size_t input_points, std::span<const ViewId> views,
                                               const ColorSink& sink) {
  const auto t0 = std::chrono::steady_clock::now();
  impl_->start_from(lod, input_points, nullptr, {});
  return render_views_started(t0, views, sink);
}

const FrameReport& FrameRenderer::render_views_started(std::chrono::steady_clock::time_point t0, std::span<const ViewId> views,
                                                       const ColorSink& sink) {
  Impl& m = *impl_;
  const ViewPoints& points = m.points->points();
  const std::optional<WarpPlan> plan =
      warps(m.settings.method) ? std::optional<WarpPlan>(plan_warp(points, m.d, m.settings)) : std::nullopt;
  if (m.backend) {
    const FrameJob job{.points = points, .d = m.d, .settings = m.settings, .views = views, .sink = &sink, .stages = m.report.stages,
                       .progress = m.progress, .plan = plan ? &*plan : nullptr, .points_version = m.points_version,
                       .pose = m.points->pose()};
    if (m.settings.method == Method::Prr) {
      render_prr_on(*m.backend, job, m.prr, m.report);
    } else if (!plan) {
      m.splatted(m.backend->render_mvr(job));
    } else {
      m.warped(m.backend->render_warped(job));
    }
  } else if (m.settings.method == Method::Prr) {
    m.report.prr = render_prr_views(points, m.d, m.settings, {}, views, sink, m.report.stages, m.prr);
    m.report.points_splatted = m.report.prr->points;
  } else if (!plan) {
    m.report.points_splatted = m.report.stages.time(
        "splat", [&] { return render_mvr_views(points, m.d, m.settings, views, sink, &m.mvr, m.progress); });
  } else {
    static const PreviousFrame kFirstFrame;
    const WarpStats st = render_warped_views(
        points, m.d, m.settings, *plan, views, kFirstFrame,
        [&](ViewId v, std::span<const Rgba8> color, std::span<const float>) { sink(v, color); }, m.report.stages, nullptr, &m.warp);
    m.report.holes = st.holes;
    m.report.points_splatted = st.points_splatted;
  }
  m.report.ms = ms_since(t0);
  return m.report;
}

void FrameRenderer::set_progress(Progress progress) { impl_->progress = std::move(progress); }

void FrameRenderer::reset() {
  impl_->prev = PreviousFrame{};
  impl_->next = PreviousFrame{};
  impl_->backend_prev = false;
  impl_->depth_on_device = false;
}

const Display& FrameRenderer::display() const { return impl_->d; }
const RenderSettings& FrameRenderer::settings() const { return impl_->settings; }
const Image<Rgba8>& FrameRenderer::eia() const {
  Impl& m = *impl_;
  if (m.eia_on_device) {
    if (m.eia.width != m.d.panel_px_x || m.eia.height != m.d.panel_px_y) m.eia = Image<Rgba8>(m.d.panel_px_x, m.d.panel_px_y);
    m.backend->read_eia(m.eia);
    m.eia_on_device = false;
  }
  return m.eia;
}
const ViewSet& FrameRenderer::views() const { return impl_->views; }
const FrameReport& FrameRenderer::report() const { return impl_->report; }
std::span<const ReferenceView> FrameRenderer::references() const { return impl_->prev.refs; }
std::span<const float> FrameRenderer::view_depths() const {
  Impl& m = *impl_;
  if (m.depth_on_device) {
    m.backend->read_view_depths(m.d, m.prev.depth);
    m.depth_on_device = false;
  }
  return m.prev.depth;
}

}  // namespace px
