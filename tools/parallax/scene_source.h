// Where a command's points come from: the default scene (animated), one file (static), or
// an ordered sequence of files (a directory of point-cloud files or a glob, one per frame).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/point_cloud.h"
#include "core/stage_timer.h"
#include "core/status.h"

namespace px::cli {

class SceneSource {
 public:
  // input: "" for the default scene, a file, a directory or a glob pattern. scene_points:
  // the default scene with this many points (0: its own 1,008,000); an error with an
  // input, which has its own points.
  static StatusOr<SceneSource> open(const std::string& input, std::size_t scene_points = 0);

  // Frames available: 0 when unbounded (the default scene animates), else the file count.
  std::size_t frame_count() const { return files_.empty() ? 0 : (single_ ? 0 : files_.size()); }
  bool animated() const { return files_.empty() || !single_; }

  // Frame f (time f / 30 s for the default scene; file f of a sequence; the file itself for
  // a single file), loaded, with radius and colour completed. Timed as "scene"/"load" and
  // "attributes".
  StatusOr<PointCloud> frame(std::size_t f, StageTimer& timer) const;
  std::string describe() const;

  static constexpr double kFramesPerSecond = 30.0;

 private:
  std::vector<std::string> files_;
  bool single_ = false;
  std::size_t scene_points_ = 0;
};

// --scene-points N, for the commands that take --input (render, eval, bench).
inline constexpr std::size_t kMinScenePoints = 1000, kMaxScenePoints = 50000000;
void add_scene_points_option(CLI::App* cmd, std::size_t& scene_points);

}  // namespace px::cli
