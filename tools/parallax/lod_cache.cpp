#include "lod_cache.h"

#include "io/cloud_io.h"
#include "source/frame_source.h"

namespace px::cli {

StatusOr<LargeScan> open_lod_cache(const std::string& dir, const InputArgs& input, const RenderOptions& render, const Display& d,
                                   const LodPolicy& lod, ProgressLine& progress) {
  if (!input.connect.endpoint.empty() || input.input.empty())
    return Status::error("--lod-cache " + dir + ": takes a still file (--input FILE.ply)");
  PX_ASSIGN_OR_RETURN(const FrameFiles files, frame_files(input.input));
  if (files.sequence || format_from_extension(input.input) != CloudFormat::Ply)
    return Status::error("--lod-cache " + dir + ": takes one binary PLY file, not " + input.input);
  if (!lod.enabled) return Status::error("--lod-cache needs the level of detail (--lod-tolerance above 0)");
  if (input.connect.accumulate_s) return Status::error("--lod-cache: not with --accumulate (a still file)");
  if (const ColorMode c = input.color.color; c != ColorMode::Auto && c != ColorMode::Rgb)
    return Status::error("--lod-cache builds out of core from a file's own colour (rgb), not --color " + std::string(color_mode_name(c)));
  if (render.radii_asked() && render.radii == RadiiPolicy::Knn)
    return Status::error("--lod-cache: not with --radii knn (the cache's levels make their radii from their cells)");
  if (render.lod_method != LodBuilderChoice::Auto)
    return Status::error("--lod-cache: not with --lod-method (the cache is built out of core by its own builder)");
  LargeScanOptions o;
  o.cache_dir = dir;
  o.fit = render.fit;
  o.policy = color_policy(input.color);
  o.tolerance_px = lod.view.tolerance_px;
  o.progress = [&](const std::string& pass, std::size_t done, std::size_t total) {
    progress("reading " + input.input + " (" + pass + ")", done, total);
  };
  StatusOr<LargeScan> scan = open_large_scan(input.input, d, o);
  if (!scan.ok()) return Status::error("--lod-cache: " + scan.status().message());
  return scan;
}

}  // namespace px::cli
