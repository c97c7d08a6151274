#include <chrono>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <unistd.h>

#include "commands.h"
#include "core/stage_timer.h"
#include "display/display.h"
#include "file_io.h"
#include "ply.h"
#include "png_io.h"
#include "render/mvr.h"
#include "scene/scene.h"

namespace px::cli {

int fail(const std::string& message) {
  std::fprintf(stderr, "parallax: %s\n", message.c_str());
  return 1;
}

namespace {

struct RenderArgs {
  std::string input;  // empty: the default scene
  std::string display = "paper";
  std::string method = "mvr";
  std::string fit = "auto";
  std::vector<std::string> save_views;
  std::string out = "out";
  int supersample = 4;
  bool quiet = false;
};

std::optional<ViewId> parse_view(const std::string& s, const Display& d) {
  int a = -1, b = -1;
  char comma = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &a, &comma, &b, &extra) != 3 || comma != ',') return std::nullopt;
  if (a < 0 || b < 0 || a >= d.views_x() || b >= d.views_y()) return std::nullopt;
  return ViewId{a, b};
}

// A progress line on a terminal, rewritten in place; nothing when stderr is not a terminal.
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled) : enabled_(enabled && ::isatty(2)) {}
  void operator()(std::size_t done, std::size_t total) {
    if (!enabled_) return;
    std::lock_guard lock(mutex_);
    const int pct = int(100 * done / total);
    if (pct == last_) return;
    last_ = pct;
    std::fprintf(stderr, "\rrendering views: %zu / %zu (%d%%)%s", done, total, pct, done == total ? "\n" : "");
    std::fflush(stderr);
  }

 private:
  bool enabled_;
  std::mutex mutex_;
  int last_ = -1;
};

int run_render(const RenderArgs& args) {
  const auto t0 = std::chrono::steady_clock::now();
  StatusOr<Display> display = load_display(args.display);
  if (!display.ok()) return fail(display.status().message());
  const Display& d = display.value();
  if (args.method != "mvr") return fail("--method " + args.method + ": unknown method (available: mvr)");
  std::vector<ViewId> saved;
  for (const std::string& s : args.save_views) {
    auto v = parse_view(s, d);
    if (!v) return fail("--save-view " + s + ": expected A,B with 0 <= A < " + std::to_string(d.views_x()) +
                        " and 0 <= B < " + std::to_string(d.views_y()));
    saved.push_back(*v);
  }
  std::error_code ec;
  std::filesystem::create_directories(args.out, ec);
  if (ec || !std::filesystem::is_directory(args.out))
    return fail(args.out + ": cannot create the output directory" + (ec ? ": " + ec.message() : std::string()));

  StageTimer timer;
  PointCloud cloud;
  if (args.input.empty()) {
    cloud = timer.time("scene", [] { return default_scene(); });
  } else {
    StatusOr<PointCloud> loaded = timer.time("load", [&] { return read_ply(args.input); });
    if (!loaded.ok()) return fail(loaded.status().message());
    cloud = std::move(loaded).value();
  }
  const std::array<double, 3> file_origin = cloud.origin;
  timer.time("attributes", [&] { complete_attributes(cloud); });
  const Placement placement = timer.time("fit", [&] {
    return fit_to_display(cloud, d, args.fit == "none" ? FitMode::None : FitMode::Auto);
  });

  RenderSettings settings;
  settings.supersample = args.supersample;
  ProgressLine progress(!args.quiet);
  Frame frame = render_mvr(cloud, d, settings, timer, [&](std::size_t done, std::size_t total) { progress(done, total); });

  const std::string out = args.out + "/";
  Status written = timer.time("write", [&]() -> Status {
    PX_RETURN_IF_ERROR(write_png(out + "eia.png", frame.eia));
    for (ViewId v : saved) {
      Image<Rgba8> img(frame.views.view_w, frame.views.view_h);
      const auto src = frame.views.view(v);
      std::copy(src.begin(), src.end(), img.data.begin());
      PX_RETURN_IF_ERROR(write_png(out + "view_" + std::to_string(v.a) + "_" + std::to_string(v.b) + ".png", img));
    }
    return ok_status();
  });
  if (!written.ok()) return fail(written.message());

  nlohmann::json report;
  report["display"] = nlohmann::json::parse(display_to_json(d));
  report["input"] = args.input.empty() ? nlohmann::json("default scene") : nlohmann::json(args.input);
  report["points"] = cloud.size();
  report["points_dropped"] = cloud.dropped;
  report["points_splatted"] = frame.points_splatted;
  report["origin"] = file_origin;
  report["fit"] = {{"mode", args.fit}, {"centre", placement.centre}, {"scale", placement.scale}};
  report["method"] = args.method;
  report["supersample"] = args.supersample;
  nlohmann::json stages = nlohmann::json::object();
  for (const auto& [name, ms] : timer.stages()) stages[name] = ms;
  report["stages"] = stages;
  report["total_ms"] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  Status rs = write_file_atomic(out + "report.json", [&](std::FILE* f) {
    const std::string text = report.dump(2) + "\n";
    std::fwrite(text.data(), 1, text.size(), f);
    return ok_status();
  });
  if (!rs.ok()) return fail(rs.message());
  if (!args.quiet)
    std::printf("parallax render: %zu points, %d views of %dx%d, EIA %dx%d in %.1f s -> %seia.png\n", cloud.size(),
                d.view_count(), d.lenses_x(), d.lenses_y(), d.panel_px_x, d.panel_px_y,
                report["total_ms"].get<double>() / 1000.0, out.c_str());
  return 0;
}

}  // namespace

Run add_render(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand("render", "Render a point cloud (or the default scene) into an EIA");
  cmd->add_option("--input", args->input, "Point cloud (PLY, ASCII or binary); default: the procedural default scene");
  cmd->add_option("--display", args->display, "Display: preset 'paper' or a JSON file")->capture_default_str();
  cmd->add_option("--method", args->method, "Rendering method: mvr (every view splatted directly)")->capture_default_str();
  cmd->add_option("--fit", args->fit, "auto: fit the cloud into the display volume; none: coordinates are metres")
      ->check(CLI::IsMember({"auto", "none"}))->capture_default_str();
  cmd->add_option("--save-view", args->save_views, "Also write view A,B (A column from the left, B row from the top) as view_A_B.png")
      ->delimiter(' ');
  cmd->add_option("--out", args->out, "Output directory (eia.png, view_A_B.png, report.json)")->capture_default_str();
  cmd->add_option("--supersample", args->supersample, "Anti-aliasing: S x S subsamples per view pixel")
      ->check(CLI::Range(1, 16))->capture_default_str();
  cmd->add_flag("--quiet", args->quiet, "No progress or summary");
  return [args] { return run_render(*args); };
}

}  // namespace px::cli
