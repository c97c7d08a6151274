// The JSON the commands write from the library's reports: report.json, bench's and eval's
// JSON and quality.json use the same keys, made here once; and --json [FILE], one meaning for
// every command that has it.
#pragma once

#include <optional>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "core/stage_timer.h"
#include "core/status.h"
#include "display/display.h"
#include "eval/evaluation.h"
#include "holes/holes.h"
#include "lod/lod.h"
#include "options.h"
#include "render/frame_renderer.h"
#include "source/frame_source.h"

namespace px::cli {

// What the JSON of every command that renders says of its run (report.json, bench's JSON):
// input, color (color_json), display, method, backend (backend_json), supersample, quality,
// guard_band.
nlohmann::json run_json(const FrameSource& source, const Display& d, const RenderSettings& s, Backend b);
// The colour used, the one asked for, and the up axis.
nlohmann::json color_json(const FrameSource& source);

// report.json's and bench's "stream": what a connected source received, or null for others:
// received, corrupt, dropped, latency_ms {median, p99}, bytes_per_point, and the rest of
// stream/subscriber.h's StreamStats.
nlohmann::json stream_json(const FrameSource& source);
// report.json's "accumulate": the voxel grid's state after the last frame (seconds, cell,
// voxels, frames, expired, evicted, memory_mb), or null without --accumulate.
nlohmann::json accumulation_json(const FramePlacer& placer);

// The JSON of the library's reports.
nlohmann::json stages_json(const StageTimer& t);
nlohmann::json holes_json(const HoleStats& h);
// tolerance, budget, builder, and (with a level of detail) its depth, chunks and levels.
nlohmann::json lod_json(const LodPolicy& lod, const std::optional<LodShape>& shape);
// ms, points, points_splatted, stages, holes (warping methods).
nlohmann::json frame_json(const FrameReport& r);
nlohmann::json display_json(const Display& d);
// quality.json: the display, the views, the ground truth, the level of detail and every case.
nlohmann::json evaluation_json(const Evaluation& e, const Display& d, const LodPolicy& lod, const std::string& input);
// Writes text (JSON, CSV) whole or not at all.
Status write_text(const std::string& path, const std::string& text);

// --json [FILE] (info, bench, compare: one meaning): the command's JSON written to FILE, or
// printed on stdout with no FILE or with -, in place of the summary.
struct JsonOut {
  std::string path;
  CLI::Option* option = nullptr;
  bool wanted() const { return option && option->count() > 0; }
  bool to_stdout() const { return wanted() && (path.empty() || path == "-"); }
};
void add_json_option(CLI::App* cmd, JsonOut& out, const std::string& what);
// Nothing unless wanted(); an error names the file.
Status write_json(const JsonOut& out, const nlohmann::json& j);
}  // namespace px::cli
