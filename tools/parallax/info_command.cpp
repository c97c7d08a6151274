// parallax info: what a point-cloud file holds, without rendering it.
#include <cstdio>
#include <utility>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "io/cloud_io.h"
#include "scene/color.h"

namespace px::cli {
namespace {

struct InfoArgs {
  std::string file;
  JsonOut json;
};

int run_info(InfoArgs args) {
  // The old spelling, info --json FILE: the file, printed.
  if (args.file.empty() && args.json.wanted() && !args.json.to_stdout()) args.file = std::exchange(args.json.path, std::string());
  if (args.file.empty()) return fail("info: FILE, the point cloud to describe, is required");
  StatusOr<LoadedCloud> loaded = read_cloud(args.file);
  if (!loaded.ok()) return fail(loaded.status().message());
  const PointCloud& c = loaded.value().cloud;
  const char* format = format_name(loaded.value().format);
  const Bounds b = bounds(c);
  // The bounding box in the file's own coordinates: origin + offsets, in double.
  std::array<double, 3> lo, hi;
  for (int k = 0; k < 3; ++k) {
    lo[k] = c.origin[k] + double(b.min[k]);
    hi[k] = c.origin[k] + double(b.max[k]);
  }
  if (args.json.wanted()) {
    nlohmann::json j;
    j["file"] = args.file;
    j["format"] = format;
    j["points"] = c.size();
    j["dropped"] = c.dropped;
    j["has_color"] = c.has_file_color;
    j["color"] = describe_color_channel(c);
    j["intensity"] = describe_intensity_channel(c);
    j["up"] = axis_name(c.up);
    j["auto_color"] = color_mode_name(choose_color(c, ColorMode::Auto).value());
    j["bbox_min"] = lo;
    j["bbox_max"] = hi;
    j["origin"] = c.origin;
    if (const Status s = write_json(args.json, j); !s.ok()) return fail(s.message());
    return 0;
  }
  std::printf("%s: %s, %zu points (%zu dropped as NaN or infinite), %s\n", args.file.c_str(), format, c.size(), c.dropped,
              c.has_file_color ? "with colour" : "no colour");
  std::printf("  bbox min  %.6f %.6f %.6f\n  bbox max  %.6f %.6f %.6f\n  origin    %.6f %.6f %.6f\n", lo[0], lo[1], lo[2],
              hi[0], hi[1], hi[2], c.origin[0], c.origin[1], c.origin[2]);
  std::printf("  colour    %s\n  intensity %s\n  up        %s (--up auto)\n  --color auto colours it by %s\n",
              describe_color_channel(c).c_str(), describe_intensity_channel(c).c_str(), axis_name(c.up),
              color_mode_name(choose_color(c, ColorMode::Auto).value()));
  return 0;
}

}  // namespace

Run add_info(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand("info", "Describe a point-cloud file: format, points, colour, bounding box, origin");
  cmd->add_option("FILE", args->file, "Point cloud (PLY, Draco .drc, PCD, LAS, OpenVDB .vdb)");
  add_json_option(cmd, args->json,
                  "what it holds (format, points, has_color, color, intensity, up, auto_color, bbox_min, bbox_max, origin, dropped)");
  return [args] { return run_info(*args); };
}

}  // namespace px::cli
