// An evaluation: methods scored view by view (SSIM, PSNR on luma) against the MVR ground
// truth over every point, on one frame, with the pictures that show it: a heat map over the
// view grid per method, its worst view beside the ground truth, speed against error
// (docs/results.md).
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/point_cloud.h"
#include "core/status.h"
#include "display/display.h"
#include "lod/lod.h"
#include "render/frame_renderer.h"
#include "render/render_settings.h"

namespace px {

// All views (n = 0), or an evenly spread k x k sample of the grid, corners included,
// k = round(sqrt(n)) (at most the grid's size per axis), row after row.
std::vector<ViewId> sample_views(const Display& d, std::size_t n);

// An evaluation holds the ground truth's luma and one case's colours for every evaluated
// view: an error (saying to evaluate a sample) when that is over 12 GB.
Status evaluation_fits(const Display& d, std::size_t views);

// One rendering scored against the ground truth.
struct EvalCase {
  std::string name;  // "mdibr", "mvr-lod" (MVR over the level of detail), "mdibr-high", "mdibr@2", "mdibr-high@2", "mvr@lod0.5"
  RenderSettings settings;
  bool sweep = false;  // a point of a sweep: summary scores only (no per-view list or pictures)
};

// The cases `parallax eval` scores: each method (and quality) at its scale (MVR over the level of detail
// as "mvr-lod", at the ground truth's supersampling; the others at ref_scale), MDIBR at each
// reference scale of `scales` (other than ref_scale) as "mdibr@S" (and "mdibr-high@S" or
// "mdibr-fast@S" when MDIBR at the other quality is among the methods), and MVR and MDIBR at each
// LOD tolerance of `tolerances` as "mvr@lodT" / "mdibr@lodT". lod: the policy of every case
// (its tolerance replaced in the LOD sweep).
// A method as eval names it: "mdibr" at the run's own quality (`plain`: the live setting by
// default, render_settings.h WarpQuality), "mdibr-high" or "mdibr-fast" at a named one.
struct EvalMethod {
  Method method = Method::Mdibr;
  WarpQuality quality = WarpQuality::High;
};
std::optional<EvalMethod> parse_eval_method(const std::string& name, WarpQuality plain);
std::string eval_method_name(const EvalMethod& m, WarpQuality plain);

std::vector<EvalCase> eval_cases(std::span<const EvalMethod> methods, WarpQuality plain, int ref_scale, int truth_supersample,
                                 std::span<const int> scales, std::span<const double> tolerances, const LodPolicy& lod);

struct CaseResult {
  EvalCase c;
  double frame_ms = 0;  // the frame's render, without the level of detail's build (reported apart)
  std::size_t points_splatted = 0;
  StageTimer stages;
  std::optional<HoleStats> holes;
  std::vector<double> ssim, psnr;  // per evaluated view, in the order of Evaluation::views
  double ssim_mean = 1, ssim_min = 1, ssim_p5 = 1, psnr_mean = 0, psnr_min = 0;
  std::size_t worst = 0;  // index into Evaluation::views of the lowest SSIM
  std::vector<Rgba8> worst_color, worst_truth;  // that view and its ground truth (not for sweeps)
};

struct Evaluation {
  std::vector<ViewId> views;
  int view_w = 0, view_h = 0, nx = 0, ny = 0;
  std::size_t points = 0;
  RenderSettings truth;            // MVR over every point
  double truth_ms = 0;
  std::size_t truth_splatted = 0;
  std::vector<CaseResult> cases;
  // The level of detail of the first case that used one: its build time and shape.
  double lod_build_ms = 0;
  std::optional<LodShape> lod;
};

// A case's colours of one evaluated view, as rendered (eval --save-view).
using EvalViewSink = std::function<void(const EvalCase&, ViewId, std::span<const Rgba8>)>;

// Renders the ground truth (truth.method must be MVR; its level of detail is turned off) and
// every case on cloud (display space, colour; radii where the level of detail does not make
// them: the ground truth estimates its own where cloud has none), holding the ground truth's
// luma and one case's colours for every evaluated view at a time. say: progress, one line a
// step. backend: each renderer's, the ground truth's included (empty: all on the CPU).
// on_view: every view of every case that is not a sweep's, once rendered. levels: cloud's
// level of detail made elsewhere (a COPC file's, from its nodes: source/copc_levels.h), which
// the cases with a level of detail render from instead of building one. An error: the
// backend factory's, for the first renderer it could not make.
StatusOr<Evaluation> evaluate(const PointCloud& cloud, const Display& d, std::vector<ViewId> views, RenderSettings truth,
                    const std::vector<EvalCase>& cases, const std::function<void(const std::string&)>& say = {},
                    const BackendFactory& backend = {}, const EvalViewSink& on_view = {}, const Lod* levels = nullptr);

// The lower end of the heat maps' colour scale: the worst SSIM of every case, rounded down to
// a hundredth (0.99 when every view is perfect), so all maps share one scale.
double heat_map_floor(const Evaluation& e);
// SSIM over the view grid (grey: not evaluated), titled with the case's mean and minimum.
Image<Rgba8> ssim_heat_map(const Evaluation& e, const CaseResult& r, double lo);
// Milliseconds per frame against mean SSIM, the ground truth at (its time, 1); and the same
// as CSV (method, ref_scale, lod_tolerance_px, frame_ms, points_splatted, ssim_mean,
// ssim_min, psnr_mean).
Image<Rgba8> speed_vs_error_chart(const Evaluation& e);
std::string speed_vs_error_csv(const Evaluation& e);

}  // namespace px
