#include "scene_source.h"

#include <algorithm>
#include <filesystem>

#include <glob.h>

#include "cloud_io.h"
#include "scene/scene.h"

namespace px::cli {
namespace {

bool is_cloud_file(const std::filesystem::path& p) {
  const std::string e = p.extension().string();
  return e == ".ply" || e == ".drc" || e == ".pcd" || e == ".las";
}

}  // namespace

StatusOr<SceneSource> SceneSource::open(const std::string& input, std::size_t scene_points) {
  SceneSource s;
  if (scene_points != 0 && !input.empty())
    return Status::error("--scene-points is for the default scene only, not with --input " + input);
  s.scene_points_ = scene_points;
  if (input.empty()) return s;
  std::error_code ec;
  if (std::filesystem::is_directory(input, ec)) {
    for (const auto& e : std::filesystem::directory_iterator(input, ec))
      if (e.is_regular_file() && is_cloud_file(e.path())) s.files_.push_back(e.path().string());
    if (ec) return Status::error(input + ": cannot list the directory: " + ec.message());
    if (s.files_.empty()) return Status::error(input + ": the directory holds no .ply files");
  } else if (input.find_first_of("*?[") != std::string::npos) {
    glob_t g{};
    const int rc = ::glob(input.c_str(), 0, nullptr, &g);
    for (std::size_t i = 0; rc == 0 && i < g.gl_pathc; ++i) s.files_.push_back(g.gl_pathv[i]);
    globfree(&g);
    if (s.files_.empty()) return Status::error(input + ": no file matches the pattern");
  } else {
    s.files_.push_back(input);
    s.single_ = true;
    return s;
  }
  std::sort(s.files_.begin(), s.files_.end());
  return s;
}

StatusOr<PointCloud> SceneSource::frame(std::size_t f, StageTimer& timer) const {
  PointCloud cloud;
  if (files_.empty()) {
    const std::size_t n = scene_points_ ? scene_points_ : kDefaultScenePoints;
    cloud = timer.time("scene", [&] { return default_scene(double(f) / kFramesPerSecond, n); });
  } else {
    const std::string& path = files_[single_ ? 0 : f];
    StatusOr<LoadedCloud> loaded = timer.time("load", [&] { return read_cloud(path); });
    if (!loaded.ok()) return loaded.status();
    cloud = std::move(loaded).value().cloud;
  }
  timer.time("attributes", [&] { complete_attributes(cloud); });
  return cloud;
}

std::string SceneSource::describe() const {
  if (files_.empty())
    return scene_points_ && scene_points_ != kDefaultScenePoints
               ? "default scene, scaled to " + std::to_string(scene_points_) + " points"
               : "default scene";
  if (single_) return files_[0];
  return std::to_string(files_.size()) + " files from " + files_.front();
}

void add_scene_points_option(CLI::App* cmd, std::size_t& scene_points) {
  cmd->add_option("--scene-points", scene_points,
                  "The default scene with N points (every part sampled more or less densely; default " +
                      std::to_string(kDefaultScenePoints) + "); not with --input")
      ->check(CLI::Range(kMinScenePoints, kMaxScenePoints));
}

}  // namespace px::cli
