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

void render_mvr_selected(const SplatPoints& pts, const Display& d, const RenderSettings& settings,
                         std::span<const ViewId> views,
                         const std::function<void(ViewId, std::span<const Rgba8>)>& sink, const Progress& progress) {
  const int S = settings.supersample;
  PX_ASSERT(pts.supersample == S);
  const int sw = d.lenses_x() * S, sh = d.lenses_y() * S;
  // Batches: runs of up to kBatch consecutive list entries in one view row.
  std::vector<std::pair<std::size_t, std::size_t>> batches;
  for (std::size_t i = 0; i < views.size();) {
    std::size_t j = i + 1;
    while (j < views.size() && j - i < std::size_t(kBatch) && views[j].b == views[i].b) ++j;
    batches.emplace_back(i, j);
    i = j;
  }
  struct Scratch {
    std::vector<SplatTarget> targets = std::vector<SplatTarget>(kBatch);
    std::vector<Rgba8> color;
  };
  tbb::enumerable_thread_specific<Scratch> scratch;
  std::atomic<std::size_t> done{0};
  tbb::parallel_for(std::size_t(0), batches.size(), [&](std::size_t task) {
    const auto [i0, i1] = batches[task];
    Scratch& s = scratch.local();
    for (std::size_t i = i0; i < i1; ++i) s.targets[i - i0].reset(sw, sh, settings.background);
    const double sy = d.slope_y(views[i0].b);
    for (std::size_t c = 0; c < pts.size(); c += kChunk) {
      const std::size_t c1 = std::min(pts.size(), c + kChunk);
      for (std::size_t i = i0; i < i1; ++i) splat_points(pts, c, c1, d.slope_x(views[i].a), sy, s.targets[i - i0]);
    }
    s.color.resize(std::size_t(d.lenses_x()) * d.lenses_y());
    for (std::size_t i = i0; i < i1; ++i) {
      resolve_view(s.targets[i - i0], S, s.color);
      sink(views[i], s.color);
    }
    const std::size_t now = done.fetch_add(i1 - i0) + (i1 - i0);
    if (progress) progress(now, views.size());
  });
}

ViewSet render_mvr_views(const SplatPoints& pts, const Display& d, const RenderSettings& settings,
                         const Progress& progress) {
  ViewSet views(d);
  std::vector<ViewId> all;
  all.reserve(std::size_t(d.view_count()));
  for (int b = 0; b < d.views_y(); ++b)
    for (int a = 0; a < d.views_x(); ++a) all.push_back({a, b});
  render_mvr_selected(pts, d, settings, all, [&](ViewId v, std::span<const Rgba8> c) {
    std::copy(c.begin(), c.end(), views.view(v).begin());
  }, progress);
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
