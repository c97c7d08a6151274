#include <algorithm>
#include <array>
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
#include "lod_options.h"
#include "png_io.h"
#include "render/frame_points.h"
#include "render/mdibr.h"
#include "render/mvr.h"
#include "scene/scene.h"
#include "scene_source.h"

namespace px::cli {

int fail(const std::string& message) {
  std::fprintf(stderr, "parallax: %s\n", message.c_str());
  return 1;
}

std::string unknown_method(const std::string& option, const std::string& name) {
  return option + " " + name + ": unknown method (available: mvr, mdibr, mdibr-noholes, dibr, mdibr-paper)";
}

namespace {

struct RenderArgs {
  std::string input;  // empty: the default scene
  std::size_t scene_points = 0;  // the default scene's size; 0: its own
  std::string display = "paper";
  std::string method = "mvr";
  std::string fit = "auto";
  std::vector<std::string> save_views;
  std::string out = "out";
  int supersample = 4;
  int frames = 0;  // 0: one frame, or every file of a sequence
  int first_frame = 0;
  bool save_frames = false;
  bool quiet = false;
  LodArgs lod;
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
  void operator()(const std::string& what, std::size_t done, std::size_t total) {
    if (!enabled_) return;
    std::lock_guard lock(mutex_);
    const int pct = int(100 * done / total);
    if (pct == last_ && what == last_what_) return;
    last_ = pct;
    last_what_ = what;
    std::fprintf(stderr, "\r%s: %zu / %zu (%d%%)   %s", what.c_str(), done, total, pct, done == total ? "\n" : "");
    std::fflush(stderr);
  }

 private:
  bool enabled_;
  std::mutex mutex_;
  int last_ = -1;
  std::string last_what_;
};

nlohmann::json stages_json(const StageTimer& t) {
  nlohmann::json s = nlohmann::json::object();
  for (const auto& [name, ms] : t.stages()) s[name] = ms;
  return s;
}

Status write_views(const std::string& out, const ViewSet& views, const std::vector<ViewId>& saved) {
  for (ViewId v : saved)
    PX_RETURN_IF_ERROR(write_png(out + "view_" + std::to_string(v.a) + "_" + std::to_string(v.b) + ".png", views.view(v),
                                 views.view_w, views.view_h));
  return ok_status();
}

int run_render(const RenderArgs& args) {
  const auto t0 = std::chrono::steady_clock::now();
  StatusOr<Display> display = load_display(args.display);
  if (!display.ok()) return fail(display.status().message());
  const Display& d = display.value();
  Method method;
  if (!parse_method(args.method, method))
    return fail(unknown_method("--method", args.method));
  std::vector<ViewId> saved;
  for (const std::string& s : args.save_views) {
    auto v = parse_view(s, d);
    if (!v) return fail("--save-view " + s + ": expected A,B with 0 <= A < " + std::to_string(d.views_x()) +
                        " and 0 <= B < " + std::to_string(d.views_y()));
    saved.push_back(*v);
  }
  StatusOr<SceneSource> source = SceneSource::open(args.input, args.scene_points);
  if (!source.ok()) return fail(source.status().message());
  const SceneSource& src = source.value();
  const std::size_t first = std::size_t(args.first_frame);
  std::size_t frames = args.frames > 0 ? std::size_t(args.frames)
                                       : std::max<std::size_t>(1, src.frame_count() > first ? src.frame_count() - first : 1);
  if (src.frame_count() > 0 && first + frames > src.frame_count())
    return fail("--frames " + std::to_string(frames) + " from --first-frame " + std::to_string(first) + ": the sequence has only " +
                std::to_string(src.frame_count()) + " files");
  std::error_code ec;
  std::filesystem::create_directories(args.out + (args.save_frames ? "/frames" : ""), ec);
  if (ec || !std::filesystem::is_directory(args.out))
    return fail(args.out + ": cannot create the output directory" + (ec ? ": " + ec.message() : std::string()));
  const std::string out = args.out + "/";

  StageTimer total;
  ProgressLine progress(!args.quiet);
  nlohmann::json frame_reports = nlohmann::json::array();
  Placement placement;
  std::array<double, 3> file_origin{0, 0, 0};
  std::size_t points = 0, dropped = 0, splatted = 0;
  PreviousFrame prev, next;
  HoleStats holes;
  // A still cloud is loaded, placed and given its level of detail once.
  const LodOptions lod = lod_options(args.lod, src.animated());
  std::unique_ptr<FramePoints> frame_points;
  LodBuilder lod_builder;  // its memory is reused frame after frame
  nlohmann::json lod_report;
  // MVR's last frame, or the warped frames' (reused frame after frame: a stream of warped
  // frames allocates nothing after its first; views kept only when some are saved).
  ViewSet last_views;
  Image<Rgba8> last_eia;
  WarpWorkspace workspace;
  WarpedFrame warped;
  const ViewSet* views_out = &last_views;
  const Image<Rgba8>* eia_out = &last_eia;
  for (std::size_t f = 0; f < frames; ++f) {
    const auto tf = std::chrono::steady_clock::now();
    StageTimer timer;
    if (!frame_points || src.animated()) {
      StatusOr<PointCloud> loaded = src.frame(first + f, timer);
      if (!loaded.ok()) return fail(loaded.status().message());
      PointCloud cloud = std::move(loaded).value();
      if (f == 0) {
        // Placed by the sequence's frame 0, whatever --first-frame: frame f always lands in
        // the same place.
        file_origin = cloud.origin;
        const FitMode mode = args.fit == "none" ? FitMode::None : FitMode::Auto;
        if (first == 0) {
          placement = compute_placement(cloud, d, mode);
        } else {
          StageTimer unused;
          StatusOr<PointCloud> zero = src.frame(0, unused);
          if (!zero.ok()) return fail(zero.status().message());
          placement = compute_placement(zero.value(), d, mode);
        }
      }
      timer.time("fit", [&] { apply_placement(cloud, placement); });
      points = cloud.size();
      dropped = cloud.dropped;
      frame_points.reset();  // before the builder rebuilds what it points to
      frame_points = std::make_unique<FramePoints>(cloud, d, args.supersample, lod, timer, &lod_builder);
      if (const Lod* l = frame_points->lod()) {
        lod_report = {{"tolerance_px", lod.view.tolerance_px}, {"budget", lod.view.budget},
                      {"method", lod_method_name(lod.method)}, {"depth", l->depth},
                      {"chunks", l->chunk_count()}, {"levels", nlohmann::json::array()}};
        for (const LodLevel& lv : l->levels)
          lod_report["levels"].push_back({{"cell_m", lv.cell}, {"points", lv.size()}});
      }
    }
    const ViewPoints& view_points = frame_points->points();
    if (method == Method::Mvr) {
      RenderSettings settings;
      settings.supersample = args.supersample;
      Frame frame = render_mvr(view_points, d, settings, timer, [&](std::size_t done, std::size_t all) {
        if (frames == 1) progress("rendering views", done, all);
      });
      splatted = frame.points_splatted;
      last_views = std::move(frame.views);
      last_eia = std::move(frame.eia);
    } else {
      WarpSettings settings;
      settings.ref_scale = args.supersample;
      render_warped_frame(view_points, d, method, settings, prev, &next, timer, !saved.empty(), workspace, warped);
      std::swap(prev, next);
      holes.add(warped.stats.holes);
      splatted = warped.stats.points_splatted;
      views_out = &warped.views;
      eia_out = &warped.eia;
    }
    if (args.save_frames) {
      char name[48];
      std::snprintf(name, sizeof name, "frames/eia_%04zu.png", first + f);
      Status s = timer.time("write", [&] { return write_png(out + name, *eia_out); });
      if (!s.ok()) return fail(s.message());
    }
    const double frame_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - tf).count();
    frame_reports.push_back({{"frame", first + f}, {"ms", frame_ms}, {"points", points}, {"points_splatted", splatted},
                             {"stages", stages_json(timer)}});
    for (const auto& [name, ms] : timer.stages()) total.add(name, ms);
    if (frames > 1) progress("rendering frames", f + 1, frames);
  }

  Status written = total.time("write", [&]() -> Status {
    PX_RETURN_IF_ERROR(write_png(out + "eia.png", *eia_out));
    return write_views(out, *views_out, saved);
  });
  if (!written.ok()) return fail(written.message());

  nlohmann::json report;
  report["display"] = nlohmann::json::parse(display_to_json(d));
  report["input"] = src.describe();
  report["points"] = points;
  report["points_dropped"] = dropped;
  report["points_splatted"] = splatted;  // last frame, summed over the splatted views
  report["lod"] = lod.enabled ? lod_report : nlohmann::json(nullptr);
  report["origin"] = file_origin;
  report["fit"] = {{"mode", args.fit}, {"centre", placement.centre}, {"scale", placement.scale}};
  report["method"] = args.method;
  report["supersample"] = args.supersample;
  report["frames"] = frames;
  report["stages"] = stages_json(total);
  report["frame_reports"] = frame_reports;
  if (method != Method::Mvr)
    report["holes"] = {{"subpixels", holes.holes}, {"from_previous_frame", holes.from_previous}, {"from_background_side", holes.from_side},
                       {"background", holes.background}, {"copied", holes.copied}};
  report["total_ms"] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  Status rs = write_file_atomic(out + "report.json", [&](std::FILE* f) {
    const std::string text = report.dump(2) + "\n";
    std::fwrite(text.data(), 1, text.size(), f);
    return ok_status();
  });
  if (!rs.ok()) return fail(rs.message());
  if (!args.quiet)
    std::printf("parallax render: %s, %zu points, %zu frame(s) of %d views of %dx%d, EIA %dx%d in %.1f s -> %seia.png\n",
                args.method.c_str(), points, frames, d.view_count(), d.lenses_x(), d.lenses_y(), d.panel_px_x, d.panel_px_y,
                report["total_ms"].get<double>() / 1000.0, out.c_str());
  return 0;
}

}  // namespace

Run add_render(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand("render", "Render a point cloud (or the default scene) into an EIA");
  cmd->add_option("--input", args->input,
                  "Point cloud (PLY, Draco .drc, PCD, LAS), or a directory / glob of them, one per frame; default: the animated default scene");
  add_scene_points_option(cmd, args->scene_points);
  cmd->add_option("--display", args->display, "Display: preset 'paper' or a JSON file")->capture_default_str();
  cmd->add_option("--method", args->method,
                  "mvr (every view splatted), mdibr (4 references + warping + hole filling), mdibr-noholes, dibr (1 reference), mdibr-paper (floor shifts, no joining)")
      ->capture_default_str();
  cmd->add_option("--fit", args->fit, "auto: fit the cloud into the display volume; none: coordinates are metres")
      ->check(CLI::IsMember({"auto", "none"}))->capture_default_str();
  cmd->add_option("--save-view", args->save_views, "Also write view A,B (A column from the left, B row from the top) as view_A_B.png")
      ->delimiter(' ');
  cmd->add_option("--out", args->out, "Output directory (eia.png, view_A_B.png, report.json)")->capture_default_str();
  cmd->add_option("--supersample,--ref-scale", args->supersample,
                  "Anti-aliasing: S x S subsamples per view pixel (for warping methods: references and warps at S x the view size)")
      ->check(CLI::Range(1, 16))->capture_default_str();
  cmd->add_option("--frames", args->frames, "Frames to render (default: 1, or every file of a sequence); frame f fills holes from f-1")
      ->check(CLI::Range(1, 1000000));
  cmd->add_flag("--save-frames", args->save_frames, "Write every frame's EIA as frames/eia_NNNN.png");
  cmd->add_option("--first-frame", args->first_frame, "Start at this frame (time F / 30 s of the default scene, or file F)")
      ->check(CLI::Range(0, 1000000));
  cmd->add_flag("--quiet", args->quiet, "No progress or summary");
  add_lod_options(cmd, args->lod);
  return [args] { return run_render(*args); };
}

}  // namespace px::cli
