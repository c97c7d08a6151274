// parallax eval: every method against the MVR ground truth, view by view (SSIM, PSNR),
// with heat maps, the worst views beside their ground truth, and speed against error
// (src/eval/evaluation.h does the work).
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "commands.h"
#include "eval/evaluation.h"
#include "io/png_io.h"

namespace px::cli {
namespace {

struct EvalArgs {
  InputArgs input;
  std::string display = "paper", view_size, views_sample = "all", methods = "mdibr,mdibr-noholes,dibr";
  std::string out = "out/eval", fit = "auto", sweep = "1,2,3,4", lod_sweep;
  int supersample = 4, ref_scale = 4;
  bool quiet = false;
  LodArgs lod;
};

// The non-empty comma-separated items of s.
std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

nlohmann::json case_json(const Evaluation& e, const CaseResult& r) {
  nlohmann::json j = {{"ssim_mean", r.ssim_mean}, {"ssim_min", r.ssim_min}, {"ssim_p5", r.ssim_p5}, {"psnr_mean", r.psnr_mean},
                      {"psnr_min", r.psnr_min}, {"frame_ms", r.frame_ms}, {"supersample", r.c.settings.supersample},
                      {"lod_tolerance_px", r.c.settings.lod.enabled ? r.c.settings.lod.view.tolerance_px : 0.0},
                      {"points_splatted", r.points_splatted}, {"stages", stages_json(r.stages)}};
  if (r.holes) j["holes"] = holes_json(*r.holes);
  if (!r.c.sweep) {
    j["views"] = nlohmann::json::array();
    for (std::size_t i = 0; i < e.views.size(); ++i)
      j["views"].push_back({{"a", e.views[i].a}, {"b", e.views[i].b}, {"ssim", r.ssim[i]}, {"psnr", r.psnr[i]}});
    j["worst_view"] = {e.views[r.worst].a, e.views[r.worst].b};
  }
  return j;
}

int run_eval(const EvalArgs& args) {
  PX_ASSIGN_OR_FAIL(Display d, load_display(args.display));
  if (!args.view_size.empty()) {
    int w = 0, h = 0;
    char x = 0, extra = 0;
    if (std::sscanf(args.view_size.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') || w < 1 || h < 1)
      return fail("--view-size " + args.view_size + ": expected WxH, e.g. 480x270");
    StatusOr<Display> resized = with_view_size(d, w, h);
    if (!resized.ok()) return fail("--view-size " + resized.status().message());
    d = resized.value();
  }
  std::vector<Method> methods;
  for (const std::string& m : split(args.methods)) {
    PX_ASSIGN_OR_FAIL(const Method mm, method_option("--methods", m));
    methods.push_back(mm);
  }
  std::vector<int> scales;
  for (const std::string& t : split(args.sweep)) {
    char* end = nullptr;
    const long v = std::strtol(t.c_str(), &end, 10);
    if (!end || *end || v < 1 || v > 16) return fail("--sweep " + t + ": expected reference scales 1..16");
    scales.push_back(int(v));
  }
  std::vector<double> tolerances;
  for (const std::string& t : split(args.lod_sweep)) {
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    if (!end || *end || !(v > 0 && v <= 64)) return fail("--lod-sweep " + t + ": expected tolerances in (0, 64] view pixels");
    tolerances.push_back(v);
  }
  std::size_t sample = 0;
  if (args.views_sample != "all") {
    char* end = nullptr;
    const long n = std::strtol(args.views_sample.c_str(), &end, 10);
    if (!end || *end || n < 1) return fail("--views-sample " + args.views_sample + ": expected all or a positive count");
    sample = std::size_t(n);
  }
  std::vector<ViewId> views = sample_views(d, sample);
  // The ground truth's luma and one method's colours are held for every evaluated view.
  const double need_gb = double(views.size()) * d.lenses_x() * d.lenses_y() * 8.0 / (1 << 30);
  if (need_gb > 12.0) {
    char msg[160];
    std::snprintf(msg, sizeof msg, "%zu views of %dx%d need %.0f GB to evaluate (at most 12): use --views-sample", views.size(),
                  d.lenses_x(), d.lenses_y(), need_gb);
    return fail(msg);
  }
  PX_ASSIGN_OR_FAIL(std::unique_ptr<FrameSource> source, open_source(args.input));
  std::error_code ec;
  std::filesystem::create_directories(args.out + "/views", ec);
  if (ec) return fail(args.out + ": cannot create the output directory: " + ec.message());
  // Worst views of an earlier run would be taken for this run's: clear our own PNGs.
  for (const auto& e : std::filesystem::directory_iterator(args.out + "/views", ec))
    if (e.path().extension() == ".png") std::filesystem::remove(e.path(), ec);
  const std::string out = args.out + "/";
  const auto say = [&](const std::string& s) { if (!args.quiet) std::fprintf(stderr, "parallax eval: %s\n", s.c_str()); };

  // One frame (frame 0), still: the level of detail is built once, as for a still file.
  FramePlacer placer(*source, d, args.fit == "none" ? FitMode::None : FitMode::Auto);
  PX_ASSIGN_OR_FAIL(PlacedFrame* frame, placer.frame(0));
  say(std::to_string(frame->cloud->size()) + " points, " + std::to_string(views.size()) + " views of " + std::to_string(d.lenses_x()) +
      "x" + std::to_string(d.lenses_y()));
  RenderSettings truth;
  truth.supersample = args.supersample;
  const LodOptions lod = lod_options(args.lod, false);
  const Evaluation e = evaluate(*frame->cloud, d, std::move(views), truth,
                                eval_cases(methods, args.ref_scale, args.supersample, scales, tolerances, lod), say);

  nlohmann::json q;
  q["display"] = display_json(d);
  q["view_size"] = {e.view_w, e.view_h};
  q["views_evaluated"] = e.views.size();
  q["input"] = source->describe();
  q["points"] = e.points;
  q["ground_truth"] = {{"method", "mvr"}, {"supersample", args.supersample}, {"frame_ms", e.truth_ms},
                       {"points_splatted", e.truth_splatted}, {"lod", false}};
  if (e.lod) {
    q["lod"] = lod_json(lod, e.lod);
    q["lod"]["build_ms"] = e.lod_build_ms;
  }
  q["methods"] = nlohmann::json::object();
  const double lo = heat_map_floor(e);
  Status s = ok_status();
  for (const CaseResult& r : e.cases) {
    q["methods"][r.c.name] = case_json(e, r);
    if (r.c.sweep || !s.ok()) continue;
    // Heat map, and the worst view beside its ground truth.
    const ViewId w = e.views[r.worst];
    const std::string tag = "_" + std::to_string(w.a) + "_" + std::to_string(w.b) + ".png";
    s = write_png(out + "ssim_" + r.c.name + ".png", ssim_heat_map(e, r, lo));
    if (s.ok()) s = write_png(out + "views/" + r.c.name + tag, r.worst_color, e.view_w, e.view_h);
    if (s.ok()) s = write_png(out + "views/mvr" + tag, r.worst_truth, e.view_w, e.view_h);
  }
  if (s.ok()) s = write_text(out + "quality.json", q.dump(2) + "\n");
  if (s.ok()) s = write_text(out + "speed_vs_error.csv", speed_vs_error_csv(e));
  if (s.ok()) s = write_png(out + "speed_vs_error.png", speed_vs_error_chart(e));
  if (!s.ok()) return fail(s.message());
  if (!args.quiet)
    for (const CaseResult& r : e.cases)
      std::printf("%-16s ssim mean %.4f min %.4f  psnr mean %.2f dB  %.0f ms\n", r.c.name.c_str(), r.ssim_mean, r.ssim_min, r.psnr_mean,
                  r.frame_ms);
  return 0;
}

}  // namespace

Run add_eval(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand("eval", "Score each method against the MVR ground truth (SSIM, PSNR), with pictures");
  add_input_options(cmd, args->input, "Point cloud (PLY, Draco .drc, PCD, LAS); default: the default scene");
  add_display_option(cmd, args->display);
  cmd->add_option("--view-size", args->view_size, "Per-view size WxH (the paper compares at 480x270); default: the display's");
  cmd->add_option("--views-sample", args->views_sample, "all, or N: an evenly spread sqrt(N) x sqrt(N) sample of the grid")
      ->capture_default_str();
  cmd->add_option("--methods", args->methods,
                  "Comma-separated: mvr (with the level of detail; the ground truth always splats every point), mdibr, "
                  "mdibr-noholes, dibr, mdibr-paper")->capture_default_str();
  cmd->add_option("--ref-scale", args->ref_scale, "Reference (and warp) resolution, x the view size")
      ->check(CLI::Range(1, 16))->capture_default_str();
  cmd->add_option("--sweep", args->sweep, "Reference scales for MDIBR's speed/quality sweep (empty: none)")->capture_default_str();
  cmd->add_option("--supersample", args->supersample, "Ground truth: S x S subsamples per pixel")
      ->check(CLI::Range(1, 16))->capture_default_str();
  cmd->add_option("--fit", args->fit, "auto or none, as for render")->check(CLI::IsMember({"auto", "none"}))->capture_default_str();
  cmd->add_option("--out", args->out, "Output directory")->capture_default_str();
  cmd->add_option("--lod-sweep", args->lod_sweep,
                  "LOD tolerances (view pixels) to score mvr and mdibr at, against the full-resolution ground truth")
      ->capture_default_str();
  cmd->add_flag("--quiet", args->quiet, "No progress or summary");
  add_lod_options(cmd, args->lod);
  return [args] { return run_eval(*args); };
}

}  // namespace px::cli
