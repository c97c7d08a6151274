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
// Neighbouring samples belong to one surface when their depths differ by at most this
// many pixel footprints (a surface inclined up to ~72 degrees to the panel); the same
// bound decides when two references see the same surface.
constexpr float kSurfaceSlope = 3.0f;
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

bool uses_area_warp(const RenderSettings& s) {
  return warps(s.method) && s.quality == WarpQuality::Fast && s.supersample > 1 && s.method != Method::MdibrPaper;
}

WarpGeometry warp_geometry(const ViewPoints& points, const Display& d, int S) {
  WarpGeometry g;
  g.W = d.lenses_x() * S;
  g.H = d.lenses_y() * S;
  g.kx = float(g.W / d.zpp_width_m());
  g.ky = float(g.H / d.zpp_height_m());
  // A subpixel's footprint on the ZPP, metres: the unit of the surface-joining bound.
  g.join = kSurfaceSlope * float(std::max(d.zpp_width_m() / g.W, d.zpp_height_m() / g.H));
  const auto [qmin, qmax] = points.depth_range();
  g.q_background = qmax + std::max(0.1f * (qmax - qmin), 4.0f * g.join);
  return g;
}

Margin reference_margin(const ViewPoints& points, const Display& d) {
  const auto [qmin, qmax] = points.depth_range();
  const double q = std::max(std::fabs(double(qmin)), std::fabs(double(qmax)));
  // The farthest any point moves across the grid, view pixels (each axis), capped.
  const auto margin = [&](double baseline, double px_per_m, int view) {
    const double shift = q * baseline * px_per_m;
    return std::isfinite(shift) ? int(std::min(std::ceil(shift), double(view / 4))) : view / 4;
  };
  return {margin(std::fabs(d.slope_x(d.views_x() - 1) - d.slope_x(0)), d.lenses_x() / d.zpp_width_m(), d.lenses_x()),
          margin(std::fabs(d.slope_y(d.views_y() - 1) - d.slope_y(0)), d.lenses_y() / d.zpp_height_m(), d.lenses_y())};
}

PassSources pass_sources(double s, double s_a, bool has_b, double s_b, float k, bool vertical) {
  // v moves by -(s_y - s_y,src) q k_y: the negation is exact, so float(-(x k)) = -float(x k).
  const float sign = vertical ? -1.0f : 1.0f;
  PassSources p;
  p.shift_a = sign * float((s - s_a) * k);
  if (has_b) {
    p.shift_b = sign * float((s - s_b) * k);
    p.weight_b = s_b != s_a ? float((s - s_a) / (s_b - s_a)) : 0.0f;
  }
  return p;
}

struct WarpWorkspace::Impl {
  tbb::enumerable_thread_specific<ThreadState> threads;
  std::vector<SplatTarget> targets;
  std::vector<ViewSelection> selections;
  std::vector<Ref> refs;  // this frame's, when the caller keeps none
  std::vector<Ref> fine;  // the area warp's references, R x finer than the views
  std::vector<ViewId> all_views;
  std::vector<std::pair<int, std::vector<int>>> columns;
  std::vector<int> column_slot;
};

WarpWorkspace::WarpWorkspace() : impl_(std::make_unique<Impl>()) {}
WarpWorkspace::~WarpWorkspace() = default;
WarpWorkspace::WarpWorkspace(WarpWorkspace&&) noexcept = default;
WarpWorkspace& WarpWorkspace::operator=(WarpWorkspace&&) noexcept = default;

WarpStats render_warped_views(const ViewPoints& points, const Display& d, const RenderSettings& settings,
                              std::span<const ViewId> views_in, const PreviousFrame& prev, const ViewSink& sink,
                              StageTimer& timer, std::vector<ReferenceView>* refs_out, WarpWorkspace* workspace) {
  const Method method = settings.method;
  PX_ASSERT(warps(method));
  std::optional<WarpWorkspace> local;
  WarpWorkspace::Impl& ws = workspace ? workspace->impl() : local.emplace().impl();
  // The references are splatted at R x the view size; the warp runs at S x: S = R (high
  // quality: supersampled warp, box filter), or S = 1 (fast: the area warp from references
  // R x finer, render_settings.h).
  const int R = settings.supersample;
  PX_ASSERT(points.supersample() == R);
  const bool area = uses_area_warp(settings);
  const int S = area ? 1 : R;
  const int nx = d.views_x(), ny = d.views_y(), Lx = d.lenses_x(), Ly = d.lenses_y();
  const WarpGeometry g = warp_geometry(points, d, S);
  const int W = g.W, H = g.H;
  const float kx = g.kx, ky = g.ky, join = g.join;
  const float join_fine = join / float(R);  // the area warp's: at the references' footprint
  // The background plane: just behind the farthest point, so that it warps like a surface.
  const float q_bg = g.q_background;

  std::span<const ViewId> views = views_in;
  if (views.empty()) {
    ws.all_views.clear();
    for (int b = 0; b < ny; ++b)
      for (int a = 0; a < nx; ++a) ws.all_views.push_back({a, b});
    views = ws.all_views;
  }
  // Columns of views, ascending, each with its rows (kept between frames: no allocation).
  std::vector<std::pair<int, std::vector<int>>>& columns = ws.columns;
  for (auto& c : columns) c.second.clear();
  {
    std::vector<int>& slot = ws.column_slot;
    slot.assign(std::size_t(nx), -1);
    std::size_t used = 0;
    for (ViewId v : views) slot[std::size_t(v.a)] = 0;
    for (int a = 0; a < nx; ++a) {
      if (slot[std::size_t(a)] < 0) continue;
      if (used == columns.size()) columns.emplace_back();
      columns[used].first = a;
      slot[std::size_t(a)] = int(used++);
    }
    columns.resize(used);
    for (ViewId v : views) columns[std::size_t(slot[std::size_t(v.a)])].second.push_back(v.b);
  }

  // References, splatted into the caller's storage when it keeps them (the previous frame's
  // buffers come back that way, so a stream of frames reuses them).
  const auto t_ref = std::chrono::steady_clock::now();
  const bool single = method == Method::Dibr;
  const bool paper = method == Method::MdibrPaper;
  std::vector<Ref>& refs = refs_out ? *refs_out : ws.refs;
  const std::size_t n_refs = reference_count(method);
  refs.resize(n_refs);
  ws.targets.resize(n_refs);
  if (area) ws.fine.resize(n_refs);
  ws.selections.resize(n_refs);
  // Their margin (guard band), view pixels each side; dibr's one reference is the centre view.
  const Margin mv = settings.guard_band && !single ? reference_margin(points, d) : Margin{};
  std::array<std::size_t, 4> splatted{};
  tbb::parallel_for(0, int(n_refs), [&](int r) {
    const std::size_t i = std::size_t(r);
    const ViewId corner = d.corner(kCorners[i]);
    const double sx = single ? 0.0 : d.slope_x(corner.a), sy = single ? 0.0 : d.slope_y(corner.b);
    if (area) {
      Ref& fine = ws.fine[i];
      splatted[i] = splat_reference(points, (Lx + 2 * mv.x) * R, (Ly + 2 * mv.y) * R, {mv.x * R, mv.y * R}, sx, sy,
                                    settings.background, q_bg, ws.targets[i], ws.selections[i], fine);
      downsample_reference(fine, R, refs[i]);
      mark_joins(fine.image, join_fine);  // once, as below
      return;
    }
    splatted[i] = splat_reference(points, W + 2 * mv.x * S, H + 2 * mv.y * S, {mv.x * S, mv.y * S}, sx, sy, settings.background,
                                  q_bg, ws.targets[i], ws.selections[i], refs[i]);
    mark_joins(refs[i].image, join);  // once; every column warps each reference
  });
  WarpStats total;
  for (std::size_t n : splatted) total.points_splatted += n;
  timer.add("references", ms_since(t_ref));

  HoleFillContext fill{refs, prev.refs, kx, ky, join, q_bg, settings.background};
  const bool fill_holes_on = method != Method::MdibrNoHoles;
  const std::size_t view_px = std::size_t(Lx) * Ly;
  if (!prev.empty()) PX_ASSERT(prev.depth.size() == view_px * std::size_t(nx) * ny);

  for (ThreadState& ts : ws.threads) {
    ts.stats = WarpStats{};
    ts.ms_horizontal = ts.ms_vertical = ts.ms_fill = ts.ms_resolve = 0;
  }
  const auto t_warp = std::chrono::steady_clock::now();
  const double sy_top = single ? 0.0 : d.slope_y(d.corner(Corner::TopLeft).b);
  const double sy_bottom = single ? 0.0 : d.slope_y(d.corner(Corner::BottomLeft).b);
  const std::size_t tl = index_of(Corner::TopLeft), tr = index_of(Corner::TopRight);
  const std::size_t bl = index_of(Corner::BottomLeft), br = index_of(Corner::BottomRight);

  // Horizontal pass of column slot `slot` (view column slope sx): the references' rows warped
  // to the column (top pair and bottom pair, or dibr's one), transposed so columns are lines.
  // High: at S x the view size. Fast (area): at the references' resolution, then split into
  // view pixels of two layers, so that an edge pixel's two surfaces move apart in the
  // vertical pass.
  const auto horizontal = [&](ThreadState& ts, std::size_t slot, double sx) {
    const auto pass = [&](std::size_t l, const std::size_t* r, bool top) {
      const Ref& ra = area ? ws.fine[l] : refs[l];
      const Ref* rb = r ? (area ? &ws.fine[*r] : &refs[*r]) : nullptr;
      const PassSources p = pass_sources(sx, ra.sx, rb != nullptr, rb ? rb->sx : 0.0, area ? kx * float(R) : kx, false);
      // Every row, the margin's too (the vertical pass brings them onto the view); each to
      // the view's width.
      warp_pass(ra.image, p.shift_a, rb ? &rb->image : nullptr, p.shift_b, p.weight_b, area ? Lx * R : W, ra.margin.x,
                area ? join_fine : join, paper, ts.scratch, ts.row_major);
      if (!area) {
        LineImage& out = (top ? ts.top : ts.bottom)[slot];
        transpose(ts.row_major, out);
        mark_joins(out, join);  // once; every view of the column warps it
        return;
      }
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
        split_layers(q, ts.premul.data(), Lx, R, join, ts.area_front.q_line(y), ts.area_front.c_line(y), ts.area_back.q_line(y),
                     ts.area_back.c_line(y));
      }
      transpose(ts.area_front, out.front);
      transpose(ts.area_back, out.back);
      prepare_lines(out.front, join_fine);  // once; every view of the column warps them
      prepare_lines(out.back, join_fine);
    };
    if (single) {
      pass(0, nullptr, true);
    } else {
      pass(tl, &tr, true);
      pass(bl, &br, false);
    }
  };

  // The area warp's vertical pass of views [k0, k1) of column slot `slot` (rows[k]: their
  // rows) at view resolution, all at once: they warp the same top and bottom layers, only
  // their shifts and weights differ (area_warp_views: one AVX-512 lane a view). Each column of
  // the layers to the views' L_y pixels; view k - k0 lands in ts.view_q/view_c at area_view.
  const auto area_view = [&](std::size_t slot, std::size_t v) { return (slot * kAreaViews + v) * view_px; };
  const auto area_vertical_views = [&](ThreadState& ts, std::size_t slot, const std::vector<int>& rows, std::size_t k0,
                                       std::size_t k1) {
    const ThreadState::Layers& top = ts.area_top[slot];
    const ThreadState::Layers& bottom = ts.area_bottom[slot];
    const int n_views = int(k1 - k0);
    std::array<float, kAreaViews> shift_top{}, shift_bottom{}, weight_b{};
    for (int v = 0; v < n_views; ++v) {
      const double sy = d.slope_y(rows[k0 + std::size_t(v)]);
      shift_top[std::size_t(v)] = float(-(sy - sy_top) * ky);
      shift_bottom[std::size_t(v)] = single ? 0.0f : float(-(sy - sy_bottom) * ky);
      weight_b[std::size_t(v)] = pass_sources(sy, sy_top, !single, sy_bottom, ky, true).weight_b;
    }
    std::array<float*, kAreaViews> out_q{};
    std::array<Premul*, kAreaViews> out_c{};
    for (int x = 0; x < Lx; ++x) {
      for (int v = 0; v < n_views; ++v) {
        const std::size_t o = area_view(slot, std::size_t(v)) + std::size_t(x) * Ly;
        out_q[std::size_t(v)] = ts.view_q.data() + o;
        out_c[std::size_t(v)] = ts.view_c.data() + o;
      }
      const auto line = [&](const CoverageImage& img) {
        AreaLine l = img.line(x);
        l.origin = float(mv.y);  // the references' margin, view pixels
        return l;
      };
      const AreaSource st{line(top.front), line(top.back), 0.0f};
      const AreaSource sb = single ? AreaSource{} : AreaSource{line(bottom.front), line(bottom.back), 0.0f};
      area_warp_views(st, sb, shift_top.data(), shift_bottom.data(), weight_b.data(), n_views, Ly, R, join, ts.area, out_q.data(),
                      out_c.data());
    }
  };

  // One view of the area warp's vertical pass (warped at `view`, area_view) into ts.target:
  // coverage to holes.
  const auto area_vertical = [&](ThreadState& ts, std::size_t view) {
    const float* const view_q = ts.view_q.data() + view;
    const Premul* const view_c = ts.view_c.data() + view;
    // Pixels not wholly covered are holes: hole filling finds what their uncovered part
    // shows (area_resolve: laid under what covers the rest). On 256 views this and the rule
    // for the background plane score 0.0004 (default scene, minimum +0.019) and 0.0022
    // (dragon) above filling every partly covered pixel (docs/performance.md).
    LineImage& target = ts.target;
    target.resize(Lx, Ly);
    for (std::size_t i = 0; i < view_px; ++i) {
      const Premul p = view_c[i];
      if (p.a >= 0.5f && p.a < kCovered && !(view_q[i] < q_bg)) {
        // Mostly the background plane: the rest is background too (hole filling would see a
        // gap bounded by the surface beside it, and copy that surface in).
        target.q[i] = view_q[i];
        target.color[i] = over(p, settings.background);
      } else if (p.a < kCovered) {
        target.q[i] = kInf;
      } else {
        target.q[i] = view_q[i];
        target.color[i] = over(Premul{p.r / p.a, p.g / p.a, p.b / p.a, 1.0f}, 0);
      }
    }
  };

  // The area warp's view from its filled target: what covers a hole's pixel over what the
  // filling found; the depth as resolve_warped gives it.
  const auto area_resolve = [&](ThreadState& ts, std::size_t view) {
    const Premul* const view_c = ts.view_c.data() + view;
    ts.color.resize(view_px);
    ts.depth.resize(view_px);
    for (int x = 0; x < Lx; ++x)
      for (int y = 0; y < Ly; ++y) {
        const std::size_t i = std::size_t(x) * Ly + std::size_t(y), o = std::size_t(y) * Lx + std::size_t(x);
        const bool hole = ts.holes.mask[i];
        ts.color[o] = hole ? over(view_c[i], ts.target.color[i]) : ts.target.color[i];
        const float q = ts.target.q[i];
        ts.depth[o] = !(q < q_bg) ? kInf : hole ? std::numeric_limits<float>::quiet_NaN() : q;
      }
  };

  const std::size_t n_blocks = (columns.size() + kColumnBlock - 1) / kColumnBlock;
  tbb::parallel_for(std::size_t(0), n_blocks, [&](std::size_t block) {
    ThreadState& ts = ws.threads.local();
    const std::size_t c0 = block * kColumnBlock, c1 = std::min(columns.size(), c0 + kColumnBlock);
    ts.top.resize(kColumnBlock);
    ts.bottom.resize(kColumnBlock);
    ts.area_top.resize(kColumnBlock);
    ts.area_bottom.resize(kColumnBlock);
    auto t0 = std::chrono::steady_clock::now();
    std::size_t rows = 0;
    for (std::size_t c = c0; c < c1; ++c) {
      horizontal(ts, c - c0, d.slope_x(columns[c].first));
      rows = std::max(rows, columns[c].second.size());
    }
    ts.ms_horizontal += ms_since(t0);
    // Row by row over the block's columns. The area warp warps each column's views kAreaViews
    // rows at a time (they share the sources), then finishes them row by row as high does.
    const std::size_t group = area ? std::size_t(kAreaViews) : std::max<std::size_t>(rows, 1);
    if (area) {
      ts.view_q.resize(std::size_t(kColumnBlock) * kAreaViews * view_px);
      ts.view_c.resize(ts.view_q.size());
    }
    for (std::size_t k0 = 0; k0 < rows; k0 += group) {
      const std::size_t k1 = std::min(rows, k0 + group);
      if (area) {
        t0 = std::chrono::steady_clock::now();
        for (std::size_t c = c0; c < c1; ++c)
          if (k0 < columns[c].second.size()) area_vertical_views(ts, c - c0, columns[c].second, k0, std::min(k1, columns[c].second.size()));
        ts.ms_vertical += ms_since(t0);
      }
      for (std::size_t k = k0; k < k1; ++k) {
        for (std::size_t c = c0; c < c1; ++c) {
          if (k >= columns[c].second.size()) continue;
          const int a = columns[c].first, b = columns[c].second[k];
          const double sx = d.slope_x(a), sy = d.slope_y(b);
          // Vertical pass: v moves by -(s_y - s_y,src) q k_y (rows grow downwards).
          t0 = std::chrono::steady_clock::now();
          const PassSources p = pass_sources(sy, sy_top, !single, sy_bottom, ky, true);
          if (area) {
            area_vertical(ts, area_view(c - c0, k - k0));
          } else {
            warp_pass(ts.top[c - c0], p.shift_a, single ? nullptr : &ts.bottom[c - c0], p.shift_b, p.weight_b, H, mv.y * S, join,
                      paper, ts.scratch, ts.target);
          }
          ts.ms_vertical += ms_since(t0);
          t0 = std::chrono::steady_clock::now();
          const std::span<const float> prev_view =
              prev.empty() ? std::span<const float>() : std::span<const float>(prev.depth.data() + ViewId{a, b}.index(nx) * view_px, view_px);
          if (fill_holes_on) {
            ts.stats.holes.add(fill_holes(ts.target, sx, sy, S, prev_view, Lx, Ly, fill, ts.holes));
          } else {
            ts.holes.mask.assign(ts.target.q.size(), 0);
            for (std::size_t i = 0; i < ts.target.q.size(); ++i)
              if (!(ts.target.q[i] < kInf)) { ts.target.color[i] = settings.background; ts.holes.mask[i] = 1; ++ts.stats.holes.holes; }
          }
          ts.ms_fill += ms_since(t0);
          t0 = std::chrono::steady_clock::now();
          if (area) area_resolve(ts, area_view(c - c0, k - k0));
          else resolve_warped(ts.target, ts.holes.mask, S, Lx, Ly, q_bg, ts.color, ts.depth);
          sink({a, b}, ts.color, ts.depth);  // (a frame's sink writes the view under its lenses)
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

}  // namespace px
