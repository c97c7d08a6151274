// parallax eval: every method against the MVR ground truth, view by view (SSIM, PSNR),
// with heat maps, the worst views beside their ground truth, and speed against error.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>

#include "commands.h"
#include "display/display.h"
#include "eval/chart.h"
#include "eval/metrics.h"
#include "file_io.h"
#include "lod_options.h"
#include "png_io.h"
#include "lod/lod_view.h"
#include "render/frame_points.h"
#include "render/mdibr.h"
#include "render/mvr.h"
#include "scene/scene.h"
#include "scene_source.h"

namespace px::cli {
namespace {

struct EvalArgs {
  std::string input, display = "paper", view_size, views_sample = "all", methods = "mdibr,mdibr-noholes,dibr";
  std::string out = "out/eval", fit = "auto", sweep = "1,2,3,4", lod_sweep;
  int supersample = 4, ref_scale = 4;
  std::size_t scene_points = 0;  // the default scene's size; 0: its own
  bool quiet = false;
  LodArgs lod;
};

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');) if (!item.empty()) out.push_back(item);
  return out;
}

// An evenly spread k x k sample of the grid (corners included), k = round(sqrt(N)).
std::vector<ViewId> sample_views(const Display& d, const std::string& spec, std::string& error) {
  std::vector<ViewId> v;
  if (spec == "all") {
    for (int b = 0; b < d.views_y(); ++b)
      for (int a = 0; a < d.views_x(); ++a) v.push_back({a, b});
    return v;
  }
  char* end = nullptr;
  const long n = std::strtol(spec.c_str(), &end, 10);
  if (!end || *end || n < 1) { error = "--views-sample " + spec + ": expected all or a positive count"; return v; }
  const int k = std::max(1, int(std::lround(std::sqrt(double(n)))));
  auto pick = [](int i, int k_, int n_) { return k_ == 1 ? n_ / 2 : int(std::lround(double(i) * (n_ - 1) / (k_ - 1))); };
  for (int j = 0; j < std::min(k, d.views_y()); ++j)
    for (int i = 0; i < std::min(k, d.views_x()); ++i) v.push_back({pick(i, std::min(k, d.views_x()), d.views_x()), pick(j, std::min(k, d.views_y()), d.views_y())});
  return v;
}

struct MethodResult {
  std::string name;
  Method method = Method::Mdibr;
  int ref_scale = 4;
  double lod_tolerance = 0;  // 0: every point
  double frame_ms = 0;
  std::size_t points_splatted = 0;  // summed over the views (mvr) or references
  StageTimer timer;
  std::vector<double> ssim, psnr;  // per sampled view
  std::vector<Rgba8> worst_color;
  std::size_t worst = 0;
  HoleStats holes;
};

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(p * double(v.size() - 1) + 0.5))];
}

int run_eval(const EvalArgs& args) {
  StatusOr<Display> display = load_display(args.display);
  if (!display.ok()) return fail(display.status().message());
  Display d = display.value();
  if (!args.view_size.empty()) {
    int w = 0, h = 0;
    char x = 0, extra = 0;
    if (std::sscanf(args.view_size.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') || w < 1 || h < 1)
      return fail("--view-size " + args.view_size + ": expected WxH, e.g. 480x270");
    if (std::int64_t(w) * d.lens_px_x > kMaxPanelSide * 16 || std::int64_t(h) * d.lens_px_y > kMaxPanelSide * 16)
      return fail("--view-size " + args.view_size + ": too large for this display's " + std::to_string(d.lens_px_x) + "x" +
                  std::to_string(d.lens_px_y) + " views");
    // The same physical display (the same ZPP rectangle, cameras and field of view) with
    // w x h lenses, so that every view is w x h pixels (the EIA is never built).
    d.panel_width_m = d.zpp_width_m();
    d.panel_px_x = w * d.lens_px_x;
    d.panel_px_y = h * d.lens_px_y;
  }
  std::vector<std::pair<std::string, Method>> methods;
  for (const std::string& m : split(args.methods)) {
    Method mm;
    if (!parse_method(m, mm))
      return fail(unknown_method("--methods", m));
    methods.emplace_back(m, mm);
  }
  std::vector<int> sweep;
  for (const std::string& s : split(args.sweep)) {
    char* end = nullptr;
    const long v = std::strtol(s.c_str(), &end, 10);
    if (!end || *end || v < 1 || v > 16) return fail("--sweep " + s + ": expected reference scales 1..16");
    if (v != args.ref_scale) sweep.push_back(int(v));
  }
  std::vector<double> lod_sweep;
  for (const std::string& t : split(args.lod_sweep)) {
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    if (!end || *end || !(v > 0 && v <= 64)) return fail("--lod-sweep " + t + ": expected tolerances in (0, 64] view pixels");
    lod_sweep.push_back(v);
  }
  std::string error;
  const std::vector<ViewId> views = sample_views(d, args.views_sample, error);
  if (!error.empty()) return fail(error);
  // The ground truth's luma and one method's colours are held for every evaluated view.
  const double need_gb = double(views.size()) * d.lenses_x() * d.lenses_y() * 8.0 / (1 << 30);
  if (need_gb > 12.0) {
    char msg[160];
    std::snprintf(msg, sizeof msg, "%zu views of %dx%d need %.0f GB to evaluate (at most 12): use --views-sample", views.size(),
                  d.lenses_x(), d.lenses_y(), need_gb);
    return fail(msg);
  }
  StatusOr<SceneSource> source = SceneSource::open(args.input, args.scene_points);
  if (!source.ok()) return fail(source.status().message());
  std::error_code ec;
  std::filesystem::create_directories(args.out + "/views", ec);
  if (ec) return fail(args.out + ": cannot create the output directory: " + ec.message());
  // Worst views of an earlier run would be taken for this run's: clear our own PNGs.
  for (const auto& e : std::filesystem::directory_iterator(args.out + "/views", ec))
    if (e.path().extension() == ".png") std::filesystem::remove(e.path(), ec);
  const std::string out = args.out + "/";
  const auto say = [&](const std::string& s) { if (!args.quiet) std::fprintf(stderr, "parallax eval: %s\n", s.c_str()); };

  StageTimer load_timer;
  StatusOr<PointCloud> loaded = source.value().frame(0, load_timer);
  if (!loaded.ok()) return fail(loaded.status().message());
  PointCloud cloud = std::move(loaded).value();
  fit_to_display(cloud, d, args.fit == "none" ? FitMode::None : FitMode::Auto);
  const int vw = d.lenses_x(), vh = d.lenses_y();
  const std::size_t view_px = std::size_t(vw) * vh;
  std::vector<std::size_t> index(std::size_t(d.view_count()), 0);
  for (std::size_t i = 0; i < views.size(); ++i) index[std::size_t(views[i].b) * d.views_x() + views[i].a] = i;
  say(std::to_string(cloud.size()) + " points, " + std::to_string(views.size()) + " views of " + std::to_string(vw) + "x" +
      std::to_string(vh));

  // Ground truth: MVR, kept as luma for the sampled views.
  std::vector<float> truth(views.size() * view_px);
  MethodResult gt;
  gt.name = "mvr";
  gt.method = Method::Mvr;
  RenderSettings rs;
  rs.supersample = args.supersample;
  SplatPoints gt_pts;  // kept to re-render the worst views' ground truth at the end
  std::optional<AllPoints> gt_points;
  {
    say("ground truth (mvr, every point, " + std::to_string(args.supersample) + "x" + std::to_string(args.supersample) +
        " supersampled)");
    const auto t0 = std::chrono::steady_clock::now();
    gt_pts = gt.timer.time("prepare", [&] { return prepare_splat_points(cloud, d, rs.supersample); });
    gt_points.emplace(gt_pts);
    gt.timer.time("splat", [&] {
      gt.points_splatted = render_mvr_selected(*gt_points, d, rs, views, [&](ViewId v, std::span<const Rgba8> c) {
        const std::vector<float> y = luma(c);
        std::copy(y.begin(), y.end(), truth.begin() + std::ptrdiff_t(index[std::size_t(v.b) * d.views_x() + v.a] * view_px));
      });
    });
    gt.frame_ms = ms_since(t0);
  }

  // Each method (and the reference-scale sweep of MDIBR): timed render, then metrics.
  std::vector<MethodResult> results;
  auto add = [&](const std::string& name, Method m, int scale) {
    MethodResult r;
    r.name = name;
    r.method = m;
    r.ref_scale = scale;
    results.push_back(std::move(r));
  };
  const LodOptions lod = lod_options(args.lod, false);
  for (const auto& [name, m] : methods) {
    // views/mvr_A_B.png is the ground truth's: MVR with the level of detail is "mvr-lod".
    add(m == Method::Mvr ? "mvr-lod" : name, m, m == Method::Mvr ? args.supersample : args.ref_scale);
    results.back().lod_tolerance = lod.enabled ? lod.view.tolerance_px : 0.0;
  }
  for (int s : sweep) {
    add("mdibr@" + std::to_string(s), Method::Mdibr, s);
    results.back().lod_tolerance = lod.enabled ? lod.view.tolerance_px : 0.0;
  }
  for (double t : lod_sweep)
    for (Method m : {Method::Mvr, Method::Mdibr}) {
      char name[48];
      std::snprintf(name, sizeof name, "%s@lod%g", method_name(m), t);
      add(name, m, m == Method::Mvr ? args.supersample : args.ref_scale);
      results.back().lod_tolerance = t;
    }
  // The hierarchy of the (still) cloud, built once with PCL's octree for every run that
  // uses one; its build time is reported apart from the frame times.
  std::optional<Lod> hierarchy;
  double lod_build_ms = 0;
  if (std::any_of(results.begin(), results.end(), [](const MethodResult& r) { return r.lod_tolerance > 0; })) {
    say("level of detail (" + std::string(lod_method_name(lod.method)) + ")");
    const auto t0 = std::chrono::steady_clock::now();
    LodBuildOptions bo;
    bo.method = lod.method;
    if (lod.method == LodMethod::Hash) {  // only the levels the finest tolerance asks for
      double finest = 64;
      for (const MethodResult& r : results) if (r.lod_tolerance > 0) finest = std::min(finest, r.lod_tolerance);
      bo.keep_input = false;
      bo.finest_cell = finest_useful_cell(cloud, d, finest);
    }
    hierarchy = build_lod(cloud, bo);
    lod_build_ms = ms_since(t0);
  }
  std::vector<Rgba8> colors(views.size() * view_px);
  for (MethodResult& r : results) {
    say(r.name + " (" + (r.method == Method::Mvr ? "supersample " : "reference scale ") + std::to_string(r.ref_scale) +
        (r.lod_tolerance > 0 ? ", lod tolerance " + std::to_string(r.lod_tolerance) + " px" : std::string(", every point")) + ")");
    const auto t0 = std::chrono::steady_clock::now();
    SplatPoints all;
    std::unique_ptr<ViewPoints> points;
    if (r.lod_tolerance > 0) {
      LodSettings ls = lod.view;
      ls.tolerance_px = r.lod_tolerance;
      points = std::make_unique<LodViewPoints>(*hierarchy, d, r.ref_scale, ls);
    } else {
      all = r.timer.time("prepare", [&] { return prepare_splat_points(cloud, d, r.ref_scale); });
      points = std::make_unique<AllPoints>(all);
    }
    const auto keep = [&](ViewId v, std::span<const Rgba8> c) {
      std::copy(c.begin(), c.end(), colors.begin() + std::ptrdiff_t(index[std::size_t(v.b) * d.views_x() + v.a] * view_px));
    };
    if (r.method == Method::Mvr) {
      RenderSettings mrs = rs;
      mrs.supersample = r.ref_scale;
      r.points_splatted = r.timer.time("splat", [&] { return render_mvr_selected(*points, d, mrs, views, keep); });
    } else {
      WarpSettings ws;
      ws.ref_scale = r.ref_scale;
      WarpStats st = render_warped_views(*points, d, r.method, ws, views, {},
                                         [&](ViewId v, std::span<const Rgba8> c, std::span<const float>) { keep(v, c); }, r.timer);
      r.holes = st.holes;
      r.points_splatted = st.points_splatted;
    }
    r.frame_ms = ms_since(t0);
    r.ssim.assign(views.size(), 0.0);
    r.psnr.assign(views.size(), 0.0);
    tbb::parallel_for(std::size_t(0), views.size(), [&](std::size_t i) {
      const std::span<const float> t(truth.data() + i * view_px, view_px);
      const std::vector<float> y = luma(std::span<const Rgba8>(colors.data() + i * view_px, view_px));
      r.ssim[i] = ssim(t, y, vw, vh);
      r.psnr[i] = psnr(t, y);
    });
    r.worst = std::size_t(std::min_element(r.ssim.begin(), r.ssim.end()) - r.ssim.begin());
    r.worst_color.assign(colors.begin() + std::ptrdiff_t(r.worst * view_px), colors.begin() + std::ptrdiff_t((r.worst + 1) * view_px));
  }

  // Outputs.
  double lo = 1.0;
  for (const MethodResult& r : results) lo = std::min(lo, *std::min_element(r.ssim.begin(), r.ssim.end()));
  lo = std::floor(lo * 100.0) / 100.0;
  if (lo >= 1.0) lo = 0.99;
  nlohmann::json q;
  q["display"] = nlohmann::json::parse(display_to_json(d));
  q["view_size"] = {vw, vh};
  q["views_evaluated"] = views.size();
  q["input"] = source.value().describe();
  q["points"] = cloud.size();
  q["ground_truth"] = {{"method", "mvr"}, {"supersample", args.supersample}, {"frame_ms", gt.frame_ms},
                       {"points_splatted", gt.points_splatted}, {"lod", false}};
  if (hierarchy) {
    nlohmann::json levels = nlohmann::json::array();
    for (const LodLevel& lv : hierarchy->levels) levels.push_back({{"cell_m", lv.cell}, {"points", lv.size()}});
    q["lod"] = {{"method", lod_method_name(lod.method)}, {"build_ms", lod_build_ms},
                {"tolerance_px", lod.view.tolerance_px}, {"budget", lod.view.budget}, {"levels", levels}};
  }
  nlohmann::json ms = nlohmann::json::object();
  std::string csv = "method,ref_scale,lod_tolerance_px,frame_ms,points_splatted,ssim_mean,ssim_min,psnr_mean\nmvr," +
                    std::to_string(args.supersample) + ",0," + std::to_string(gt.frame_ms) + "," +
                    std::to_string(gt.points_splatted) + ",1,1,100\n";
  std::vector<ChartPoint> chart{{gt.frame_ms, 1.0, "MVR", 0}};
  for (std::size_t ri = 0; ri < results.size(); ++ri) {
    const MethodResult& r = results[ri];
    double sm = 0, pm = 0;
    for (double v : r.ssim) sm += v;
    for (double v : r.psnr) pm += v;
    sm /= double(r.ssim.size());
    pm /= double(r.psnr.size());
    nlohmann::json j;
    j["ssim_mean"] = sm;
    j["ssim_min"] = *std::min_element(r.ssim.begin(), r.ssim.end());
    j["ssim_p5"] = percentile(r.ssim, 0.05);
    j["psnr_mean"] = pm;
    j["psnr_min"] = *std::min_element(r.psnr.begin(), r.psnr.end());
    j["frame_ms"] = r.frame_ms;
    j["ref_scale"] = r.ref_scale;
    j["lod_tolerance_px"] = r.lod_tolerance;
    j["points_splatted"] = r.points_splatted;
    nlohmann::json stages = nlohmann::json::object();
    for (const auto& [name, t] : r.timer.stages()) stages[name] = t;
    j["stages"] = stages;
    j["holes"] = {{"subpixels", r.holes.holes}, {"from_background_side", r.holes.from_side}, {"background", r.holes.background},
                  {"copied", r.holes.copied}};
    if (r.name.find('@') == std::string::npos) {
      nlohmann::json vj = nlohmann::json::array();
      for (std::size_t i = 0; i < views.size(); ++i)
        vj.push_back({{"a", views[i].a}, {"b", views[i].b}, {"ssim", r.ssim[i]}, {"psnr", r.psnr[i]}});
      j["views"] = vj;
      // Heat map and the worst view beside its ground truth.
      std::vector<double> grid(std::size_t(d.view_count()), std::nan(""));
      for (std::size_t i = 0; i < views.size(); ++i) grid[std::size_t(views[i].b) * d.views_x() + views[i].a] = r.ssim[i];
      char title[128];
      std::snprintf(title, sizeof title, "SSIM %s: mean %.4f, min %.4f", r.name.c_str(), sm, j["ssim_min"].get<double>());
      Status s = write_png(out + "ssim_" + r.name + ".png", heat_map(grid, d.views_x(), d.views_y(), lo, 1.0, title));
      const ViewId w = views[r.worst];
      const std::string tag = "_" + std::to_string(w.a) + "_" + std::to_string(w.b) + ".png";
      if (s.ok()) s = write_png(out + "views/" + r.name + tag, r.worst_color, vw, vh);
      if (s.ok()) {
        const ViewId one[1] = {w};
        render_mvr_selected(*gt_points, d, rs, one, [&](ViewId, std::span<const Rgba8> c) { s = write_png(out + "views/mvr" + tag, c, vw, vh); });
      }
      if (!s.ok()) return fail(s.message());
      j["worst_view"] = {w.a, w.b};
    }
    ms[r.name] = j;
    csv += r.name + "," + std::to_string(r.ref_scale) + "," + std::to_string(r.lod_tolerance) + "," + std::to_string(r.frame_ms) +
           "," + std::to_string(r.points_splatted) + "," + std::to_string(sm) + "," +
           std::to_string(j["ssim_min"].get<double>()) + "," + std::to_string(pm) + "\n";
    chart.push_back({r.frame_ms, sm, r.name, r.name.find('@') != std::string::npos ? 4 : int(ri % 3) + 1});
  }
  q["methods"] = ms;
  auto write_text = [&](const std::string& path, const std::string& text) {
    return write_file_atomic(path, [&](std::FILE* f) { std::fwrite(text.data(), 1, text.size(), f); return ok_status(); });
  };
  Status s = write_text(out + "quality.json", q.dump(2) + "\n");
  if (s.ok()) s = write_text(out + "speed_vs_error.csv", csv);
  if (s.ok()) {
    char title[160];
    std::snprintf(title, sizeof title, "SPEED AGAINST ERROR, %zu VIEWS OF %dX%d", views.size(), vw, vh);
    s = write_png(out + "speed_vs_error.png", scatter_plot(chart, title, "MS PER FRAME (LOG)", "MEAN SSIM"));
  }
  if (!s.ok()) return fail(s.message());
  if (!args.quiet)
    for (const MethodResult& r : results)
      std::printf("%-16s ssim mean %.4f min %.4f  psnr mean %.2f dB  %.0f ms\n", r.name.c_str(), ms[r.name]["ssim_mean"].get<double>(),
                  ms[r.name]["ssim_min"].get<double>(), ms[r.name]["psnr_mean"].get<double>(), r.frame_ms);
  return 0;
}

}  // namespace

Run add_eval(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand("eval", "Score each method against the MVR ground truth (SSIM, PSNR), with pictures");
  cmd->add_option("--input", args->input, "Point cloud (PLY, Draco .drc, PCD, LAS); default: the default scene");
  add_scene_points_option(cmd, args->scene_points);
  cmd->add_option("--display", args->display, "Display: preset 'paper' or a JSON file")->capture_default_str();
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
