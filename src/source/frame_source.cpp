#include "source/frame_source.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <glob.h>

#include "io/cloud_io.h"
#include "io/copc.h"
#include "io/file_io.h"
#include "io/http_file.h"
#include "lod/lod_view.h"

namespace px {
namespace {

class DefaultSceneSource final : public FrameSource {
 public:
  DefaultSceneSource(std::size_t points, const ColorPolicy& policy)
      : FrameSource(policy), points_(points ? points : kDefaultScenePoints) {}
  std::size_t frame_count() const override { return 0; }
  bool animated() const override { return true; }
  std::string describe() const override {
    return points_ != kDefaultScenePoints ? "default scene, scaled to " + std::to_string(points_) + " points" : "default scene";
  }
  StatusOr<PointCloud> load(std::size_t f, StageTimer& timer) override {
    PointCloud cloud = timer.time("scene", [&] {  // the first frame makes the shapes, every frame moves them
      if (!scene_) scene_.emplace(points_);
      scene_->at(double(f) / kFramesPerSecond, spare_);
      return std::move(spare_);
    });
    PX_RETURN_IF_ERROR(complete(cloud, "the default scene", timer));
    return cloud;
  }
  void recycle(PointCloud&& spent) override { spare_ = std::move(spent); }
  const DefaultScene* scene() const override { return scene_ ? &*scene_ : nullptr; }

 private:
  std::size_t points_;
  std::optional<DefaultScene> scene_;
  PointCloud spare_;  // the buffers of a frame handed back
};

// One file (still) or an ordered list of files (one a frame, looping).
class FileSource final : public FrameSource {
 public:
  FileSource(std::vector<std::string> files, bool still, const ColorPolicy& policy)
      : FrameSource(policy), files_(std::move(files)), still_(still) {}
  std::size_t frame_count() const override { return still_ ? 0 : files_.size(); }
  bool animated() const override { return !still_; }
  std::string describe() const override {
    return still_ ? files_[0] : std::to_string(files_.size()) + " files from " + files_.front();
  }
  void show_on(const Display& d, FitMode fit, double tolerance_px) override {
    if (still_) shown_ = Shown{d, fit, tolerance_px};
  }
  std::optional<CopcReadStats> copc_read() const override { return copc_; }
  const CopcNodesRead* copc_nodes() const override { return copc_nodes_ ? &*copc_nodes_ : nullptr; }
  std::optional<std::pair<std::array<double, 3>, std::array<double, 3>>> placement_bounds() const override { return bounds_; }

  StatusOr<PointCloud> load(std::size_t f, StageTimer& timer) override {
    const std::string& path = files_[still_ ? 0 : f % files_.size()];
    if (shown_) {
      StatusOr<std::optional<PointCloud>> copc = timer.time("load", [&] { return load_copc_shown(path); });
      if (!copc.ok()) return copc.status();
      if (copc.value()) {
        PointCloud cloud = std::move(*copc.value());
        PX_RETURN_IF_ERROR(complete(cloud, path, timer));
        return cloud;
      }
    }
    StatusOr<LoadedCloud> loaded =
        timer.time("load", [&] { return read_cloud(path, progress_of(progress_, "reading " + path)); });
    if (!loaded.ok()) return loaded.status();
    PointCloud cloud = std::move(loaded).value().cloud;
    PX_RETURN_IF_ERROR(complete(cloud, path, timer));
    return cloud;
  }

 private:
  // A COPC file's nodes that the display shows (nullopt: not a COPC file).
  StatusOr<std::optional<PointCloud>> load_copc_shown(const std::string& path) {
    if (format_from_extension(path) != CloudFormat::Las) return std::optional<PointCloud>();
    // A remote file is read by range requests: only the pages and nodes the display shows travel.
    const Axis up = color_policy().up.value_or(Axis::Z);  // LAS is Z-up
    PX_ASSIGN_OR_RETURN(std::optional<CopcShown> copc,
                        read_copc_shown(path, shown_->display, shown_->fit, up, shown_->tolerance_px));
    if (!copc) return std::optional<PointCloud>();
    CopcShown& shown = *copc;
    const bool remote = shown.stats.file_bytes > 0;
    copc_ = shown.stats;
    copc_nodes_ = CopcNodesRead{std::move(shown.nodes), shown.info, up};
    // Placed by the header's bounds, the whole file's, where they are a box (else the points').
    bool box = true;
    for (int k = 0; k < 3; ++k)
      box = box && std::isfinite(shown.min[k]) && std::isfinite(shown.max[k]) && shown.min[k] <= shown.max[k];
    if (box) bounds_ = turned_bounds(shown.min, shown.max, up);
    const CopcReadStats& s = shown.stats;
    if (progress_)
      progress_(
          "reading " + path + " (COPC: " + std::to_string(s.nodes_read) + " of " + std::to_string(s.nodes) + " nodes, " +
              std::to_string(s.points_read) + " of " + std::to_string(s.points) + " points" +
              (remote ? ", " + std::to_string(s.bytes_fetched) + " of " + std::to_string(s.file_bytes) + " bytes fetched" : "") +
              ")",
          s.points_read, s.points_read);
    return std::optional<PointCloud>(std::move(shown.cloud));
  }

  struct Shown {
    Display display;
    FitMode fit;
    double tolerance_px;
  };
  std::vector<std::string> files_;
  bool still_;
  std::optional<Shown> shown_;
  std::optional<CopcReadStats> copc_;
  std::optional<CopcNodesRead> copc_nodes_;
  std::optional<std::pair<std::array<double, 3>, std::array<double, 3>>> bounds_;
};

// The voxel edge of an accumulation: the display's finest useful cell, or the frame's median
// splat radius (about its point spacing) where that is coarser, since a cell finer than the
// points holds one point each and an OpenVDB leaf (8 x 8 x 8 voxels, 2 KiB) little more.
float accumulation_cell(const PointCloud& frame, const Display& d) {
  const float finest = finest_useful_cell(frame, d, kLodTolerancePx);
  if (frame.radius.empty()) return finest;
  std::vector<float> r(frame.radius);
  std::nth_element(r.begin(), r.begin() + std::ptrdiff_t(r.size() / 2), r.end());
  return std::max(finest, r[r.size() / 2]);
}

// Whether a still COPC file's level of detail is made from its nodes: always (file), never
// (build), or where its points have radii (auto: k-NN radii, which the levels keep).
bool copc_file_levels(CopcLevelsUse use, const PointCloud& placed) {
  return use == CopcLevelsUse::File || (use == CopcLevelsUse::Auto && placed.radius.size() == placed.size());
}

}  // namespace

StatusOr<ReadyFrame> make_ready_frame(PointCloud cloud, const FrameRecipe& recipe, const CopcNodesRead* nodes) {
  ReadyFrame r;
  StageTimer& timer = r.stages;
  // As FrameSource::complete colours a load.
  StatusOr<ColorUse> use = timer.time("attributes", [&] { return apply_color_policy(cloud, recipe.color); });
  if (!use.ok()) return use.status();
  release_lidar_columns(cloud);
  // As FramePlacer places a still frame and gives it its radii.
  timer.time("fit", [&] { apply_placement(cloud, recipe.placement); });
  if (recipe.defer_radii_px && cloud.radius.size() != cloud.size())
    timer.time("radii", [&] {
      if (needs_point_radii(cloud, recipe.display, *recipe.defer_radii_px)) complete_attributes(cloud);
    });
  // As FramePlacer makes a COPC file's levels from its nodes, else as FramePoints builds a
  // level of detail (also for points that do not add up to the nodes').
  if (recipe.lod.enabled && cloud.size() > 0 && nodes && copc_file_levels(recipe.copc_levels, cloud)) {
    StatusOr<Lod> lod = timer.time("lod", [&] { return lod_from_copc(cloud, *nodes, recipe.placement); });
    if (lod.ok()) r.lod = std::move(lod).value();
  }
  if (recipe.lod.enabled && cloud.size() > 0 && !r.lod)
    timer.time("lod", [&] { r.lod.emplace(build_lod(cloud, lod_build_options(cloud, recipe.display, recipe.lod))); });
  r.cloud = std::move(cloud);
  return r;
}

Status FrameSource::complete(PointCloud& cloud, const std::string& what, StageTimer& timer) {
  StatusOr<ColorUse> use = timer.time("attributes", [&] { return apply_color_policy(cloud, policy_); });
  if (!use.ok()) return Status::error(what + ": " + use.status().message());
  color_use_ = use.value();
  release_lidar_columns(cloud);  // used by the policy; no consumer of a frame reads them (core/point_cloud.h)
  return ok_status();
}

StatusOr<std::unique_ptr<FrameSource>> open_frame_source(const std::string& input, std::size_t scene_points,
                                                         const ColorPolicy& policy) {
  if (scene_points != 0 && !input.empty()) return Status::error("a point count is for the default scene only, not for " + input);
  if (input.empty()) return std::unique_ptr<FrameSource>(std::make_unique<DefaultSceneSource>(scene_points, policy));
  PX_ASSIGN_OR_RETURN(FrameFiles f, frame_files(input));
  return std::unique_ptr<FrameSource>(std::make_unique<FileSource>(std::move(f.files), !f.sequence, policy));
}

StatusOr<FrameFiles> frame_files(const std::string& input) {
  std::vector<std::string> files;
  std::error_code ec;
  if (is_http_url(input)) return FrameFiles{{input}, false};  // one remote file (a '?' in it is the URL's)
  if (std::filesystem::is_directory(input, ec)) {
    for (const auto& e : std::filesystem::directory_iterator(input, ec))
      if (e.is_regular_file() && format_from_extension(e.path().string())) files.push_back(e.path().string());
    if (ec) return Status::error(input + ": cannot list the directory: " + ec.message());
    if (files.empty()) return Status::error(input + ": the directory holds no point-cloud files (" + cloud_extensions() + ")");
  } else if (input.find_first_of("*?[") != std::string::npos) {
    glob_t g{};
    const int rc = ::glob(input.c_str(), 0, nullptr, &g);
    for (std::size_t i = 0; rc == 0 && i < g.gl_pathc; ++i) files.push_back(g.gl_pathv[i]);
    globfree(&g);
    if (files.empty()) return Status::error(input + ": no file matches the pattern");
  } else {
    return FrameFiles{{input}, false};
  }
  std::sort(files.begin(), files.end());
  return FrameFiles{std::move(files), true};
}

StatusOr<std::size_t> frames_to_render(const FrameSource& source, std::size_t first, std::size_t requested) {
  const std::size_t count = source.frame_count();
  const std::size_t frames = requested > 0 ? requested : count > first ? count - first : 1;
  if (count > 0 && first + frames > count)
    return Status::error(std::to_string(frames) + " frames from frame " + std::to_string(first) + ": the sequence has only " +
                         std::to_string(count) + " files");
  return frames;
}

FramePlacer::FramePlacer(FrameSource& source, const Display& d, FitMode fit, std::optional<double> turn_deg)
    : source_(source), display_(d), fit_(fit), turn_deg_(turn_deg) {}

FramePlacer::FramePlacer(FrameSource& source, const Display& d, const PlacerSettings& settings)
    : FramePlacer(source, d, settings.fit, settings.turn_deg) {
  if (settings.defer_radii_px) defer_radii(*settings.defer_radii_px);
  if (settings.lod && settings.lod->enabled && !settings.turn_deg) lod_ = settings.lod;
  copc_levels_ = settings.turn_deg ? CopcLevelsUse::Build : settings.copc_levels;
  if (settings.show_tolerance_px && !settings.turn_deg) source.show_on(d, settings.fit, *settings.show_tolerance_px);
}

void FramePlacer::defer_radii(double lod_tolerance_px) {
  PX_ASSERT(lod_tolerance_px > 0);
  defer_tolerance_ = lod_tolerance_px;
  ColorPolicy p = source_.color_policy();
  p.radius = false;
  source_.set_color_policy(p);
}

void FramePlacer::set_lod(const std::optional<LodPolicy>& lod) {
  lod_ = lod && lod->enabled && !turn_deg_ ? lod : std::nullopt;
  if (ready_) {
    ready_.reset();
    placed_ = false;  // (the next frame places again and hands the source the new recipe)
  } else if (placed_ && lod_ && !source_.animated()) {
    // Placed already: the source makes its next points by the new level of detail (a COPC
    // loader also reads the nodes its tolerance chooses: source/copc_loader.h).
    source_.prepare_ahead(FrameRecipe{display_, placement_, source_.color_policy(), defer_tolerance_, *lod_});
  }
}

std::optional<Lod> FramePlacer::take_file_lod() {
  std::optional<Lod> lod = std::move(file_lod_);
  file_lod_.reset();
  if (lod) frame_.lod = nullptr;
  return lod;
}

std::optional<AccumulatorStats> FramePlacer::accumulation_stats() const {
  if (!accumulator_) return std::nullopt;
  return accumulator_->stats();
}

StatusOr<PlacedFrame*> FramePlacer::frame(std::size_t f) {
  frame_.stages.clear();
  frame_.lod = nullptr;
  frame_.motion.reset();
  StageTimer& timer = frame_.stages;
  const bool still = !source_.animated();
  if (move_on_device_ && placed_ && !still && !source_.accumulation() && source_.scene() && unmoved_.size() > 0) {
    // The default scene to be moved where its points are: the first frame placed, and the time.
    frame_.motion = SceneMotion{source_.scene(), source_.time_s(f), placement_};
    frame_.cloud = &unmoved_;
    frame_.changed = true;
    return &frame_;
  }
  if (still && placed_ && source_.updated()) {  // newer points (FrameSource::posed)
    if (std::shared_ptr<const ReadyFrame> ready = lod_ ? source_.take_ready() : nullptr) {
      // Made ready on the source's thread (placed, radii, level of detail): swapped in.
      timer.time("swap", [&] {
        ready_.swap(ready);
        still_ = PointCloud{};
      });
      ready.reset();  // (the set before: its points and level of detail freed here)
      dropped_ = ready_->cloud.dropped;
      frame_.cloud = &ready_->cloud;
      frame_.lod = ready_->lod ? &*ready_->lod : nullptr;
      frame_.changed = true;
      return &frame_;
    }
    placed_ = false;  // loaded and placed again, here
    ready_.reset();
  }
  if (!placed_ || !still) {
    if (!still) source_.recycle(std::move(cloud_));  // the frame handed out last time is done with
    StatusOr<PointCloud> loaded = source_.load(f, timer);
    if (!loaded.ok()) return loaded.status();
    PointCloud& cloud = still ? still_ : cloud_;
    cloud = std::move(loaded).value();
    if (!placed_) {
      // Placed by the source's frame 0, whatever frame comes first.
      if (const auto b = source_.placement_bounds(); b && still) {
        placement_ = compute_placement(b->first, b->second, display_, fit_);
        file_origin_ = cloud.origin;
      } else if (f == 0 || still) {
        placement_ = compute_placement(cloud, display_, fit_);
        file_origin_ = cloud.origin;
      } else {
        StageTimer unused;
        StatusOr<PointCloud> zero = source_.load(0, unused);
        if (!zero.ok()) return zero.status();
        placement_ = compute_placement(zero.value(), display_, fit_);
        file_origin_ = zero.value().origin;
      }
      placed_ = true;
      // A source whose points follow the pose makes its next ones ready as this frame's are made.
      if (still && lod_)
        source_.prepare_ahead(FrameRecipe{display_, placement_, source_.color_policy(), defer_tolerance_, *lod_, copc_levels_});
    }
    dropped_ = cloud.dropped;
    timer.time("fit", [&] { apply_placement(cloud, placement_); });
    if (defer_tolerance_ && cloud.radius.size() != cloud.size())
      timer.time("radii", [&] {
        if (needs_point_radii(cloud, display_, *defer_tolerance_)) complete_attributes(cloud);
      });
    file_lod_.reset();
    if (still && copc_file_levels(copc_levels_, cloud) && source_.copc_nodes() && cloud.size() > 0) {
      // The COPC file's own levels (a cloud whose points do not add up to its nodes' is built).
      StatusOr<Lod> lod = timer.time("lod", [&] { return lod_from_copc(cloud, *source_.copc_nodes(), placement_); });
      if (lod.ok()) file_lod_ = std::move(lod).value();
    }
    frame_.changed = true;
    if (move_on_device_ && !still && source_.scene() && unmoved_.size() == 0 && source_.color_use().mode == ColorMode::Rgb &&
        source_.color_use().up == Axis::Y && cloud.radius.size() == cloud.size())
      unmoved_ = cloud;  // (copied once: the later frames' still coordinates, radii and colours)
    if (!still && source_.accumulation() && (accumulator_ || cloud.size() > 0)) {  // the cell needs points
      const AccumulateOptions& a = *source_.accumulation();
      timer.time("accumulate", [&] {
        if (!accumulator_) {
          const float cell = a.cell > 0 ? a.cell : accumulation_cell(cloud, display_);
          accumulator_ = std::make_unique<VoxelAccumulator>(cell, a.seconds, a.max_voxels);
        }
        accumulator_->add(cloud, source_.time_s(f));
        accumulator_->extract(accumulated_);
      });
      frame_.cloud = &accumulated_;
      return &frame_;
    }
  } else {
    frame_.changed = false;
  }
  frame_.cloud = !still ? &cloud_ : ready_ ? &ready_->cloud : &still_;
  frame_.lod = ready_ && ready_->lod ? &*ready_->lod : file_lod_ ? &*file_lod_ : nullptr;
  if (still && turn_deg_ && move_on_device_ && !ready_ && !file_lod_ && still_.size() > 0 && still_.radius.size() == still_.size()) {
    // The still cloud to be turned where its points are: it, and the angle.
    frame_.motion = SceneMotion{nullptr, 0, placement_, &still_, *turn_deg_ * double(f)};
    frame_.lod = nullptr;
    frame_.changed = true;
    return &frame_;
  }
  if (still && turn_deg_) {
    timer.time("motion", [&] { turn_about_vertical(still_, *turn_deg_ * double(f), cloud_); });
    frame_.cloud = &cloud_;
    frame_.changed = true;
  }
  return &frame_;
}

}  // namespace px
