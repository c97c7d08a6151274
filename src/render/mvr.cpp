#include "render/mvr.h"

#include <algorithm>
#include <atomic>
#include <vector>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

namespace px {
namespace {

// Views are splatted in batches of a few views of one row, walking the points in chunks:
// a chunk (kChunk points x 32 bytes) stays in L1/L2 while it is splatted into every view of
// the batch, so the point arrays stream from memory once per batch, not once per view.
constexpr int kBatch = 8;
constexpr std::size_t kChunk = 2048;

}  // namespace

ViewSet render_mvr_views(const SplatPoints& pts, const Display& d, const RenderSettings& settings,
                         const Progress& progress) {
  const int S = settings.supersample;
  PX_ASSERT(pts.supersample == S);
  ViewSet views(d);
  const int nx = d.views_x(), ny = d.views_y();
  const int batches_per_row = (nx + kBatch - 1) / kBatch;
  const int sw = d.lenses_x() * S, sh = d.lenses_y() * S;
  tbb::enumerable_thread_specific<std::vector<SplatTarget>> scratch(
      [] { return std::vector<SplatTarget>(kBatch); });
  std::atomic<std::size_t> done{0};
  const std::size_t total = std::size_t(nx) * ny;

  tbb::parallel_for(0, batches_per_row * ny, [&](int task) {
    const int b = task / batches_per_row;
    const int a0 = (task % batches_per_row) * kBatch, a1 = std::min(nx, a0 + kBatch);
    std::vector<SplatTarget>& targets = scratch.local();
    for (int a = a0; a < a1; ++a) targets[a - a0].reset(sw, sh, settings.background);
    const double sy = d.slope_y(b);
    for (std::size_t c = 0; c < pts.size(); c += kChunk) {
      const std::size_t c1 = std::min(pts.size(), c + kChunk);
      for (int a = a0; a < a1; ++a) splat_points(pts, c, c1, d.slope_x(a), sy, targets[a - a0]);
    }
    for (int a = a0; a < a1; ++a) resolve_view(targets[a - a0], S, views.view({a, b}), {});
    const std::size_t now = done.fetch_add(std::size_t(a1 - a0)) + std::size_t(a1 - a0);
    if (progress) progress(now, total);
  });
  return views;
}

Frame render_mvr(const PointCloud& cloud, const Display& d, const RenderSettings& settings,
                 StageTimer& timer, const Progress& progress) {
  Frame f;
  SplatPoints pts = timer.time("prepare", [&] { return prepare_splat_points(cloud, d, settings.supersample); });
  f.points_splatted = pts.size();
  f.views = timer.time("splat", [&] { return render_mvr_views(pts, d, settings, progress); });
  f.eia = timer.time("interleave", [&] { return interleave(d, f.views, settings.background); });
  return f;
}

}  // namespace px
