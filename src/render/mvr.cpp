#include "render/mvr.h"

#include <algorithm>
#include <atomic>
#include <optional>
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

struct Scratch {
  std::vector<SplatTarget> targets = std::vector<SplatTarget>(kBatch);
  std::vector<ViewSelection> selection = std::vector<ViewSelection>(kBatch);
  std::vector<std::size_t> cursor = std::vector<std::size_t>(kBatch);
  std::vector<Rgba8> color;
};

}  // namespace

struct MvrWorkspace::Impl {
  tbb::enumerable_thread_specific<Scratch> scratch;
  std::vector<std::pair<std::size_t, std::size_t>> batches;
};

MvrWorkspace::MvrWorkspace() : impl_(std::make_unique<Impl>()) {}
MvrWorkspace::~MvrWorkspace() = default;
MvrWorkspace::MvrWorkspace(MvrWorkspace&&) noexcept = default;
MvrWorkspace& MvrWorkspace::operator=(MvrWorkspace&&) noexcept = default;

std::size_t render_mvr_views(const ViewPoints& points, const Display& d, const RenderSettings& settings,
                             std::span<const ViewId> views, const ColorSink& sink, MvrWorkspace* workspace,
                             const Progress& progress) {
  std::optional<MvrWorkspace> local;
  MvrWorkspace::Impl& ws = workspace ? workspace->impl() : local.emplace().impl();
  const int S = settings.supersample;
  PX_ASSERT(points.supersample() == S);
  const int sw = d.lenses_x() * S, sh = d.lenses_y() * S;
  // Batches: runs of up to kBatch consecutive list entries in one view row.
  std::vector<std::pair<std::size_t, std::size_t>>& batches = ws.batches;
  batches.clear();
  for (std::size_t i = 0; i < views.size();) {
    std::size_t j = i + 1;
    while (j < views.size() && j - i < std::size_t(kBatch) && views[j].b == views[i].b) ++j;
    batches.emplace_back(i, j);
    i = j;
  }
  tbb::enumerable_thread_specific<Scratch>& scratch = ws.scratch;
  std::atomic<std::size_t> done{0}, splatted{0};
  tbb::parallel_for(std::size_t(0), batches.size(), [&](std::size_t task) {
    const auto [i0, i1] = batches[task];
    const std::size_t n = i1 - i0;
    Scratch& s = scratch.local();
    const double sy = d.slope_y(views[i0].b);
    std::size_t lo = SIZE_MAX, hi = 0;
    for (std::size_t i = 0; i < n; ++i) {
      s.targets[i].reset(sw, sh, settings.background);
      points.select(d.slope_x(views[i0 + i].a), sy, {}, s.selection[i]);
      s.cursor[i] = 0;
      splatted += s.selection[i].points();
      if (!s.selection[i].ranges.empty()) {
        lo = std::min(lo, s.selection[i].ranges.front().first);
        hi = std::max(hi, s.selection[i].ranges.back().second);
      }
    }
    // Walk the index space in chunks, each splatted into every view of the batch that
    // selected part of it (views of one batch select from the same level, or close ones).
    for (std::size_t c = lo; c < hi; c += kChunk) {
      const std::size_t c1 = std::min(hi, c + kChunk);
      for (std::size_t i = 0; i < n; ++i) {
        const ViewSelection& sel = s.selection[i];
        std::size_t& k = s.cursor[i];
        while (k < sel.ranges.size() && sel.ranges[k].second <= c) ++k;
        for (std::size_t r = k; r < sel.ranges.size() && sel.ranges[r].first < c1; ++r)
          splat_points(*sel.pts, std::max(c, sel.ranges[r].first), std::min(c1, sel.ranges[r].second),
                       d.slope_x(views[i0 + i].a), sy, s.targets[i]);
      }
    }
    s.color.resize(std::size_t(d.lenses_x()) * d.lenses_y());
    for (std::size_t i = 0; i < n; ++i) {
      resolve_view(s.targets[i], S, s.color);
      sink(views[i0 + i], s.color);
    }
    const std::size_t now = done.fetch_add(n) + n;
    if (progress) progress(now, views.size());
  });
  return splatted;
}

}  // namespace px
