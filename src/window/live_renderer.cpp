#include "window/live_renderer.h"

#include <chrono>
#include <cmath>
#include <utility>

namespace px {

PointPose point_pose(const ViewPose& pose, const std::array<double, 3>& c) {
  PointPose p;
  if (pose.identity()) return p;  // exactly, for the unposed frames' pixels
  const double cy = std::cos(pose.yaw_deg * M_PI / 180), sy = std::sin(pose.yaw_deg * M_PI / 180);
  const double cp = std::cos(pose.pitch_deg * M_PI / 180), sp = std::sin(pose.pitch_deg * M_PI / 180);
  // R = pitch about X after yaw about Y: x' = cy x + sy z, z1 = -sy x + cy z; y' = cp y - sp z1, z' = sp y + cp z1.
  p.r = {cy, 0, sy, sp * sy, cp, -sp * cy, -cp * sy, sp, cp * cy};
  // About the centre, then moved: R (x - c) + c + offset.
  const std::array<double, 3> rc = p.apply(c[0], c[1], c[2]);
  for (int k = 0; k < 3; ++k) p.t[std::size_t(k)] = c[std::size_t(k)] - rc[std::size_t(k)] + pose.offset[std::size_t(k)];
  p.splat_scale = pose.splat_scale;
  return p;
}

LiveRenderer::LiveRenderer(FrameSource& source, const Display& d, const PlacerSettings& placer, const RenderSettings& settings,
                           std::size_t max_frames, BackendFactory backend, bool host_eia)
    : source_(source), display_(d), placer_(placer), max_frames_(max_frames), backend_(std::move(backend)), settings_(settings),
      color_mode_(source.color_policy().mode), host_eia_(host_eia) {
  // A source whose points follow the pose makes them ready for this level of detail on its own
  // thread (FramePlacer: PlacerSettings::lod); the frame that takes them swaps them in.
  if (settings.lod.enabled) placer_.lod = settings.lod;
  thread_ = std::thread([this] { run(); });
}

LiveRenderer::~LiveRenderer() { stop(); }

void LiveRenderer::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void LiveRenderer::set_pose(const ViewPose& pose) {
  std::lock_guard lock(mutex_);
  pose_ = pose;
}

void LiveRenderer::set_host_eia(bool host) { host_eia_ = host; }

void LiveRenderer::set_settings(const RenderSettings& settings) {
  std::lock_guard lock(mutex_);
  settings_ = settings;
  ++settings_serial_;
}

RenderSettings LiveRenderer::settings() const {
  std::lock_guard lock(mutex_);
  return settings_;
}

void LiveRenderer::set_color_mode(ColorMode mode) {
  std::lock_guard lock(mutex_);
  color_mode_ = mode;
  ++color_serial_;
}

ColorMode LiveRenderer::color_mode() const {
  std::lock_guard lock(mutex_);
  return color_mode_;
}

std::string LiveRenderer::take_notice() {
  std::lock_guard lock(mutex_);
  return std::exchange(notice_, std::string());
}

bool LiveRenderer::newest(LiveFrame& out) const {
  std::lock_guard lock(mutex_);
  if (newest_.serial <= out.serial) return false;
  out = newest_;
  return true;
}

Status LiveRenderer::error() const {
  std::lock_guard lock(mutex_);
  return error_;
}

void LiveRenderer::run() {
  auto placer = std::make_unique<FramePlacer>(source_, display_, placer_);
  std::unique_ptr<FrameRenderer> renderer;
  const FrameBackend* backend = nullptr;  // renderer's (null: the CPU)
  std::size_t serial = 0, used_settings = SIZE_MAX, used_color = 0;
  ColorPolicy good_color = source_.color_policy();
  std::array<double, 3> centre{0, 0, 0};  // the still cloud's bounding-box centre, which the pose turns about
  PointPose told;                          // the pose the source was last told (FrameSource::posed)
  const PointCloud* centred = nullptr;     // the unmoved frame centre was taken from (PlacedFrame::motion)
  LiveFrame frame;
  for (std::size_t f = 0; !stop_ && (max_frames_ == 0 || f < max_frames_); ++f) {
    const auto t0 = std::chrono::steady_clock::now();
    RenderSettings settings;
    ViewPose pose;
    std::size_t settings_serial, color_serial;
    ColorMode color_mode;
    {
      std::lock_guard lock(mutex_);
      settings = settings_;
      pose = pose_;
      settings_serial = settings_serial_;
      color_serial = color_serial_;
      color_mode = color_mode_;
    }
    bool fresh = false;
    if (color_serial != used_color) {  // reload and re-place: the colours are made by the source
      used_color = color_serial;
      ColorPolicy p = good_color;
      p.mode = color_mode;
      source_.set_color_policy(p);
      placer = std::make_unique<FramePlacer>(source_, display_, placer_);
      renderer.reset();
    }
    if (!renderer || settings_serial != used_settings) {  // (the source's colours reloaded too)
      renderer.reset();  // (its device buffers go before the next backend's are made)
      placer_.lod = settings.lod.enabled ? std::optional<LodPolicy>(settings.lod) : std::nullopt;
      placer->set_lod(placer_.lod);  // (points made ready by the last level of detail: made again here)
      std::unique_ptr<FrameBackend> made_backend;
      if (backend_) {
        StatusOr<std::unique_ptr<FrameBackend>> made = backend_(settings);
        if (!made.ok()) {
          std::lock_guard lock(mutex_);
          error_ = made.status();
          break;
        }
        made_backend = std::move(made).value();
      }
      backend = made_backend.get();
      renderer = std::make_unique<FrameRenderer>(display_, settings, false, std::move(made_backend));
      used_settings = settings_serial;
      fresh = true;
    }
    // The default scene moved where the backend renders, where it can (FrameRenderer::
    // moves_scene_on_device: the GL backend with PARALLAX_GL_GPU_LOD=1): frames from the
    // second on come unmoved with their time (PlacedFrame::motion), as bench and render have them.
    placer->move_on_device(renderer->moves_scene_on_device());
    StatusOr<PlacedFrame*> got = placer->frame(f);
    if (!got.ok() && source_.color_policy().mode != good_color.mode) {  // that colour is not there: keep the last
      source_.set_color_policy(good_color);
      placer = std::make_unique<FramePlacer>(source_, display_, placer_);
      std::lock_guard lock(mutex_);
      notice_ = got.status().message() + "; colour stays " + color_mode_name(good_color.mode);
      color_mode_ = good_color.mode;
      --f;
      continue;
    }
    if (!got.ok()) {
      std::lock_guard lock(mutex_);
      error_ = got.status();
      break;
    }
    good_color = source_.color_policy();
    const PlacedFrame& pf = *got.value();
    const bool changed = pf.changed || fresh;
    if (const auto box = source_.placement_bounds(); changed && box) {  // the whole file's, whatever part is loaded
      const Placement& p = placer->placement();
      for (std::size_t k = 0; k < 3; ++k) centre[k] = (0.5 * (box->first[k] + box->second[k]) - p.centre[k]) * p.scale;
    } else if (changed && pf.cloud->size() > 0 && !(pf.motion && pf.cloud == centred)) {
      // (a frame moved on the device stands on the first frame placed, whose centre is taken
      // once: the pose turns about it, not about the moved points', which only the device has)
      const Bounds b = bounds(*pf.cloud);
      for (int k = 0; k < 3; ++k) centre[std::size_t(k)] = 0.5 * (double(b.min[std::size_t(k)]) + b.max[std::size_t(k)]);
      centred = pf.motion ? pf.cloud : nullptr;
    }
    const PointPose posed = point_pose(pose, centre);
    // A source whose points follow the pose reads under it on a thread of its own (nothing
    // waits here); a later frame's placer swaps in its newer points, placed and given their
    // radii and level of detail on that thread (changed; pf.lod).
    if (posed != told) {
      placer->posed(posed);
      told = posed;
    }
    if (std::string n = source_.take_notice(); !n.empty()) {
      std::lock_guard lock(mutex_);
      notice_ = std::move(n);
    }
    // The pose moves the camera: a still cloud keeps its level of detail.
    frame.device_eia.reset();  // (a frame before newest_'s: its buffer free for the backend)
    // Points made ready off this thread come with their level of detail: swapped in, not built.
    const FrameReport& r = pf.lod ? renderer->render(*pf.lod, pf.cloud->size(), &pf.stages, posed)
                                  : renderer->render(*pf.cloud, changed, &pf.stages, posed, pf.motion ? &*pf.motion : nullptr);
    frame.serial = ++serial;
    if (backend && !host_eia_) frame.device_eia = backend->shared_eia();
    if (frame.device_eia) frame.eia = Image<Rgba8>();  // nothing read back
    else frame.eia = renderer->eia();
    frame.references.clear();
    for (const ReferenceView& ref : renderer->references()) {
      Image<Rgba8> img(ref.image.length, ref.image.lines);
      std::copy(ref.image.color.begin(), ref.image.color.end(), img.data.begin());
      frame.references.push_back(std::move(img));
    }
    frame.report = r;
    frame.report.lod = nullptr;  // the renderer's, not the copy's to keep
    frame.method = settings.method;
    frame.copc = source_.copc_read();
    frame.frame_ms = ms_since(t0);
    std::lock_guard lock(mutex_);
    std::swap(newest_, frame);
  }
  finished_ = true;
}

}  // namespace px
