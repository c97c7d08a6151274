// parallax compare: how close two pictures are (SSIM and PSNR on luma, eval/metrics.h). With
// --display, both are EIAs of that display and every view is compared on its own (the views
// under the lenses, interleave.h extract_view): what `render --backend gl` against `render`
// shows view by view, on a machine without Python (tools/gpu-bench.sh).
#include <cstdio>
#include <limits>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "eval/metrics.h"
#include "interleave/interleave.h"
#include "io/png_io.h"

namespace px::cli {
namespace {

struct CompareArgs {
  std::string a, b;
  std::string display;  // empty: whole pictures
  JsonOut json;
  double min_ssim = 0;  // 0: no bound
};

struct Score {
  double ssim = 0, psnr = 0;
  bool identical = false;
};

Score score(std::span<const Rgba8> a, std::span<const Rgba8> b, int w, int h) {
  const std::vector<float> la = luma(a), lb = luma(b);
  return {ssim(la, lb, w, h), psnr(la, lb), std::equal(a.begin(), a.end(), b.begin())};
}

int run_compare(const CompareArgs& args) {
  PX_ASSIGN_OR_FAIL(const Image<Rgba8> a, read_png(args.a));
  PX_ASSIGN_OR_FAIL(const Image<Rgba8> b, read_png(args.b));
  if (a.width != b.width || a.height != b.height)
    return fail("compare: " + args.a + " is " + std::to_string(a.width) + " x " + std::to_string(a.height) + ", " + args.b +
                " is " + std::to_string(b.width) + " x " + std::to_string(b.height) + ": not the same size");
  nlohmann::json j{{"a", args.a}, {"b", args.b}, {"width", a.width}, {"height", a.height}};
  double worst = 1, sum_ssim = 0, sum_psnr = 0;
  std::size_t n = 0, identical = 0;
  std::optional<ViewId> worst_view;
  if (args.display.empty()) {
    const Score s = score(a.data, b.data, a.width, a.height);
    worst = sum_ssim = s.ssim;
    sum_psnr = s.psnr;
    n = 1;
    identical = s.identical;
  } else {
    PX_ASSIGN_OR_FAIL(const Display d, load_display(args.display));
    if (a.width != d.panel_px_x || a.height != d.panel_px_y)
      return fail("compare: " + args.a + " is " + std::to_string(a.width) + " x " + std::to_string(a.height) +
                  ", not an EIA of --display " + args.display + " (" + std::to_string(d.panel_px_x) + " x " +
                  std::to_string(d.panel_px_y) + ")");
    const int w = d.lenses_x(), h = d.lenses_y();
    std::vector<Rgba8> va(std::size_t(w) * h), vb(va.size());
    for (int y = 0; y < d.views_y(); ++y)
      for (int x = 0; x < d.views_x(); ++x) {
        extract_view(d, a, {x, y}, va);
        extract_view(d, b, {x, y}, vb);
        const Score s = score(va, vb, w, h);
        if (s.ssim < worst || !worst_view) {
          worst = s.ssim;
          worst_view = ViewId{x, y};
        }
        sum_ssim += s.ssim;
        sum_psnr += s.psnr;
        identical += s.identical;
        ++n;
      }
    j["display"] = args.display;
    j["worst_view"] = {worst_view->a, worst_view->b};
  }
  j["views"] = n;
  j["identical"] = identical;
  j["ssim_mean"] = sum_ssim / double(n);
  j["ssim_min"] = worst;
  j["psnr_mean"] = sum_psnr / double(n);
  if (const Status s = write_json(args.json, j); !s.ok()) return fail(s.message());
  const std::string where = worst_view ? " (view " + std::to_string(worst_view->a) + "," + std::to_string(worst_view->b) + ")" : "";
  if (!args.json.to_stdout())
    std::printf("%zu %s: SSIM mean %.6f, min %.6f%s; PSNR mean %.2f dB; %zu identical\n", n, args.display.empty() ? "picture" : "views",
              sum_ssim / double(n), worst, where.c_str(), sum_psnr / double(n), identical);
  if (args.min_ssim > 0 && worst < args.min_ssim)
    return fail("compare: SSIM " + std::to_string(worst) + where + " is below --min-ssim " + std::to_string(args.min_ssim));
  return 0;
}

}  // namespace

Run add_compare(CLI::App& app) {
  auto args = std::make_shared<CompareArgs>();
  CLI::App* cmd = app.add_subcommand(
      "compare", "How close two PNGs are (SSIM, PSNR on luma); with --display, two EIAs view by view (GL against CPU, say)");
  cmd->add_option("A", args->a, "A PNG (the reference)")->required();
  cmd->add_option("B", args->b, "A PNG of the same size")->required();
  cmd->add_option("--display", args->display, "Both are EIAs of this display (preset 'paper' or a JSON file): score every view");
  add_json_option(cmd, args->json, "the scores (views, identical, ssim_mean, ssim_min, psnr_mean, worst_view)");
  cmd->add_option("--min-ssim", args->min_ssim, "Exit 1 with one line when the worst SSIM is below this")
      ->check(CLI::Range(0.0, 1.0));
  return [args] { return run_compare(*args); };
}

}  // namespace px::cli
