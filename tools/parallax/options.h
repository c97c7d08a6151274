// What the commands share: their common options (the input, the display, the method, the
// level of detail), one-line errors, progress on a terminal, and the JSON they write from the
// library's reports (report.json, bench's and eval's JSON use the same keys).
#pragma once

#include <chrono>
#include <cstddef>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "core/stage_timer.h"
#include "core/status.h"
#include "display/display.h"
#include "eval/evaluation.h"
#include "holes/holes.h"
#include "lod/lod.h"
#include "render/frame_renderer.h"
#include "source/frame_source.h"
#include "viewer/preview.h"

namespace px::cli {

// Prints "parallax: <message>" on one line to stderr and returns the exit code 1.
int fail(const std::string& message);
// lhs = the value of a StatusOr expression, or return fail(its message) from the command.
#define PX_ASSIGN_OR_FAIL(lhs, expr) PX_ASSIGN_OR_FAIL_IMPL_(PX_CONCAT_(px_or_fail_, __LINE__), lhs, expr)
#define PX_ASSIGN_OR_FAIL_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                              \
  if (!tmp.ok()) return ::px::cli::fail(tmp.status().message()); \
  lhs = std::move(tmp).value()

// --color and --up: the source's colour policy (scene/color.h), added by add_input_options.
struct ColorArgs {
  std::string color = "auto";  // auto, rgb, elevation, intensity, normal
  std::string up = "auto";     // auto (the format's: z for LAS, else y), x, y, z
};
void add_color_options(CLI::App* cmd, ColorArgs& args);
StatusOr<ColorPolicy> color_policy(const ColorArgs& args);
// {"mode": the mode used (auto resolved), "requested": --color, "up": the axis turned to y},
// of the source's last frame: report.json, bench's JSON and quality.json.
nlohmann::json color_json(const FrameSource& source);

// --connect, --connect-timeout, --max-frame-mb, --curve-keys and --accumulate (render, bench,
// view): frames from a stream (docs/streaming.md) instead of --input, and what recent ones saw kept.
struct ConnectArgs {
  std::string endpoint;        // empty: not connected
  double timeout_s = 10;
  double max_frame_mb = 256;
  std::string curve_keys;      // a client's key folder (DIR/NAME of keygen); empty: plaintext
  std::optional<double> accumulate_s;  // --accumulate (any moving source, not only a stream)
};
void add_connect_options(CLI::App* cmd, ConnectArgs& args);
// --curve-keys DIR, the server's (serve) or a client's (add_connect_options) key folder
// (stream/curve_keys.h); help says which.
void add_curve_keys_option(CLI::App* cmd, std::string& dir, const std::string& help);

// --input and --scene-points (render, eval, bench), and the colour options.
struct InputArgs {
  std::string input;             // empty: the default scene
  std::size_t scene_points = 0;  // the default scene's size; 0: its own
  ColorArgs color;
  ConnectArgs connect;           // set by add_connect_options, where a command has them
};
void add_input_options(CLI::App* cmd, InputArgs& args, const std::string& input_help);
// The default scene, a file, a sequence, or (--connect) the stream.
StatusOr<std::unique_ptr<FrameSource>> open_source(const InputArgs& args);
// report.json's and bench's "stream": what a connected source received, or null for others:
// received, corrupt, dropped, latency_ms {median, p99}, bytes_per_point, and the rest of
// stream/subscriber.h's StreamStats.
nlohmann::json stream_json(const FrameSource& source);
// report.json's "accumulate": the voxel grid's state after the last frame (seconds, cell,
// voxels, frames, expired, evicted, memory_mb), or null without --accumulate.
nlohmann::json accumulation_json(const FramePlacer& placer);

// --display paper|FILE.
void add_display_option(CLI::App* cmd, std::string& display);
// A method's name; the error names the option ("--method magic: unknown method (available: ...)").
StatusOr<Method> method_option(const std::string& option, const std::string& name);
// --backend cpu|gl (render, bench, eval): where the frame's stages run (docs/gpu.md).
void add_backend_option(CLI::App* cmd, std::string& backend);
// A frame renderer's backend for `method` on backend `name`, frames of d at supersample S:
// null for cpu (which never touches GL); for gl, the GL context (made on the first call, on
// this thread, kept for the process) and the shaders compiled, or one line saying what is
// missing, or that the display's buffers exceed the driver's limits.
StatusOr<std::unique_ptr<FrameBackend>> make_backend(const std::string& name, Method method, const Display& d, int supersample);
// {"name": "cpu"}, or for gl also the renderer, version, EGL platform, whether the splat
// uses 64-bit atomics and how its stages are timed ("stage_clock"): report.json, bench's JSON
// and quality.json. After make_backend.
nlohmann::json backend_json(const std::string& name);

// --quality auto|high|fast (render_settings.h WarpQuality) into value; quality_of reads it
// back: auto is the live setting, fast on the cpu backend, high on gl (its accurate one; an
// explicit fast runs the area warp there too).
void add_quality_option(CLI::App* cmd, std::string& value);
WarpQuality quality_of(const std::string& value, const std::string& backend);
// --guard-band on|off (RenderSettings::guard_band) into value.
void add_guard_band_option(CLI::App* cmd, std::string& value);

// "A,B" (A the column from the left, B the row from the top) within the display's grid.
std::optional<ViewId> parse_view(const std::string& s, const Display& d);

// The non-empty items of a comma-separated option value, each a number (whole, with
// integers) in [lo, hi] (lo excluded with open_lo); an error "OPTION ITEM: expected WHAT".
StatusOr<std::vector<double>> number_list(const std::string& option, const std::string& value, double lo, double hi,
                                          bool integers, bool open_lo, const std::string& what);
std::vector<std::string> split_list(const std::string& value);
// --eye X,Y,Z: a viewer's eye in the display frame (metres), Z > 0.
StatusOr<Eye> eye_option(const std::string& xyz);
// "WxH" with both positive (any case of x), or nothing.
std::optional<std::pair<int, int>> parse_size(const std::string& wxh);
// --view-size WxH: the display resampled to w x h views (display.h with_view_size).
StatusOr<Display> view_size_option(const Display& d, const std::string& wxh);

// --lod-tolerance, --lod-budget, --lod-method.
struct LodArgs {
  double tolerance = LodSettings{}.tolerance_px;  // 0: off (every point, every view)
  std::size_t budget = 0;
  std::string method = "auto";
  std::string radii = "auto";  // --radii (render, bench)
};
// with_radii: also --radii (where the frames are rendered, not evaluated against every point).
void add_lod_options(CLI::App* cmd, LodArgs& args, bool with_radii = false);
// --radii auto (with the level of detail on): the placer estimates per-point radii only where
// views would splat the input (FramePlacer::defer_radii).
void apply_radii_option(const LodArgs& args, const LodOptions& lod, FramePlacer& placer);
// animated: the points change every frame (auto picks the sort builder then).
LodOptions lod_options(const LodArgs& args, bool animated);

// A progress line on a terminal, rewritten in place; nothing when stderr is not a terminal.
// "what: done / total (pct%, rate/s)" on stderr when it is a terminal, redrawn as the
// percentage changes; the rate (items per second since `what` began) once it has run 0.2 s.
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled);
  void operator()(const std::string& what, std::size_t done, std::size_t total);

 private:
  bool enabled_;
  std::mutex mutex_;
  int last_ = -1;
  std::string last_what_;
  std::chrono::steady_clock::time_point started_;
};

// The JSON of the library's reports.
nlohmann::json stages_json(const StageTimer& t);
nlohmann::json holes_json(const HoleStats& h);
// tolerance, budget, builder, and (with a level of detail) its depth, chunks and levels.
nlohmann::json lod_json(const LodOptions& lod, const std::optional<LodShape>& shape);
// ms, points, points_splatted, stages, holes (warping methods).
nlohmann::json frame_json(const FrameReport& r);
nlohmann::json display_json(const Display& d);
// quality.json: the display, the views, the ground truth, the level of detail and every case.
nlohmann::json evaluation_json(const Evaluation& e, const Display& d, const LodOptions& lod, const std::string& input);
// Writes text (JSON, CSV) whole or not at all.
Status write_text(const std::string& path, const std::string& text);

}  // namespace px::cli
