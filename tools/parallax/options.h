// What the commands share: their common options (the input, the display, the method, the
// level of detail), each declared once and turned into the library's settings by one
// function, and one-line errors. Beside it: backends.h (where frames render),
// report_json.h (the JSON of the library's reports), progress_line.h (progress on a terminal).
#pragma once

#include <cstddef>
#include <memory>
#include <map>
#include <optional>
#include <utility>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include "core/status.h"
#include "display/display.h"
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

// --color, --up, --classes and --drop-classes: the source's colour policy (scene/color.h), added by
// add_input_options.
enum class UpAxis { Auto, X, Y, Z };  // auto: the format's (z for LAS, else y)
// --classes and --drop-classes: the LAS classes kept or removed before colouring.
struct ColorArgs {
  ColorMode color = ColorMode::Auto;
  UpAxis up = UpAxis::Auto;
  std::vector<int> classes, drop_classes;  // 0..255 each, checked by the parser
};
void add_color_options(CLI::App* cmd, ColorArgs& args);
ColorPolicy color_policy(const ColorArgs& args);

// --connect, --connect-timeout, --max-frame-mb, --curve-keys and --accumulate (render, bench,
// view): frames from a stream (docs/streaming.md) instead of --input, and what recent ones saw kept.
struct ConnectArgs {
  std::string endpoint;        // empty: not connected
  double timeout_s = 10;
  double max_frame_mb = 256;
  std::string curve_keys;      // a client's key folder (DIR/NAME of keygen); empty: plaintext
  std::optional<double> accumulate_s;  // --accumulate (any moving source, not only a stream)
  bool drop_chunks = true;     // --drop-chunks (render, bench)
};
void add_connect_options(CLI::App* cmd, ConnectArgs& args);
// --drop-chunks on|off, for the commands whose views stay where the display puts them.
void add_drop_chunks_option(CLI::App* cmd, ConnectArgs& args);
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
// --copc-levels auto|file|build: a still COPC file's level of detail made from the nodes read
// (source/copc_levels.h) or built over their points as over any cloud (PlacerSettings::copc_levels).
enum class CopcLevels { Auto, File, Build };

// The render options, declared once for every command that renders or chooses levels of
// detail (render, view, bench, eval, quilt; serve's --lod-tolerance), and turned into the
// library's settings by one function (frame_settings), so that each applies them the same
// way. A command offers the groups that apply to it (RenderOptionGroup); one it does not
// offer is refused by the parser in one line.
struct RenderOptions {
  // --method. prr: faster than mdibr at fast quality and closer to the ground truth on every scan
  // scored, on both backends alike (docs/performance.md, "Point retracing").
  Method method = Method::Prr;
  Backend backend = Backend::Cpu;              // --backend
  QualityChoice quality = QualityChoice::Auto;  // --quality
  int supersample = 4;                         // --supersample / --ref-scale
  bool guard_band = true;                      // --guard-band on|off
  RadiiPolicy radii = RadiiPolicy::Knn;        // --radii (knn scored better: docs/results.md)
  double lod_tolerance = kLodTolerancePx;      // --lod-tolerance (0: off)
  std::size_t lod_budget = 0;                  // --lod-budget (0: none)
  LodBuilderChoice lod_method = LodBuilderChoice::Auto;  // --lod-method
  FitMode fit = FitMode::Auto;                 // --fit
  CopcLevels copc_levels = CopcLevels::Auto;   // --copc-levels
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
  kCopcLevelsOption = 256,  // --copc-levels (render and bench: the commands that render a still file's levels as made)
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

// --copc-budget MB: the decoded points a COPC file read as the pose moves may hold (source/
// copc_loader.h). And the source that reads it so: for a still COPC input (a file or URL)
// read for what the display shows (settings.placer.show_tolerance_px set), a CopcLiveSource
// in place of `source`, whose show_tolerance_px is then spent (unset); else source itself.
inline constexpr double kDefaultCopcBudgetMb = 1024;
void add_copc_budget_option(CLI::App* cmd, double& mb);
StatusOr<std::unique_ptr<FrameSource>> copc_live_source(std::unique_ptr<FrameSource> source, const InputArgs& args, const Display& d,
                                                        FrameSettings& settings, double budget_mb);
// With --connect and --drop-chunks on, the stream decodes only the chunks that some view of
// d (placed as settings' placer places frames) can show to settings' method
// (stream/chunk_cull.h); other sources are left as they are.
void drop_chunks_outside(FrameSource& source, const ConnectArgs& args, const Display& d, const FrameSettings& settings);

// "A,B" (A the column from the left, B the row from the top) within the display's grid.
std::optional<ViewId> parse_view(const std::string& s, const Display& d);
// The same for an option's value (--view, --save-view), or "OPTION VALUE: expected A,B with
// 0 <= A < NX and 0 <= B < NY"; and for each of its values.
StatusOr<ViewId> view_option(const std::string& option, const std::string& value, const Display& d);
StatusOr<std::vector<ViewId>> view_options(const std::string& option, const std::vector<std::string>& values, const Display& d);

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

}  // namespace px::cli
