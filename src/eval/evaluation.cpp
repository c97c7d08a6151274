#include "eval/evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <tbb/parallel_for.h>

#include "core/stats.h"
#include "eval/chart.h"
#include "eval/metrics.h"
#include "scene/scene.h"

namespace px {
namespace {

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / double(v.size());
}

}  // namespace

std::vector<ViewId> sample_views(const Display& d, std::size_t n) {
  if (n == 0) return all_views(d);
  std::vector<ViewId> v;
  const int k = std::max(1, int(std::lround(std::sqrt(double(n)))));
  const int kx = std::min(k, d.views_x()), ky = std::min(k, d.views_y());
  auto pick = [](int i, int k_, int n_) { return k_ == 1 ? n_ / 2 : int(std::lround(double(i) * (n_ - 1) / (k_ - 1))); };
  for (int j = 0; j < ky; ++j)
    for (int i = 0; i < kx; ++i) v.push_back({pick(i, kx, d.views_x()), pick(j, ky, d.views_y())});
  return v;
}

Status evaluation_fits(const Display& d, std::size_t views) {
  const double need_gb = double(views) * d.lenses_x() * d.lenses_y() * 8.0 / (1 << 30);
  if (need_gb <= 12.0) return ok_status();
  char msg[160];
  std::snprintf(msg, sizeof msg, "%zu views of %dx%d need %.0f GB to evaluate (at most 12): evaluate a sample", views, d.lenses_x(),
                d.lenses_y(), need_gb);
  return Status::error(msg);
}

std::optional<EvalMethod> parse_eval_method(const std::string& name, WarpQuality plain) {
  for (const WarpQuality q : {WarpQuality::High, WarpQuality::Fast}) {
    const std::string suffix = std::string("-") + quality_name(q);
    if (name.size() <= suffix.size() || !name.ends_with(suffix)) continue;
    const std::optional<Method> m = parse_method(name.substr(0, name.size() - suffix.size()));
    if (!m || !warps(*m)) return std::nullopt;
    return EvalMethod{*m, q};
  }
  const std::optional<Method> m = parse_method(name);
  if (!m) return std::nullopt;
  return EvalMethod{*m, warps(*m) ? plain : WarpQuality::High};
}

std::string eval_method_name(const EvalMethod& m, WarpQuality plain) {
  return std::string(method_name(m.method)) + (warps(m.method) && m.quality != plain ? std::string("-") + quality_name(m.quality) : "");
}

std::vector<EvalCase> eval_cases(std::span<const EvalMethod> methods, WarpQuality plain, int ref_scale, int truth_supersample,
                                 std::span<const int> scales, std::span<const double> tolerances, const LodPolicy& lod) {
  std::vector<EvalCase> cases;
  auto add = [&](std::string name, EvalMethod m, int scale, bool sweep) {
    EvalCase c;
    c.name = std::move(name);
    c.settings.method = m.method;
    c.settings.quality = m.quality;
    c.settings.supersample = scale;
    c.settings.lod = lod;
    c.sweep = sweep;
    cases.push_back(std::move(c));
  };
  const WarpQuality other = plain == WarpQuality::Fast ? WarpQuality::High : WarpQuality::Fast;
  bool both = false;
  for (const EvalMethod& m : methods) {  // views/mvr_A_B.png is the ground truth's: MVR with the LOD is "mvr-lod"
    add(m.method != Method::Mvr ? eval_method_name(m, plain) : "mvr-lod", m, m.method != Method::Mvr ? ref_scale : truth_supersample, false);
    both |= m.method == Method::Mdibr && m.quality == other;
  }
  for (int s : scales) {
    if (s == ref_scale) continue;
    add("mdibr@" + std::to_string(s), {Method::Mdibr, plain}, s, true);
    if (both && s > 1)  // (at S = 1 both qualities are one warp)
      add(eval_method_name({Method::Mdibr, other}, plain) + "@" + std::to_string(s), {Method::Mdibr, other}, s, true);
  }
  for (double t : tolerances)
    for (Method m : {Method::Mvr, Method::Mdibr}) {
      char name[48];
      std::snprintf(name, sizeof name, "%s@lod%g", method_name(m), t);
      add(name, {m, warps(m) ? plain : WarpQuality::High}, warps(m) ? ref_scale : truth_supersample, true);
      cases.back().settings.lod.enabled = true;
      cases.back().settings.lod.view.tolerance_px = t;
    }
  return cases;
}

StatusOr<Evaluation> evaluate(const PointCloud& cloud, const Display& d, std::vector<ViewId> views, RenderSettings truth,
                    const std::vector<EvalCase>& cases, const std::function<void(const std::string&)>& say,
                    const BackendFactory& backend, const EvalViewSink& on_view, const Lod* levels) {
  PX_ASSERT(truth.method == Method::Mvr);
  truth.lod.enabled = false;
  Evaluation e;
  e.views = std::move(views);
  e.view_w = d.lenses_x();
  e.view_h = d.lenses_y();
  e.nx = d.views_x();
  e.ny = d.views_y();
  e.points = cloud.size();
  e.truth = truth;
  const std::size_t view_px = std::size_t(e.view_w) * e.view_h;
  // Where each view's pixels go in the per-view buffers.
  std::vector<std::size_t> slot(std::size_t(d.view_count()), 0);
  for (std::size_t i = 0; i < e.views.size(); ++i) slot[e.views[i].index(e.nx)] = i;
  const auto note = [&](const std::string& s) { if (say) say(s); };

  // Ground truth: MVR over every point, kept as luma for the evaluated views.
  note("ground truth (mvr, every point, " + std::to_string(truth.supersample) + "x" + std::to_string(truth.supersample) +
       " supersampled)");
  // The ground truth splats every point at a radius of its own: a cloud whose radii the level
  // of detail makes (FramePlacer::defer_radii) gets exact k-NN radii for it (scene.h).
  std::optional<PointCloud> with_radii;
  if (cloud.radius.size() != cloud.size()) {
    with_radii = cloud;
    with_radii->radius.clear();
    complete_attributes(*with_radii);
  }
  const PointCloud& truth_cloud = with_radii ? *with_radii : cloud;
  std::vector<float> truth_luma(e.views.size() * view_px);
  const auto backend_for = [&](const RenderSettings& s) -> StatusOr<std::unique_ptr<FrameBackend>> {
    if (!backend) return std::unique_ptr<FrameBackend>();
    return backend(s);
  };
  PX_ASSIGN_OR_RETURN(std::unique_ptr<FrameBackend> truth_backend, backend_for(truth));
  FrameRenderer truth_renderer(d, truth, false, std::move(truth_backend));
  const FrameReport& tr = truth_renderer.render_views(truth_cloud, e.views, [&](ViewId v, std::span<const Rgba8> c) {
    const std::vector<float> y = luma(c);
    std::copy(y.begin(), y.end(), truth_luma.begin() + std::ptrdiff_t(slot[v.index(e.nx)] * view_px));
  });
  e.truth_ms = tr.ms;
  e.truth_splatted = tr.points_splatted;

  std::vector<Rgba8> colors(e.views.size() * view_px);
  for (const EvalCase& c : cases) {
    const LodPolicy& lod = c.settings.lod;
    note(c.name + " (" + (warps(c.settings.method) ? "reference scale " : "supersample ") + std::to_string(c.settings.supersample) +
         (lod.enabled ? ", lod tolerance " + std::to_string(lod.view.tolerance_px) + " px" : std::string(", every point")) + ")");
    CaseResult r;
    r.c = c;
    PX_ASSIGN_OR_RETURN(std::unique_ptr<FrameBackend> case_backend, backend_for(c.settings));
    FrameRenderer renderer(d, c.settings, false, std::move(case_backend));
    const auto keep = [&](ViewId v, std::span<const Rgba8> col) {
      std::copy(col.begin(), col.end(), colors.begin() + std::ptrdiff_t(slot[v.index(e.nx)] * view_px));
    };
    const FrameReport& rep = levels && lod.enabled ? renderer.render_views(*levels, cloud.size(), e.views, keep)
                                                   : renderer.render_views(cloud, e.views, keep);
    if (on_view && !c.sweep)
      for (std::size_t i = 0; i < e.views.size(); ++i)
        on_view(c, e.views[i], std::span<const Rgba8>(colors.data() + i * view_px, view_px));
    const double build_ms = rep.stages.ms("lod");
    r.frame_ms = rep.ms - build_ms;
    if (rep.lod && !e.lod) {
      e.lod = shape_of(*rep.lod);
      e.lod_build_ms = build_ms;
    }
    r.points_splatted = rep.prr ? rep.prr->points : rep.points_splatted;  // (PRR on a backend: read once, here)
    r.stages = rep.stages;
    r.holes = rep.holes;
    r.ssim.assign(e.views.size(), 0.0);
    r.psnr.assign(e.views.size(), 0.0);
    tbb::parallel_for(std::size_t(0), e.views.size(), [&](std::size_t i) {
      const std::span<const float> t(truth_luma.data() + i * view_px, view_px);
      const std::vector<float> y = luma(std::span<const Rgba8>(colors.data() + i * view_px, view_px));
      r.ssim[i] = ssim(t, y, e.view_w, e.view_h);
      r.psnr[i] = psnr(t, y);
    });
    r.ssim_mean = mean(r.ssim);
    r.psnr_mean = mean(r.psnr);
    r.ssim_min = *std::min_element(r.ssim.begin(), r.ssim.end());
    r.psnr_min = *std::min_element(r.psnr.begin(), r.psnr.end());
    r.ssim_p5 = percentile(r.ssim, 0.05);
    r.worst = std::size_t(std::min_element(r.ssim.begin(), r.ssim.end()) - r.ssim.begin());
    if (!c.sweep) {
      r.worst_color.assign(colors.begin() + std::ptrdiff_t(r.worst * view_px), colors.begin() + std::ptrdiff_t((r.worst + 1) * view_px));
      const ViewId one[1] = {e.views[r.worst]};
      truth_renderer.render_views(truth_cloud, one, [&](ViewId, std::span<const Rgba8> col) { r.worst_truth.assign(col.begin(), col.end()); },
                                  false);
    }
    e.cases.push_back(std::move(r));
  }
  return e;
}

double heat_map_floor(const Evaluation& e) {
  double lo = 1.0;
  for (const CaseResult& r : e.cases) lo = std::min(lo, r.ssim_min);
  lo = std::floor(lo * 100.0) / 100.0;
  return lo >= 1.0 ? 0.99 : lo;
}

Image<Rgba8> ssim_heat_map(const Evaluation& e, const CaseResult& r, double lo) {
  std::vector<double> grid(std::size_t(e.nx) * e.ny, std::nan(""));
  for (std::size_t i = 0; i < e.views.size(); ++i) grid[e.views[i].index(e.nx)] = r.ssim[i];
  char title[128];
  std::snprintf(title, sizeof title, "SSIM %s: mean %.4f, min %.4f", r.c.name.c_str(), r.ssim_mean, r.ssim_min);
  return heat_map(grid, e.nx, e.ny, lo, 1.0, title);
}

Image<Rgba8> speed_vs_error_chart(const Evaluation& e) {
  std::vector<ChartPoint> chart{{e.truth_ms, 1.0, "MVR", 0}};
  for (std::size_t i = 0; i < e.cases.size(); ++i) {
    const CaseResult& r = e.cases[i];
    chart.push_back({r.frame_ms, r.ssim_mean, r.c.name, r.c.sweep ? 4 : int(i % 3) + 1});
  }
  char title[160];
  std::snprintf(title, sizeof title, "SPEED AGAINST ERROR, %zu VIEWS OF %dX%d", e.views.size(), e.view_w, e.view_h);
  return scatter_plot(chart, title, "MS PER FRAME (LOG)", "MEAN SSIM");
}

std::string speed_vs_error_csv(const Evaluation& e) {
  std::string csv = "method,ref_scale,lod_tolerance_px,frame_ms,points_splatted,ssim_mean,ssim_min,psnr_mean\nmvr," +
                    std::to_string(e.truth.supersample) + ",0," + std::to_string(e.truth_ms) + "," +
                    std::to_string(e.truth_splatted) + ",1,1,100\n";
  for (const CaseResult& r : e.cases) {
    const double tol = r.c.settings.lod.enabled ? r.c.settings.lod.view.tolerance_px : 0.0;
    csv += r.c.name + "," + std::to_string(r.c.settings.supersample) + "," + std::to_string(tol) + "," +
           std::to_string(r.frame_ms) + "," + std::to_string(r.points_splatted) + "," + std::to_string(r.ssim_mean) + "," +
           std::to_string(r.ssim_min) + "," + std::to_string(r.psnr_mean) + "\n";
  }
  return csv;
}

}  // namespace px
