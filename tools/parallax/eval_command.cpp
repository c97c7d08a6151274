// parallax eval: every method against the MVR ground truth, view by view (SSIM, PSNR),
// with heat maps, the worst views beside their ground truth, and speed against error
// (src/eval/evaluation.h does the work).
#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "eval/evaluation.h"
#include "io/png_io.h"

namespace px::cli {
namespace {

struct EvalArgs {
  InputArgs input;
  RenderOptions render;  // the methods' (the ground truth: MVR at --truth-supersample, every point)
  std::string display = "paper", view_size, views_sample = "all", methods = "prr,mdibr,mdibr-high,mdibr-noholes,dibr";
  std::string out = "out/eval", sweep = "1,2,3,4", lod_sweep;
  std::vector<std::string> save_views;
  int truth_supersample = 4;
  bool quiet = false;
};

int run_eval(const EvalArgs& args) {
  PX_ASSIGN_OR_FAIL(Display d, load_display(args.display));
  if (!args.view_size.empty()) {
    PX_ASSIGN_OR_FAIL(d, view_size_option(d, args.view_size));
  }
  const WarpQuality plain = quality_of(args.render.quality, args.render.backend);
  const Backend backend = args.render.backend;
  std::vector<EvalMethod> methods;
  for (const std::string& m : split_list(args.methods)) {
    const std::optional<EvalMethod> mm = parse_eval_method(m, plain);
    if (!mm)
      return fail("--methods " + m + ": unknown method (available: " + method_names() + ", and a warping method with -high or -fast)");
    methods.push_back(*mm);
  }
  PX_ASSIGN_OR_FAIL(const std::vector<double> scale_list, number_list("--sweep", args.sweep, 1, 16, true, false, "reference scales 1..16"));
  const std::vector<int> scales(scale_list.begin(), scale_list.end());
  PX_ASSIGN_OR_FAIL(const std::vector<double> tolerances,
                    number_list("--lod-sweep", args.lod_sweep, 0, 64, false, true, "tolerances in (0, 64] view pixels"));
  std::vector<double> sample{0};
  if (args.views_sample != "all") {
    PX_ASSIGN_OR_FAIL(sample, number_list("--views-sample", args.views_sample, 1, 1e9, true, false, "all or a positive count"));
    if (sample.size() != 1) return fail("--views-sample " + args.views_sample + ": expected all or a positive count");
  }
  std::vector<ViewId> views = sample_views(d, std::size_t(sample[0]));
  PX_ASSIGN_OR_FAIL(const std::vector<ViewId> saved, view_options("--save-view", args.save_views, d));
  for (const ViewId id : saved)
    if (std::find(views.begin(), views.end(), id) == views.end()) views.push_back(id);  // evaluated too
  if (const Status fits = evaluation_fits(d, views.size()); !fits.ok()) return fail("--views-sample " + args.views_sample + ": " + fits.message());
  PX_ASSIGN_OR_FAIL(std::unique_ptr<FrameSource> source, open_source(args.input));
  // One frame (frame 0), with the level of detail's policy and the radii render gives it.
  FrameSettings fs = frame_settings(args.render, *source);
  const LodPolicy& lod = fs.render.lod;
  std::vector<EvalCase> cases = eval_cases(methods, plain, args.render.supersample, args.render.supersample, scales, tolerances, lod);
  for (EvalCase& c : cases) c.settings.guard_band = args.render.guard_band;
  // The ground truth (MVR) and every case on the backend, checked before anything is loaded.
  const BackendFactory backends = backend_factory(backend, d);
  RenderSettings truth;
  truth.supersample = args.truth_supersample;
  {
    PX_ASSIGN_OR_FAIL(const std::unique_ptr<FrameBackend> b, backends(truth));
  }
  for (const EvalCase& c : cases) {
    const StatusOr<std::unique_ptr<FrameBackend>> b = backends(c.settings);
    if (!b.ok())
      return fail(b.status().message() + " (eval case " + c.name + (c.sweep ? "; --sweep '' and --lod-sweep '' leave the sweeps out)" : ")"));
  }
  std::error_code ec;
  std::filesystem::create_directories(args.out + "/views", ec);
  if (ec) return fail(args.out + ": cannot create the output directory: " + ec.message());
  // Worst views of an earlier run would be taken for this run's: clear our own PNGs.
  for (const auto& e : std::filesystem::directory_iterator(args.out + "/views", ec))
    if (e.path().extension() == ".png") std::filesystem::remove(e.path(), ec);
  const std::string out = args.out + "/";
  const auto say = [&](const std::string& s) { if (!args.quiet) std::fprintf(stderr, "parallax eval: %s\n", s.c_str()); };

  FramePlacer placer(*source, d, fs.placer);
  PX_ASSIGN_OR_FAIL(PlacedFrame* frame, placer.frame(0));
  say(std::to_string(frame->cloud->size()) + " points, " + std::to_string(views.size()) + " views of " + std::to_string(d.lenses_x()) +
      "x" + std::to_string(d.lenses_y()));
  Status s = ok_status();
  std::filesystem::remove_all(args.out + "/saved", ec);  // an earlier run's saved views are not this run's
  const auto save = [&](const EvalCase& c, ViewId v, std::span<const Rgba8> colors) {
    if (!s.ok() || std::find(saved.begin(), saved.end(), v) == saved.end()) return;
    const std::string dir = args.out + "/saved/" + c.name;
    std::filesystem::create_directories(dir, ec);
    s = write_png(dir + "/view_" + std::to_string(v.a) + "_" + std::to_string(v.b) + ".png", colors, d.lenses_x(), d.lenses_y());
  };
  PX_ASSIGN_OR_FAIL(const Evaluation e, evaluate(*frame->cloud, d, std::move(views), truth, cases, say, backends, save, frame->lod));

  const double lo = heat_map_floor(e);
  for (const CaseResult& r : e.cases) {
    if (r.c.sweep || !s.ok()) continue;
    // Heat map, and the worst view beside its ground truth.
    const ViewId w = e.views[r.worst];
    const std::string tag = "_" + std::to_string(w.a) + "_" + std::to_string(w.b) + ".png";
    s = write_png(out + "ssim_" + r.c.name + ".png", ssim_heat_map(e, r, lo));
    if (s.ok()) s = write_png(out + "views/" + r.c.name + tag, r.worst_color, e.view_w, e.view_h);
    if (s.ok()) s = write_png(out + "views/mvr" + tag, r.worst_truth, e.view_w, e.view_h);
  }
  nlohmann::json quality = evaluation_json(e, d, lod, source->describe());
  quality["color"] = color_json(*source);
  quality["backend"] = backend_json(backend);
  quality["guard_band"] = args.render.guard_band;
  if (s.ok()) s = write_text(out + "quality.json", quality.dump(2) + "\n");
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
  add_input_options(cmd, args->input, "Point cloud (PLY, Draco .drc, PCD, LAS or LAZ, OpenVDB .vdb); default: the default scene");
  add_display_option(cmd, args->display);
  add_render_options(cmd, args->render, (kAllRenderOptions & ~kMethodOption) | kCopcLevelsOption);
  cmd->add_option("--view-size", args->view_size, "Per-view size WxH (the paper compares at 480x270); default: the display's");
  cmd->add_option("--views-sample", args->views_sample, "all, or N: an evenly spread sqrt(N) x sqrt(N) sample of the grid")
      ->capture_default_str();
  cmd->add_option("--methods", args->methods,
                  "Comma-separated: mvr (with the level of detail; the ground truth always splats every point), mdibr, "
                  "mdibr-noholes, dibr, mdibr-paper (a warping method at --quality); NAME-high or NAME-fast at that quality "
                  "(render --help); prr (point retracing through the display's voxels)")->capture_default_str();
  cmd->add_option("--sweep", args->sweep, "Reference scales for MDIBR's speed/quality sweep (empty: none)")->capture_default_str();
  cmd->add_option("--truth-supersample", args->truth_supersample,
                  "The ground truth (MVR over every point, per-point radii): S x S subsamples per pixel")
      ->check(CLI::Range(1, 16))->capture_default_str();
  cmd->add_option("--save-view", args->save_views,
                  "Also evaluate view A,B and write each method's as saved/METHOD/view_A_B.png (as render --save-view writes it)")
      ->delimiter(' ');
  cmd->add_option("--out", args->out, "Output directory")->capture_default_str();
  cmd->add_option("--lod-sweep", args->lod_sweep,
                  "LOD tolerances (view pixels) to score mvr and mdibr at, against the full-resolution ground truth")
      ->capture_default_str();
  cmd->add_flag("--quiet", args->quiet, "No progress or summary");
  return [args] { return run_eval(*args); };
}

}  // namespace px::cli
