// The level-of-detail options render, eval and bench share.
#pragma once

#include <cstddef>
#include <string>

#include <CLI/CLI.hpp>

#include "render/frame_points.h"

namespace px::cli {

struct LodArgs {
  double tolerance = LodSettings{}.tolerance_px;  // 0: off (every point, every view)
  std::size_t budget = 0;
  std::string method = "auto";
};

void add_lod_options(CLI::App* cmd, LodArgs& args);
// animated: the points change every frame (auto picks the sort builder then).
LodOptions lod_options(const LodArgs& args, bool animated);

}  // namespace px::cli
