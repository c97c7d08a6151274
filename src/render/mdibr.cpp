#include "render/mdibr.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "warp/area_warp.h"
#include "warp/warp.h"

namespace px {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
// The area warp: a view pixel less covered than this is a hole (partly: what covers it stays
// in front of the filling). On 256 views at 48 x 27, before the background plane's rule
// below, 0.99 scored 0.0044 (default scene) and 0.0051 (dragon) SSIM above 0.5, which
// stretches a half-covered pixel's colour over the whole; 0.95 and 0.999 within 0.0007.
constexpr float kCovered = 0.99f;

// A reference: row-major, q_background where nothing was splatted.
using Ref = ReferenceView;

// Returns the number of points splatted. t and sel are scratch, kept between frames.
// w x h: the view's frame and the margin around it (subpixels).
std::size_t splat_reference(const ViewPoints& points, int w, int h, Margin margin, double sx, double sy, Rgba8 background,
                            float q_bg, SplatTarget& t, ViewSelection& sel, Ref& out) {
  t.reset(w, h, background);
  points.select(sx, sy, margin, sel);
  for (const auto& [b, e] : sel.ranges) splat_points(*sel.pts, b, e, sx, sy, t, margin);
  out.sx = sx;
  out.sy = sy;
  out.margin = margin;
  out.image.resize(h, w);
  for (std::size_t k = 0; k < t.key.data.size(); ++k) {
    const float q = key_depth(t.key.data[k]);
    out.image.q[k] = q < kInf ? q : q_bg;
    out.image.color[k] = key_color(t.key.data[k]);
  }
  return sel.points();
}

// The reference at view resolution from one splatted f x finer (hole filling's and the next
// frame's): colours box-filtered f x f, the depth the median of the f x f (the surface under
// most of the pixel).
void downsample_reference(const Ref& fine, int f, Ref& out) {
  const int w = fine.image.length / f, h = fine.image.lines / f;
  out.sx = fine.sx;
  out.sy = fine.sy;
  out.margin = {fine.margin.x / f, fine.margin.y / f};
  out.image.resize(h, w);
  const unsigned n = unsigned(f * f), half = n / 2;
  std::array<float, 256> qs;
  PX_ASSERT(n <= qs.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      unsigned r = 0, g = 0, bl = 0, m = 0;
      for (int yy = y * f; yy < (y + 1) * f; ++yy)
        for (int xx = x * f; xx < (x + 1) * f; ++xx) {
          const std::size_t k = std::size_t(yy) * fine.image.length + std::size_t(xx);
          const Rgba8 c = fine.image.color[k];
          r += red(c); g += green(c); bl += blue(c);
          qs[m++] = fine.image.q[k];
        }
      std::nth_element(qs.begin(), qs.begin() + m / 2, qs.begin() + m);
      const std::size_t k = std::size_t(y) * w + std::size_t(x);
      out.image.q[k] = qs[m / 2];
      out.image.color[k] = pack_rgba(std::uint8_t((r + half) / n), std::uint8_t((g + half) / n), std::uint8_t((bl + half) / n));
    }
}

// One pass over all lines of the sources: out line l (n samples) = warp of a line l and b
// line l, whose sample `origin` lands on the target's first (their margin).
void warp_pass(const LineImage& a, float shift_a, const LineImage* b, float shift_b, float weight_b, int n, int origin, float join,
               bool paper, WarpScratch& scratch, LineImage& out) {
  out.resize(a.lines, n);
  for (int l = 0; l < a.lines; ++l) {
    const WarpSource sa{a.q_line(l), a.c_line(l), shift_a, paper, a.joins_line(l), a.length, origin};
    const WarpSource sb =
        b ? WarpSource{b->q_line(l), b->c_line(l), shift_b, paper, b->joins_line(l), b->length, origin} : WarpSource{};
    warp_lines(sa, sb, weight_b, n, join, scratch, out.q_line(l), out.c_line(l));
  }
}

// Columns of views per task: their views of one row are finished one after another, so
// the EIA pixels they write (adjacent under every lens) share cache lines.
constexpr int kColumnBlock = 8;

struct ThreadState {
  WarpScratch scratch;
  LineImage row_major, target;
  std::vector<LineImage> top, bottom;  // one per column of the block
  AreaViewsScratch area;
  CoverageImage area_front, area_back;
  std::vector<Premul> premul, view_c;  // view_c, view_q: warped views, column-major (area_view)
  std::vector<float> view_q;
  struct Layers { CoverageImage front, back; };
  std::vector<Layers> area_top, area_bottom;  // one per column of the block
  HoleScratch holes;
  std::vector<Rgba8> color;
  std::vector<float> depth;
  WarpStats stats;
  double ms_horizontal = 0, ms_vertical = 0, ms_fill = 0, ms_resolve = 0;
};

// A premultiplied colour laid over an opaque one.
Rgba8 over(const Premul& p, Rgba8 under) {
  const float rest = 1.0f - p.a;
  return pack_rgba(std::uint8_t(std::min(255.0f, p.r + rest * float(red(under)) + 0.5f)),
                   std::uint8_t(std::min(255.0f, p.g + rest * float(green(under)) + 0.5f)),
                   std::uint8_t(std::min(255.0f, p.b + rest * float(blue(under)) + 0.5f)));
}

// Box filter S x S of a filled target (column-major: sample (x, y) at x * H + y) into the
// view's colour and depth (row-major, L_x x L_y): the depth is the farthest surface under
// the pixel, +inf where it shows only background, NaN where a hole was filled with a surface.
void resolve_warped(const LineImage& target, const std::vector<std::uint8_t>& hole_mask, int S, int Lx, int Ly, float q_bg,
                    std::vector<Rgba8>& color, std::vector<float>& depth) {
  const std::size_t H = std::size_t(target.length);
  color.resize(std::size_t(Lx) * Ly);
  depth.resize(color.size());
  const unsigned n = unsigned(S * S), half = n / 2;
  for (int l = 0; l < Lx; ++l)
    for (int m = 0; m < Ly; ++m) {
      unsigned r = 0, g = 0, bl = 0;
      float far = -kInf;
      bool hole = false;
      for (int x = l * S; x < (l + 1) * S; ++x) {
        const std::size_t k0 = std::size_t(x) * H + std::size_t(m) * S;
        for (std::size_t k = k0; k < k0 + std::size_t(S); ++k) {
          const Rgba8 c = target.color[k];
          r += red(c); g += green(c); bl += blue(c);
          const float q = target.q[k];
          const bool surface = q < q_bg;  // not background
          hole |= hole_mask[k] && surface;
          far = surface ? std::max(far, q) : far;
        }
      }
      color[std::size_t(m) * Lx + l] = pack_rgba(std::uint8_t((r + half) / n), std::uint8_t((g + half) / n), std::uint8_t((bl + half) / n));
      depth[std::size_t(m) * Lx + l] = hole ? std::numeric_limits<float>::quiet_NaN() : far > -kInf ? far : kInf;
    }
}

}  // namespace

struct WarpWorkspace::Impl {
  tbb::enumerable_thread_specific<ThreadState> threads;
  std::vector<SplatTarget> targets;
  std::vector<ViewSelection> selections;
  std::vector<Ref> refs;  // this frame's, when the caller keeps none
  std::vector<Ref> fine;  // the area warp's references, R x finer than the views
  std::vector<ViewId> all_views;
  ViewColumns columns;
};

WarpWorkspace::WarpWorkspace() : impl_(std::make_unique<Impl>()) {}
WarpWorkspace::~WarpWorkspace() = default;
WarpWorkspace::WarpWorkspace(WarpWorkspace&&) noexcept = default;
WarpWorkspace& WarpWorkspace::operator=(WarpWorkspace&&) noexcept = default;

namespace {

// A frame of a warping method as both qualities run it: the plan, the views by column, the
// references (the caller's storage when it keeps them), the previous frame and the sink.
struct WarpRun {
  const ViewPoints& points;
  const Display& d;
  const RenderSettings& settings;
  const WarpPlan& plan;
  const PreviousFrame& prev;
  const ViewSink& sink;
  WarpWorkspace::Impl& ws;
  std::vector<Ref>& refs;
  std::size_t view_px;  // L_x L_y
};

// The frame's walk, shared by both qualities (Path: HighPath or AreaPath, what differs): the
// references splatted in parallel, then blocks of adjacent view columns in parallel, each
// column's horizontal pass once, then its views row by row: vertical pass, hole filling,
// resolve, the sink. Stage times (the threads' time per stage, scaled to the wall clock) go to
// timer.
template <class Path>
WarpStats warp_frame(const WarpRun& run, Path& path, StageTimer& timer) {
  const WarpPlan& plan = run.plan;
  const Display& d = run.d;
  WarpWorkspace::Impl& ws = run.ws;
  const auto& columns = ws.columns.columns;
  const int nx = d.views_x();

  // References, splatted into the caller's storage when it keeps them (the previous frame's
  // buffers come back that way, so a stream of frames reuses them).
  const auto t_ref = std::chrono::steady_clock::now();
  run.refs.resize(plan.n_refs);
  ws.targets.resize(plan.n_refs);
  ws.selections.resize(plan.n_refs);
  path.prepare_references();
  std::array<std::size_t, 4> splatted{};
  tbb::parallel_for(0, int(plan.n_refs), [&](int r) { splatted[std::size_t(r)] = path.splat_reference(std::size_t(r)); });
  WarpStats total;
  for (std::size_t n : splatted) total.points_splatted += n;
  timer.add("references", ms_since(t_ref));

  HoleFillContext fill{run.refs, run.prev.refs, plan.g.kx, plan.g.ky, plan.g.join, plan.g.q_background, run.settings.background};
  if (!run.prev.empty()) PX_ASSERT(run.prev.depth.size() == run.view_px * std::size_t(nx) * d.views_y());
  for (ThreadState& ts : ws.threads) {
    ts.stats = WarpStats{};
    ts.ms_horizontal = ts.ms_vertical = ts.ms_fill = ts.ms_resolve = 0;
  }
  const auto t_warp = std::chrono::steady_clock::now();
  const std::size_t n_blocks = (columns.size() + kColumnBlock - 1) / kColumnBlock;
  tbb::parallel_for(std::size_t(0), n_blocks, [&](std::size_t block) {
    ThreadState& ts = ws.threads.local();
    const std::size_t c0 = block * kColumnBlock, c1 = std::min(columns.size(), c0 + kColumnBlock);
    path.start_block(ts);
    auto t0 = std::chrono::steady_clock::now();
    std::size_t rows = 0;
    for (std::size_t c = c0; c < c1; ++c) {
      path.horizontal(ts, c - c0, d.slope_x(columns[c].first));
      rows = std::max(rows, columns[c].second.size());
    }
    ts.ms_horizontal += ms_since(t0);
    // Row by row over the block's columns, `group` rows at a time (the area warp's vertical
    // pass warps a column's views kAreaViews rows at once; they share the sources).
    const std::size_t group = path.group(rows);
    for (std::size_t k0 = 0; k0 < rows; k0 += group) {
      const std::size_t k1 = std::min(rows, k0 + group);
      t0 = std::chrono::steady_clock::now();
      for (std::size_t c = c0; c < c1; ++c)
        if (k0 < columns[c].second.size()) path.vertical_group(ts, c - c0, columns[c].second, k0, std::min(k1, columns[c].second.size()));
      ts.ms_vertical += ms_since(t0);
      for (std::size_t k = k0; k < k1; ++k) {
        for (std::size_t c = c0; c < c1; ++c) {
          if (k >= columns[c].second.size()) continue;
          const int a = columns[c].first, b = columns[c].second[k];
          const double sx = d.slope_x(a), sy = d.slope_y(b);
          t0 = std::chrono::steady_clock::now();
          path.vertical(ts, c - c0, k - k0, sy);
          ts.ms_vertical += ms_since(t0);
          t0 = std::chrono::steady_clock::now();
          const std::span<const float> prev_view =
              run.prev.empty() ? std::span<const float>()
                               : std::span<const float>(run.prev.depth.data() + ViewId{a, b}.index(nx) * run.view_px, run.view_px);
          if (plan.fill_holes) {
            ts.stats.holes.add(fill_holes(ts.target, sx, sy, plan.S, prev_view, d.lenses_x(), d.lenses_y(), fill, ts.holes));
          } else {
            ts.holes.mask.assign(ts.target.q.size(), 0);
            for (std::size_t i = 0; i < ts.target.q.size(); ++i)
              if (!(ts.target.q[i] < kInf)) { ts.target.color[i] = run.settings.background; ts.holes.mask[i] = 1; ++ts.stats.holes.holes; }
          }
          ts.ms_fill += ms_since(t0);
          t0 = std::chrono::steady_clock::now();
          path.resolve(ts, c - c0, k - k0);
          run.sink({a, b}, ts.color, ts.depth);  // (a frame's sink writes the view under its lenses)
          ts.ms_resolve += ms_since(t0);
        }
      }
    }
  });
  const double wall = ms_since(t_warp);
  double ms_horizontal = 0, ms_vertical = 0, ms_fill = 0, ms_resolve = 0;
  for (const ThreadState& ts : ws.threads) {
    total.holes.add(ts.stats.holes);
    ms_horizontal += ts.ms_horizontal;
    ms_vertical += ts.ms_vertical;
    ms_fill += ts.ms_fill;
    ms_resolve += ts.ms_resolve;
  }
  const double cpu = ms_horizontal + ms_vertical + ms_fill + ms_resolve;
  const double scale = cpu > 0 ? wall / cpu : 0.0;  // threads' time -> share of the wall time
  timer.add("warp_horizontal", ms_horizontal * scale);
  timer.add("warp_vertical", ms_vertical * scale);
  timer.add("fill_holes", ms_fill * scale);
  timer.add("resolve", ms_resolve * scale);
  return total;
}

// Calls pass(a, b, top) for the top pair of references and the bottom pair (b: the pair's
// right-hand reference), or for dibr's one reference alone (b null): the horizontal pass's
// sources, on either path.
template <class Pass>
void each_reference_pair(bool single, const Pass& pass) {
  if (single) {
    pass(std::size_t(0), nullptr, true);
    return;
  }
  const std::size_t tr = index_of(Corner::TopRight), br = index_of(Corner::BottomRight);
  pass(index_of(Corner::TopLeft), &tr, true);
  pass(index_of(Corner::BottomLeft), &br, false);
}

// High quality: references splatted and warped at S x the view size, each view box-filtered
// S x S.
struct HighPath {
  const WarpRun& run;

  void prepare_references() {}
  std::size_t splat_reference(std::size_t i) {
    const WarpPlan& p = run.plan;
    Ref& ref = run.refs[i];
    const std::size_t n = ::px::splat_reference(run.points, p.splat_w, p.splat_h, p.splat_margin, p.refs[i].sx, p.refs[i].sy,
                                                run.settings.background, p.g.q_background, run.ws.targets[i], run.ws.selections[i], ref);
    mark_joins(ref.image, p.g.join);  // once; every column warps each reference
    return n;
  }
  void start_block(ThreadState& ts) {
    ts.top.resize(kColumnBlock);
    ts.bottom.resize(kColumnBlock);
  }
  // The references' rows warped to the column at slope sx (top pair and bottom pair, or
  // dibr's one), every row, the margin's too (the vertical pass brings them onto the view),
  // each to the view's width; transposed so columns are lines.
  void horizontal(ThreadState& ts, std::size_t slot, double sx) {
    const WarpPlan& p = run.plan;
    const auto pass = [&](std::size_t l, const std::size_t* r, bool top) {
      const Ref& ra = run.refs[l];
      const Ref* rb = r ? &run.refs[*r] : nullptr;
      const PassSources ps = p.horizontal(sx, top);
      warp_pass(ra.image, ps.shift_a, rb ? &rb->image : nullptr, ps.shift_b, ps.weight_b, p.row_w, ra.margin.x, p.g.join, p.paper,
                ts.scratch, ts.row_major);
      LineImage& out = (top ? ts.top : ts.bottom)[slot];
      transpose(ts.row_major, out);
      mark_joins(out, p.g.join);  // once; every view of the column warps it
    };
    each_reference_pair(p.single, pass);
  }
  std::size_t group(std::size_t rows) const { return std::max<std::size_t>(rows, 1); }
  void vertical_group(ThreadState&, std::size_t, const std::vector<int>&, std::size_t, std::size_t) {}
  // Vertical pass: v moves by -(s_y - s_y,src) q k_y (rows grow downwards).
  void vertical(ThreadState& ts, std::size_t slot, std::size_t, double sy) {
    const WarpPlan& p = run.plan;
    const PassSources ps = p.vertical(sy);
    warp_pass(ts.top[slot], ps.shift_a, p.single ? nullptr : &ts.bottom[slot], ps.shift_b, ps.weight_b, p.g.H, p.margin.y, p.g.join,
              p.paper, ts.scratch, ts.target);
  }
  void resolve(ThreadState& ts, std::size_t, std::size_t) {
    resolve_warped(ts.target, ts.holes.mask, run.plan.S, run.d.lenses_x(), run.d.lenses_y(), run.plan.g.q_background, ts.color,
                   ts.depth);
  }
};

// Fast quality, the area warp: references splatted R x finer than the views and warped at the
// view's own resolution with exact area weights; the horizontal pass at the references'
// resolution, then split into view pixels of two layers, so that an edge pixel's two surfaces
// move apart in the vertical pass; no box filter.
struct AreaPath {
  const WarpRun& run;

  void prepare_references() { run.ws.fine.resize(run.plan.n_refs); }
  std::size_t splat_reference(std::size_t i) {
    const WarpPlan& p = run.plan;
    Ref& fine = run.ws.fine[i];
    const std::size_t n = ::px::splat_reference(run.points, p.splat_w, p.splat_h, p.splat_margin, p.refs[i].sx, p.refs[i].sy,
                                                run.settings.background, p.g.q_background, run.ws.targets[i], run.ws.selections[i], fine);
    downsample_reference(fine, p.R, run.refs[i]);
    mark_joins(fine.image, p.join_fine);  // once, as high does
    return n;
  }
  void start_block(ThreadState& ts) {
    ts.area_top.resize(kColumnBlock);
    ts.area_bottom.resize(kColumnBlock);
    ts.view_q.resize(std::size_t(kColumnBlock) * kAreaViews * run.view_px);
    ts.view_c.resize(ts.view_q.size());
  }
  void horizontal(ThreadState& ts, std::size_t slot, double sx) {
    const WarpPlan& p = run.plan;
    const int Lx = run.d.lenses_x();
    const auto pass = [&](std::size_t l, const std::size_t* r, bool top) {
      const Ref& ra = run.ws.fine[l];
      const Ref* rb = r ? &run.ws.fine[*r] : nullptr;
      const PassSources ps = p.horizontal(sx, top);
      warp_pass(ra.image, ps.shift_a, rb ? &rb->image : nullptr, ps.shift_b, ps.weight_b, p.row_w, ra.margin.x, p.join_fine, p.paper,
                ts.scratch, ts.row_major);
      ThreadState::Layers& out = (top ? ts.area_top : ts.area_bottom)[slot];
      const int rows_fine = ts.row_major.lines, n_fine = ts.row_major.length;
      ts.area_front.resize(rows_fine, Lx);
      ts.area_back.resize(rows_fine, Lx);
      ts.premul.resize(std::size_t(n_fine));
      for (int y = 0; y < rows_fine; ++y) {
        const float* q = ts.row_major.q_line(y);
        const Rgba8* rgb = ts.row_major.c_line(y);
        for (int i = 0; i < n_fine; ++i)  // a hole (q = +inf) covers nothing
          ts.premul[std::size_t(i)] = q[i] < kInf ? Premul{float(red(rgb[i])), float(green(rgb[i])), float(blue(rgb[i])), 1.0f} : Premul{};
        split_layers(q, ts.premul.data(), Lx, p.R, p.g.join, ts.area_front.q_line(y), ts.area_front.c_line(y), ts.area_back.q_line(y),
                     ts.area_back.c_line(y));
      }
      transpose(ts.area_front, out.front);
      transpose(ts.area_back, out.back);
      prepare_lines(out.front, p.join_fine);  // once; every view of the column warps them
      prepare_lines(out.back, p.join_fine);
    };
    each_reference_pair(p.single, pass);
  }
  std::size_t group(std::size_t) const { return std::size_t(kAreaViews); }
  // Where view v of the group of column slot `slot` is warped to (ts.view_q / view_c).
  std::size_t view_at(std::size_t slot, std::size_t v) const { return (slot * kAreaViews + v) * run.view_px; }
  // The vertical pass of views [k0, k1) of column slot `slot` (rows[k]: their rows) at view
  // resolution, all at once: they warp the same top and bottom layers, only their shifts and
  // weights differ (area_warp_views: one AVX-512 lane a view). Each column of the layers to
  // the views' L_y pixels; view k - k0 lands at view_at.
  void vertical_group(ThreadState& ts, std::size_t slot, const std::vector<int>& rows, std::size_t k0, std::size_t k1) {
    const WarpPlan& p = run.plan;
    const int Lx = run.d.lenses_x(), Ly = run.d.lenses_y();
    const ThreadState::Layers& top = ts.area_top[slot];
    const ThreadState::Layers& bottom = ts.area_bottom[slot];
    const int n_views = int(k1 - k0);
    std::array<float, kAreaViews> shift_top{}, shift_bottom{}, weight_b{};
    for (int v = 0; v < n_views; ++v) {
      const double sy = run.d.slope_y(rows[k0 + std::size_t(v)]);
      shift_top[std::size_t(v)] = float(-(sy - p.sy_top) * p.g.ky);
      shift_bottom[std::size_t(v)] = p.single ? 0.0f : float(-(sy - p.sy_bottom) * p.g.ky);
      weight_b[std::size_t(v)] = p.vertical(sy).weight_b;
    }
    std::array<float*, kAreaViews> out_q{};
    std::array<Premul*, kAreaViews> out_c{};
    for (int x = 0; x < Lx; ++x) {
      for (int v = 0; v < n_views; ++v) {
        const std::size_t o = view_at(slot, std::size_t(v)) + std::size_t(x) * Ly;
        out_q[std::size_t(v)] = ts.view_q.data() + o;
        out_c[std::size_t(v)] = ts.view_c.data() + o;
      }
      const auto line = [&](const CoverageImage& img) {
        AreaLine l = img.line(x);
        l.origin = float(p.guard.y);  // the references' margin, view pixels
        return l;
      };
      const AreaSource st{line(top.front), line(top.back), 0.0f};
      const AreaSource sb = p.single ? AreaSource{} : AreaSource{line(bottom.front), line(bottom.back), 0.0f};
      area_warp_views(st, sb, shift_top.data(), shift_bottom.data(), weight_b.data(), n_views, Ly, p.R, p.g.join, ts.area, out_q.data(),
                      out_c.data());
    }
  }
  // One view of the group (warped by vertical_group) into ts.target: coverage to holes.
  void vertical(ThreadState& ts, std::size_t slot, std::size_t v, double) {
    const std::size_t view = view_at(slot, v);
    const float q_bg = run.plan.g.q_background;
    const float* const view_q = ts.view_q.data() + view;
    const Premul* const view_c = ts.view_c.data() + view;
    // Pixels not wholly covered are holes: hole filling finds what their uncovered part
    // shows (resolve: laid under what covers the rest). On 256 views this and the rule for
    // the background plane score 0.0004 (default scene, minimum +0.019) and 0.0022 (dragon)
    // above filling every partly covered pixel (docs/performance.md).
    LineImage& target = ts.target;
    target.resize(run.d.lenses_x(), run.d.lenses_y());
    for (std::size_t i = 0; i < run.view_px; ++i) {
      const Premul c = view_c[i];
      if (c.a >= 0.5f && c.a < kCovered && !(view_q[i] < q_bg)) {
        // Mostly the background plane: the rest is background too (hole filling would see a
        // gap bounded by the surface beside it, and copy that surface in).
        target.q[i] = view_q[i];
        target.color[i] = over(c, run.settings.background);
      } else if (c.a < kCovered) {
        target.q[i] = kInf;
      } else {
        target.q[i] = view_q[i];
        target.color[i] = over(Premul{c.r / c.a, c.g / c.a, c.b / c.a, 1.0f}, 0);
      }
    }
  }
  // The view from its filled target: what covers a hole's pixel over what the filling found;
  // the depth as resolve_warped gives it.
  void resolve(ThreadState& ts, std::size_t slot, std::size_t v) {
    const float q_bg = run.plan.g.q_background;
    const Premul* const view_c = ts.view_c.data() + view_at(slot, v);
    const int Lx = run.d.lenses_x(), Ly = run.d.lenses_y();
    ts.color.resize(run.view_px);
    ts.depth.resize(run.view_px);
    for (int x = 0; x < Lx; ++x)
      for (int y = 0; y < Ly; ++y) {
        const std::size_t i = std::size_t(x) * Ly + std::size_t(y), o = std::size_t(y) * Lx + std::size_t(x);
        const bool hole = ts.holes.mask[i];
        ts.color[o] = hole ? over(view_c[i], ts.target.color[i]) : ts.target.color[i];
        const float q = ts.target.q[i];
        ts.depth[o] = !(q < q_bg) ? kInf : hole ? std::numeric_limits<float>::quiet_NaN() : q;
      }
  }
};

WarpStats warp_views_high(const WarpRun& run, StageTimer& timer) {
  HighPath path{run};
  return warp_frame(run, path, timer);
}

WarpStats warp_views_fast(const WarpRun& run, StageTimer& timer) {
  AreaPath path{run};
  return warp_frame(run, path, timer);
}

}  // namespace

WarpStats render_warped_views(const ViewPoints& points, const Display& d, const RenderSettings& settings, const WarpPlan& plan,
                              std::span<const ViewId> views, const PreviousFrame& prev, const ViewSink& sink, StageTimer& timer,
                              std::vector<ReferenceView>* refs_out, WarpWorkspace* workspace) {
  PX_ASSERT(warps(settings.method) && plan.method == settings.method);
  PX_ASSERT(points.supersample() == plan.R);
  std::optional<WarpWorkspace> local;
  WarpWorkspace::Impl& ws = workspace ? workspace->impl() : local.emplace().impl();
  if (views.empty()) {
    ws.all_views.clear();
    for (int b = 0; b < d.views_y(); ++b)
      for (int a = 0; a < d.views_x(); ++a) ws.all_views.push_back({a, b});
    views = ws.all_views;
  }
  ws.columns.assign(views, d.views_x());  // (kept between frames: no allocation)
  const WarpRun run{points, d, settings, plan, prev, sink, ws, refs_out ? *refs_out : ws.refs, std::size_t(d.lenses_x()) * d.lenses_y()};
  return plan.area ? warp_views_fast(run, timer) : warp_views_high(run, timer);
}

}  // namespace px
