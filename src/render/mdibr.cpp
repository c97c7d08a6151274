#include "render/mdibr.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "warp/warp.h"

namespace px {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
// Neighbouring samples belong to one surface when their depths differ by at most this
// many pixel footprints (a surface inclined up to ~72 degrees to the panel); the same
// bound decides when two references see the same surface.
constexpr float kSurfaceSlope = 3.0f;

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// A reference: row-major, q_background where nothing was splatted.
using Ref = ReferenceView;

// Returns the number of points splatted.
std::size_t splat_reference(const ViewPoints& points, int w, int h, double sx, double sy, Rgba8 background, float q_bg,
                            Ref& out) {
  SplatTarget t;
  t.reset(w, h, background);
  ViewSelection sel;
  points.select(sx, sy, sel);
  for (const auto& [b, e] : sel.ranges) splat_points(*sel.pts, b, e, sx, sy, t);
  out.sx = sx;
  out.sy = sy;
  out.image.resize(h, w);
  for (std::size_t k = 0; k < t.key.data.size(); ++k) {
    const float q = key_depth(t.key.data[k]);
    out.image.q[k] = q < kInf ? q : q_bg;
    out.image.color[k] = key_color(t.key.data[k]);
  }
  return sel.points();
}

// One pass over all lines of the sources: out line l = warp of a line l and b line l.
void warp_pass(const LineImage& a, float shift_a, const LineImage* b, float shift_b, float weight_b, float join, bool paper,
               WarpScratch& scratch, LineImage& out) {
  out.resize(a.lines, a.length);
  for (int l = 0; l < a.lines; ++l) {
    const WarpSource sa{a.q_line(l), a.c_line(l), shift_a, paper};
    const WarpSource sb = b ? WarpSource{b->q_line(l), b->c_line(l), shift_b, paper} : WarpSource{};
    warp_lines(sa, sb, weight_b, a.length, join, scratch, out.q_line(l), out.c_line(l));
  }
}

struct ThreadState {
  WarpScratch scratch;
  LineImage row_major, top, bottom, target;
  HoleScratch holes;
  std::vector<Rgba8> color;
  std::vector<float> depth;
  WarpStats stats;
};

}  // namespace

const char* method_name(Method m) {
  switch (m) {
    case Method::Mvr: return "mvr";
    case Method::Mdibr: return "mdibr";
    case Method::MdibrNoHoles: return "mdibr-noholes";
    case Method::Dibr: return "dibr";
    case Method::MdibrPaper: return "mdibr-paper";
  }
  return "?";
}

bool parse_method(const std::string& s, Method& out) {
  for (Method m : {Method::Mvr, Method::Mdibr, Method::MdibrNoHoles, Method::Dibr, Method::MdibrPaper})
    if (s == method_name(m)) { out = m; return true; }
  return false;
}

WarpStats render_warped_views(const ViewPoints& points, const Display& d, Method method, const WarpSettings& settings,
                              std::span<const ViewId> views_in, const PreviousFrame& prev, const ViewSink& sink,
                              StageTimer& timer, std::vector<ReferenceView>* refs_out) {
  PX_ASSERT(method != Method::Mvr);
  const int S = settings.ref_scale;
  PX_ASSERT(points.supersample() == S);
  const int nx = d.views_x(), ny = d.views_y(), Lx = d.lenses_x(), Ly = d.lenses_y();
  const int W = Lx * S, H = Ly * S;
  const float kx = float(W / d.zpp_width_m()), ky = float(H / d.zpp_height_m());
  // A subpixel's footprint on the ZPP, metres: the unit of the surface-joining bound.
  const float join = kSurfaceSlope * float(std::max(d.zpp_width_m() / W, d.zpp_height_m() / H));

  // The background plane: just behind the farthest point, so that it warps like a surface.
  const auto [qmin, qmax] = points.depth_range();
  const float q_bg = qmax + std::max(0.1f * (qmax - qmin), 4.0f * join);

  std::vector<ViewId> all;
  std::span<const ViewId> views = views_in;
  if (views.empty()) {
    all.reserve(std::size_t(nx) * ny);
    for (int b = 0; b < ny; ++b)
      for (int a = 0; a < nx; ++a) all.push_back({a, b});
    views = all;
  }
  std::map<int, std::vector<int>> rows_of_column;
  for (ViewId v : views) rows_of_column[v.a].push_back(v.b);
  std::vector<std::pair<int, std::vector<int>>> columns(rows_of_column.begin(), rows_of_column.end());

  // References.
  const auto t_ref = std::chrono::steady_clock::now();
  const bool single = method == Method::Dibr;
  const bool paper = method == Method::MdibrPaper;
  std::vector<Ref> refs(single ? 1 : 4);
  std::vector<std::size_t> splatted(refs.size());
  const std::array<std::array<double, 2>, 4> corners = {{{d.slope_x(0), d.slope_y(0)}, {d.slope_x(nx - 1), d.slope_y(0)},
                                                         {d.slope_x(0), d.slope_y(ny - 1)}, {d.slope_x(nx - 1), d.slope_y(ny - 1)}}};
  tbb::parallel_for(0, int(refs.size()), [&](int r) {
    const double sx = single ? 0.0 : corners[std::size_t(r)][0], sy = single ? 0.0 : corners[std::size_t(r)][1];
    splatted[std::size_t(r)] = splat_reference(points, W, H, sx, sy, settings.background, q_bg, refs[std::size_t(r)]);
  });
  WarpStats total;
  for (std::size_t n : splatted) total.points_splatted += n;
  total.ms_references = ms_since(t_ref);
  timer.add("references", total.ms_references);

  HoleFillContext fill{refs, prev.refs, kx, ky, join, q_bg, settings.background};
  const bool fill_holes_on = method != Method::MdibrNoHoles;
  const std::size_t view_px = std::size_t(Lx) * Ly;
  if (!prev.empty()) PX_ASSERT(prev.depth.size() == view_px * std::size_t(nx) * ny);

  tbb::enumerable_thread_specific<ThreadState> tls;
  const auto t_warp = std::chrono::steady_clock::now();
  tbb::parallel_for(std::size_t(0), columns.size(), [&](std::size_t ci) {
    ThreadState& ts = tls.local();
    const int a = columns[ci].first;
    const double sx = d.slope_x(a);
    // Horizontal pass (rows of the references), then transpose so columns are lines.
    auto t0 = std::chrono::steady_clock::now();
    auto horizontal = [&](const Ref& l, const Ref* r, LineImage& out) {
      const float wb = r && r->sx != l.sx ? float((sx - l.sx) / (r->sx - l.sx)) : 0.0f;
      warp_pass(l.image, float((sx - l.sx) * kx), r ? &r->image : nullptr, r ? float((sx - r->sx) * kx) : 0.0f, wb, join, paper,
                ts.scratch, ts.row_major);
      transpose(ts.row_major, out);
    };
    if (single) {
      horizontal(refs[0], nullptr, ts.top);
    } else {
      horizontal(refs[0], &refs[1], ts.top);
      horizontal(refs[2], &refs[3], ts.bottom);
    }
    const double sy_top = single ? 0.0 : d.slope_y(0), sy_bottom = single ? 0.0 : d.slope_y(ny - 1);
    ts.stats.ms_horizontal += ms_since(t0);
    for (int b : columns[ci].second) {
      const double sy = d.slope_y(b);
      // Vertical pass: v moves by -(s_y - s_y,src) q k_y (rows grow downwards).
      t0 = std::chrono::steady_clock::now();
      const float wb = !single && sy_bottom != sy_top ? float((sy - sy_top) / (sy_bottom - sy_top)) : 0.0f;
      warp_pass(ts.top, float(-(sy - sy_top) * ky), single ? nullptr : &ts.bottom, float(-(sy - sy_bottom) * ky), wb, join, paper,
                ts.scratch, ts.target);
      ts.stats.ms_vertical += ms_since(t0);
      t0 = std::chrono::steady_clock::now();
      const std::span<const float> prev_view =
          prev.empty() ? std::span<const float>() : std::span<const float>(prev.depth.data() + (std::size_t(b) * nx + a) * view_px, view_px);
      if (fill_holes_on) {
        ts.stats.holes.add(fill_holes(ts.target, sx, sy, S, prev_view, Lx, Ly, fill, ts.holes));
      } else {
        ts.holes.mask.assign(ts.target.q.size(), 0);
        for (std::size_t k = 0; k < ts.target.q.size(); ++k)
          if (!(ts.target.q[k] < kInf)) { ts.target.color[k] = settings.background; ts.holes.mask[k] = 1; ++ts.stats.holes.holes; }
      }
      ts.stats.ms_fill += ms_since(t0);
      // Box filter S x S (the target is column-major: sample (x, y) at x * H + y).
      t0 = std::chrono::steady_clock::now();
      ts.color.resize(view_px);
      ts.depth.resize(view_px);
      const unsigned n = unsigned(S * S), half = n / 2;
      for (int m = 0; m < Ly; ++m)
        for (int l = 0; l < Lx; ++l) {
          unsigned r = 0, g = 0, bl = 0;
          float far = -kInf;
          bool hole = false;
          for (int x = l * S; x < (l + 1) * S; ++x)
            for (int y = m * S; y < (m + 1) * S; ++y) {
              const std::size_t k = std::size_t(x) * H + std::size_t(y);
              const Rgba8 c = ts.target.color[k];
              r += red(c); g += green(c); bl += blue(c);
              hole |= ts.holes.mask[k] && ts.target.q[k] < q_bg;  // a filled surface, not background
              if (ts.target.q[k] < q_bg) far = std::max(far, ts.target.q[k]);
            }
          ts.color[std::size_t(m) * Lx + l] =
              pack_rgba(std::uint8_t((r + half) / n), std::uint8_t((g + half) / n), std::uint8_t((bl + half) / n));
          ts.depth[std::size_t(m) * Lx + l] = hole ? std::numeric_limits<float>::quiet_NaN() : far > -kInf ? far : kInf;
        }
      ts.stats.ms_resolve += ms_since(t0);
      sink({a, b}, ts.color, ts.depth);
    }
  });
  const double wall = ms_since(t_warp);
  for (const ThreadState& ts : tls) {
    total.holes.add(ts.stats.holes);
    total.ms_horizontal += ts.stats.ms_horizontal;
    total.ms_vertical += ts.stats.ms_vertical;
    total.ms_fill += ts.stats.ms_fill;
    total.ms_resolve += ts.stats.ms_resolve;
  }
  const double cpu = total.ms_horizontal + total.ms_vertical + total.ms_fill + total.ms_resolve;
  const double scale = cpu > 0 ? wall / cpu : 0.0;  // threads' time -> share of the wall time
  total.ms_horizontal *= scale;
  total.ms_vertical *= scale;
  total.ms_fill *= scale;
  total.ms_resolve *= scale;
  timer.add("warp_horizontal", total.ms_horizontal);
  timer.add("warp_vertical", total.ms_vertical);
  timer.add("fill_holes", total.ms_fill);
  timer.add("resolve", total.ms_resolve);
  if (refs_out) *refs_out = std::move(refs);
  return total;
}

WarpedFrame render_warped_frame(const ViewPoints& points, const Display& d, Method method, const WarpSettings& settings,
                                const PreviousFrame& prev, PreviousFrame* next, StageTimer& timer) {
  WarpedFrame f;
  f.views = ViewSet(d);
  const std::size_t view_px = f.views.view_pixels();
  if (next) next->depth.assign(view_px * std::size_t(d.view_count()), kInf);
  f.stats = render_warped_views(points, d, method, settings, {}, prev,
                                [&](ViewId v, std::span<const Rgba8> color, std::span<const float> depth) {
                                  std::copy(color.begin(), color.end(), f.views.view(v).begin());
                                  if (next) std::copy(depth.begin(), depth.end(), next->depth.begin() + std::ptrdiff_t((std::size_t(v.b) * d.views_x() + v.a) * view_px));
                                },
                                timer, next ? &next->refs : nullptr);
  f.points_splatted = f.stats.points_splatted;
  f.eia = timer.time("interleave", [&] { return interleave(d, f.views, settings.background); });
  return f;
}

}  // namespace px
