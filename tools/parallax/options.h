// What the commands share: their common options (the input, the display, the method, the
// level of detail), one-line errors, progress on a terminal, and the JSON they write from the
// library's reports (report.json, bench's and eval's JSON use the same keys).
#pragma once

#include <chrono>
#include <cstddef>
#include <memory>
#include <mutex>
#include <map>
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

// An enum option: its names mapped to the values at the edge (CLI11's CheckedTransformer; an
// unknown name is one line listing the names), its default shown by name.
template <class T>
CLI::Option* add_enum_option(CLI::App* cmd, const std::string& name, T& value, const std::vector<std::pair<std::string, T>>& names,
                             const std::string& help) {
  std::vector<std::string> keys;
  std::string shown;
  for (const auto& [n, v] : names) {
    keys.push_back(n);
    if (v == value && shown.empty()) shown = n;
  }
  // (a transform runs before those added earlier: the names are checked first, for the
  // message "--NAME: VALUE not in {...}")
  return cmd->add_option(name, value, help)
      ->transform(CLI::CheckedTransformer(std::map<std::string, T>(names.begin(), names.end())).description(""))
      ->transform(CLI::IsMember(keys))
      ->default_str(shown)
      ->type_name("ENUM");
}

// --color and --up: the source's colour policy (scene/color.h), added by add_input_options.
enum class UpAxis { Auto, X, Y, Z };  // auto: the format's (z for LAS, else y)
struct ColorArgs {
  ColorMode color = ColorMode::Auto;
  UpAxis up = UpAxis::Auto;
};
void add_color_options(CLI::App* cmd, ColorArgs& args);
ColorPolicy color_policy(const ColorArgs& args);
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

// --backend cpu|gl: where the frame's stages run (docs/gpu.md).
enum class Backend { Cpu, Gl };
const char* backend_name(Backend b);  // "cpu", "gl"
// --quality auto|high|fast (render_settings.h WarpQuality): auto is the live setting, fast on
// the cpu backend, high on gl (its accurate one; an explicit fast runs the area warp there too).
enum class QualityChoice { Auto, High, Fast };
WarpQuality quality_of(QualityChoice q, Backend b);
// --radii auto|knn: splat radii of a file without them (docs/large-scans.md).
enum class RadiiPolicy { Auto, Knn };
// --lod-method auto|octree|sort|hash.
enum class LodBuilderChoice { Auto, Octree, Sort, Hash };

// The render options, declared once for every command that renders or chooses levels of
// detail (render, view, bench, eval, quilt; serve's --lod-tolerance), and turned into the
// library's settings by one function (frame_settings), so that each applies them the same
// way. A command offers the groups that apply to it (RenderOptionGroup); one it does not
// offer is refused by the parser in one line.
struct RenderOptions {
  Method method = Method::Mdibr;               // --method
  Backend backend = Backend::Cpu;              // --backend
  QualityChoice quality = QualityChoice::Auto;  // --quality
  int supersample = 4;                         // --supersample / --ref-scale
  bool guard_band = true;                      // --guard-band on|off
  RadiiPolicy radii = RadiiPolicy::Knn;        // --radii (knn scored better: docs/results.md)
  double lod_tolerance = LodSettings{}.tolerance_px;  // --lod-tolerance (0: off)
  std::size_t lod_budget = 0;                  // --lod-budget (0: none)
  LodBuilderChoice lod_method = LodBuilderChoice::Auto;  // --lod-method
  FitMode fit = FitMode::Auto;                 // --fit
  const CLI::Option* radii_given = nullptr;    // --radii's, set by add_render_options (count(): given)
  bool radii_asked() const { return radii_given && radii_given->count() > 0; }
};
enum RenderOptionGroup : unsigned {
  kMethodOption = 1,       // --method
  kBackendOption = 2,      // --backend
  kQualityOption = 4,      // --quality
  kSupersampleOption = 8,  // --supersample, --ref-scale
  kGuardBandOption = 16,   // --guard-band
  kRadiiOption = 32,       // --radii
  kLodOptions = 64,        // --lod-tolerance, --lod-budget, --lod-method
  kFitOption = 128,        // --fit
  kAllRenderOptions = 255,
};
void add_render_options(CLI::App* cmd, RenderOptions& o, unsigned groups = kAllRenderOptions);
// --lod-tolerance alone (serve's display-aware level of detail; add_render_options' too): one
// range, one meaning.
void add_lod_tolerance_option(CLI::App* cmd, double& tolerance);

// What frames of a source are rendered and placed with: the settings (the quality's auto
// resolved on the backend; the level of detail's policy for frames that change or not) and
// the placer's (the fit, the turn, and --radii auto's deferral where the level of detail is on).
struct FrameSettings {
  RenderSettings render;
  PlacerSettings placer;
};
// turn_deg: a still source turned a frame (bench, serve); animated: frames change (the source
// animates, or it turns).
FrameSettings frame_settings(const RenderOptions& o, bool animated, std::optional<double> turn_deg = std::nullopt);
FrameSettings frame_settings(const RenderOptions& o, const FrameSource& source, std::optional<double> turn_deg = std::nullopt);

// A frame renderer's backend for `method` on backend b, frames of d at supersample S: null for
// cpu (which never touches GL); for gl, the GL context (made on the first call, on this
// thread, kept for the process) and the shaders compiled, or one line saying what is missing,
// or that the display's buffers exceed the driver's limits.
StatusOr<std::unique_ptr<FrameBackend>> make_backend(Backend b, Method method, const Display& d, int supersample);
// {"name": "cpu"}, or for gl also the renderer, version, EGL platform, whether the splat
// uses 64-bit atomics and how its stages are timed ("stage_clock"): report.json, bench's JSON
// and quality.json. After make_backend.
nlohmann::json backend_json(Backend b);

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
