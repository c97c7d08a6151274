#include "render/prr.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "interleave/interleave.h"
#include "splat/splat.h"

namespace px {
namespace {

// A pixel's key while a frame is written: the voxel's depth slab in the alpha byte, its colour
// below, so that the nearest slab wins by an unsigned min (and, within a slab, the smaller
// colour: no write order changes the result). kEmpty: nothing lit it (slabs stop at 253).
constexpr std::uint32_t kEmpty = 0xffffffffu;
static_assert(kPrrMaxSlabs <= 254);

// An occupied voxel: its column (k nu + i) and row (k nv + j) in the table, and its key.
struct Voxel {
  std::uint32_t column = 0, row = 0, key = 0;
};

// What a voxel accumulates from its points.
struct Accum {
  std::uint64_t nearest = ~std::uint64_t(0);  // depth_key(q) << 32 | colour, the smallest
  std::uint32_t r = 0, g = 0, b = 0, n = 0;
  std::uint32_t cell = 0;
};

double view_px_per_m_x(const Display& d) { return d.lenses_x() / d.zpp_width_m(); }
double view_px_per_m_y(const Display& d) { return d.lenses_y() / d.zpp_height_m(); }

bool same_display(const Display& a, const Display& b) {
  return a.panel_px_x == b.panel_px_x && a.panel_px_y == b.panel_px_y && a.lens_px_x == b.lens_px_x &&
         a.lens_px_y == b.lens_px_y && a.fov_deg == b.fov_deg && a.viewing_distance_m == b.viewing_distance_m &&
         a.panel_width_m == b.panel_width_m && a.tile == b.tile;
}

// Whether grid `outer` holds every voxel of `inner` (same steps, on the same lattice).
bool holds(const PrrGrid& outer, const PrrGrid& inner) {
  if (outer.h != inner.h || outer.dq != inner.dq) return false;
  const double eps = 1e-9;
  return outer.u_origin <= inner.u_origin + eps && outer.v_origin <= inner.v_origin + eps &&
         outer.q_origin <= inner.q_origin + eps * outer.dq &&
         outer.u_origin + outer.nu * outer.h >= inner.u_origin + inner.nu * inner.h - eps &&
         outer.v_origin + outer.nv * outer.h >= inner.v_origin + inner.nv * inner.h - eps &&
         outer.q_origin + outer.nk * outer.dq >= inner.q_origin + inner.nk * inner.dq - eps * outer.dq;
}

// The smallest grid on the same lattice that holds both.
PrrGrid grid_union(const PrrGrid& a, const PrrGrid& b) {
  PrrGrid g = a;
  const double u0 = std::min(a.u_origin, b.u_origin), v0 = std::min(a.v_origin, b.v_origin),
               q0 = std::min(a.q_origin, b.q_origin);
  const double u1 = std::max(a.u_origin + a.nu * a.h, b.u_origin + b.nu * b.h);
  const double v1 = std::max(a.v_origin + a.nv * a.h, b.v_origin + b.nv * b.h);
  const double q1 = std::max(a.q_origin + a.nk * a.dq, b.q_origin + b.nk * b.dq);
  g.u_origin = u0;
  g.v_origin = v0;
  g.q_origin = q0;
  g.nu = int(std::lround((u1 - u0) / a.h));
  g.nv = int(std::lround((v1 - v0) / a.h));
  g.nk = int(std::lround((q1 - q0) / a.dq));
  return g;
}

}  // namespace

PrrGrid prr_grid(const Display& d, double voxel_px, double q_min, double q_max) {
  PX_ASSERT(voxel_px > 0);
  PrrGrid g;
  g.h = voxel_px;
  if (!(q_min <= q_max) || !std::isfinite(q_min) || !std::isfinite(q_max)) q_min = q_max = 0;
  const double kx = view_px_per_m_x(d), ky = view_px_per_m_y(d);
  const double sx = std::fabs(d.slope_x(0)), sy = std::fabs(d.slope_y(0));  // the outermost views
  // Every shift s dq k at most h; a single view (no shift) takes the whole range as one slab.
  const double shift_per_m = std::max(sx * kx, sy * ky);
  double dq = shift_per_m > 0 ? g.h / shift_per_m : std::max(q_max - q_min, 1e-3) * 2.0;
  const auto slabs = [&] { return std::floor(q_max / dq) - std::floor(q_min / dq) + 1; };
  while (slabs() > kPrrMaxSlabs) dq *= 2;  // (a deep range: coarser slabs, on a lattice still)
  g.dq = dq;
  const double k0 = std::floor(q_min / dq);
  g.nk = int(slabs());
  g.q_origin = k0 * dq;
  // The farthest any voxel moves from its slope-0 place across the viewing zone, view pixels,
  // and one voxel more: what any view can show lies within the frame widened by it.
  const double q_far = std::max(std::fabs(g.q_origin), std::fabs(g.q_origin + g.nk * dq));
  const double mx = q_far * sx * kx + g.h, my = q_far * sy * ky + g.h;
  const double i0 = std::floor(-mx / g.h), i1 = std::ceil((d.lenses_x() + mx) / g.h);
  const double j0 = std::floor(-my / g.h), j1 = std::ceil((d.lenses_y() + my) / g.h);
  g.u_origin = i0 * g.h;
  g.v_origin = j0 * g.h;
  g.nu = int(i1 - i0);
  g.nv = int(j1 - j0);
  return g;
}

namespace {

// The pixels whose centres l + 0.5 lie in [edge(i), edge(i + 1)): the voxel's centre plane
// projected. Each edge is computed by one expression, whichever voxel asks, so the voxels of a
// slab tile a view exactly, also in the outermost views, where a slab moves its voxels by a
// whole h and the edges fall on pixel centres. (Rounding each voxel's centre +- h / 2 on its
// own could leave a pixel to neither neighbour or to both; the dragon's scores were the same.)
PrrSpan lit_span(double origin, double h, int i, double shift, int n) {
  const auto edge = [&](int e) { return std::ceil(origin + e * h + shift - 0.5); };
  return {std::int16_t(std::clamp(edge(i), 0.0, double(n))), std::int16_t(std::clamp(edge(i + 1), 0.0, double(n)))};
}

}  // namespace

PrrSpan prr_columns(const Display& d, const PrrGrid& g, int i, int k, int a) {
  const double q = g.q_origin + (k + 0.5) * g.dq;
  return lit_span(g.u_origin, g.h, i, d.slope_x(a) * q * view_px_per_m_x(d), d.lenses_x());
}

PrrSpan prr_rows(const Display& d, const PrrGrid& g, int j, int k, int b) {
  const double q = g.q_origin + (k + 0.5) * g.dq;
  return lit_span(g.v_origin, g.h, j, -d.slope_y(b) * q * view_px_per_m_y(d), d.lenses_y());
}

struct PrrWorkspace::Impl {
  // The table, for display `d` at S x S subsamples a view pixel: the voxels of `fine`, the same
  // display with S x the lenses (its views are the subsampled views), and grid `grid`:
  Display d, fine;
  int S = 1;
  PrrGrid grid;
  bool built = false;
  std::size_t builds = 0;
  std::vector<PrrSpan> columns;  // [(k nu + i) nx + a]: the lens columns voxel column (i, k) lights in view column a
  std::vector<PrrSpan> rows;     // [b (nk nv) + (k nv + j)]: the lens rows voxel row (j, k) lights in view row b
  std::vector<std::int32_t> pixels;        // per voxel column, the EIA columns it lights, ascending
  std::vector<std::uint32_t> pixel_begin;  // voxel column c's: [pixel_begin[c], pixel_begin[c + 1])
  // The frame's voxels:
  std::vector<std::int32_t> slot;  // per cell of the grid: its Accum, or -1 (reset after each frame)
  std::vector<Accum> accum;
  std::vector<Voxel> voxels, unsorted;    // the frame's, grouped by voxel row (k nv + j)
  std::vector<std::uint32_t> row_begin;  // voxel row r's voxels: [row_begin[r], row_begin[r + 1])
  std::vector<std::uint32_t> lit_rows;   // the voxel rows with a voxel, ascending
  tbb::enumerable_thread_specific<std::vector<Rgba8>> keys;   // a task's subsampled EIA rows, or view
  tbb::enumerable_thread_specific<std::vector<Rgba8>> color;  // a view, box-filtered
  ViewSelection selection;
  Image<Rgba8> eia;  // render_prr_views' EIA, when the panel is small enough to write whole

  void build(const Display& display, int subsamples, const Display& fine_display, const PrrGrid& g, StageTimer& timer) {
    timer.time("table", [&] {
      const Display& f = fine_display;  // (the table's pixels: the subsampled display's)
      grid = g;
      const int nx = f.views_x(), ny = f.views_y(), rx = f.lens_px_x;
      const std::size_t ncol = std::size_t(g.nk) * g.nu, nrow = std::size_t(g.nk) * g.nv;
      columns.resize(ncol * nx);
      rows.resize(nrow * ny);
      tbb::parallel_for(std::size_t(0), ncol, [&](std::size_t c) {
        const int k = int(c / g.nu), i = int(c % g.nu);
        for (int a = 0; a < nx; ++a) columns[c * nx + a] = prr_columns(f, g, i, k, a);
      });
      tbb::parallel_for(std::size_t(0), nrow, [&](std::size_t r) {
        const int k = int(r / g.nv), j = int(r % g.nv);
        for (int b = 0; b < ny; ++b) rows[std::size_t(b) * nrow + r] = prr_rows(f, g, j, k, b);
      });
      // The EIA columns of each voxel column: pixel x = l r_x + r_x - 1 - a (display.h), in
      // ascending order (a voxel's pixels of one row are one pass over that row). (Runs of
      // adjacent pixels were slower: at S = 4 a run holds 2-3 views.)
      pixels.clear();
      pixel_begin.assign(ncol + 1, 0);
      std::vector<std::int32_t> xs;
      for (std::size_t c = 0; c < ncol; ++c) {
        xs.clear();
        for (int a = 0; a < nx; ++a) {
          const PrrSpan s = columns[c * nx + a];
          for (int l = s.lo; l < s.hi; ++l) xs.push_back(l * rx + rx - 1 - a);
        }
        std::sort(xs.begin(), xs.end());
        pixels.insert(pixels.end(), xs.begin(), xs.end());
        pixel_begin[c + 1] = std::uint32_t(pixels.size());
      }
      slot.assign(std::size_t(g.nk) * g.nv * g.nu, -1);
      d = display;
      fine = fine_display;
      S = subsamples;
      built = true;
      ++builds;
    });
  }

  // The grid the frame needs, the cached one when it holds it (a new one, grown to hold
  // the cached one too where it can, otherwise).
  void prepare(const ViewPoints& points, const Display& display, int subsamples, double voxel_px, StageTimer& timer) {
    PX_ASSERT(subsamples >= 1);
    const bool same = built && S == subsamples && same_display(d, display);
    const Display f = same ? fine : subsampled(display, subsamples);
    const auto [q_min, q_max] = points.depth_range();
    const PrrGrid need = prr_grid(f, voxel_px, q_min, q_max);
    if (same && holds(grid, need)) return;
    // A new table holds a quarter of the range more on each side, so that a scene moving in
    // depth grows it a few times, not every frame.
    const double pad = 0.25 * (double(q_max) - double(q_min));
    PrrGrid g = prr_grid(f, voxel_px, q_min - pad, q_max + pad);
    if (g.dq != need.dq) g = need;  // (the padded range took coarser slabs)
    if (same && grid.h == g.h && grid.dq == g.dq) {
      const PrrGrid both = grid_union(grid, g);
      if (both.nk <= kPrrMaxSlabs) g = both;
    }
    build(display, subsamples, f, g, timer);
  }

  // The display whose views are d's at S x S subsamples a pixel: S x the lenses on the same
  // lens array (display.h with_view_size).
  static Display subsampled(const Display& display, int subsamples) {
    if (subsamples == 1) return display;
    StatusOr<Display> f = with_view_size(display, display.lenses_x() * subsamples, display.lenses_y() * subsamples);
    PX_ASSERT(f.ok());
    return f.value();
  }

  // A frame's voxels: the grid it needs (prepare), its points binned (bin).
  PrrStats voxelize(const ViewPoints& points, const Display& display, int subsamples, const PrrOptions& options, StageTimer& timer) {
    prepare(points, display, subsamples, options.voxel_px, timer);
    PrrStats st;
    st.points = bin(points, options, timer);
    st.voxels = voxels.size();
    return st;
  }

  // Bins the points the views can show into the grid's voxels, one key each.
  std::size_t bin(const ViewPoints& points, const PrrOptions& options, StageTimer& timer) {
    return timer.time("voxels", [&] {
      const PrrGrid& g = grid;
      // Grid units are the subsampled display's pixels, S a view pixel; the points' are R.
      const double R = points.supersample();
      const int lx = fine.lenses_x(), ly = fine.lenses_y();
      const Margin margin{int(std::ceil(std::max(-g.u_origin, g.u_origin + g.nu * g.h - lx) * R / S)),
                          int(std::ceil(std::max(-g.v_origin, g.v_origin + g.nv * g.h - ly) * R / S))};
      points.select(0.0, 0.0, margin, selection);
      accum.clear();
      std::size_t binned = 0;
      if (selection.pts) {
        const SplatPoints& p = *selection.pts;
        const double inv_s = S / R, inv_h = 1.0 / g.h, inv_dq = 1.0 / g.dq;
        const auto add = [&](std::uint32_t cell, Rgba8 c, std::uint64_t nearest) {
          std::int32_t& s = slot[cell];
          if (s < 0) {
            s = std::int32_t(accum.size());
            accum.push_back({});
            accum.back().cell = cell;
          }
          Accum& acc = accum[std::size_t(s)];
          acc.r += red(c);
          acc.g += green(c);
          acc.b += blue(c);
          ++acc.n;
          acc.nearest = std::min(acc.nearest, nearest);
        };
        for (const auto& [begin, end] : selection.ranges)
          for (std::size_t t = begin; t < end; ++t) {
            // The point in voxel units of its slab; its splat's semi-axes likewise.
            const double gu = (p.u0[t] * inv_s - g.u_origin) * inv_h, gv = (p.v0[t] * inv_s - g.v_origin) * inv_h;
            const double fk = std::floor((p.q[t] - g.q_origin) * inv_dq);
            const double ru = p.rx[t] * inv_s * inv_h, rv = p.ry[t] * inv_s * inv_h;
            if (!(fk >= 0 && fk < g.nk && gu + ru >= 0 && gv + rv >= 0 && gu - ru < g.nu && gv - rv < g.nv)) continue;
            const Rgba8 c = p.color[t];
            const std::uint64_t nearest = (std::uint64_t(depth_key(p.q[t])) << 32) | (c & 0xffffffu);
            const std::uint32_t slab = std::uint32_t(fk) * std::uint32_t(g.nv);
            const auto cell = [&](int i, int j) { return (slab + std::uint32_t(j)) * std::uint32_t(g.nu) + std::uint32_t(i); };
            const bool inside = gu >= 0 && gv >= 0 && gu < g.nu && gv < g.nv;
            const int ci = int(gu), cj = int(gv);  // (the containing voxel, when inside)
            ++binned;
            if (ru < 0.5 && rv < 0.5) {  // no voxel centre but the containing one's within reach
              if (inside) add(cell(ci, cj), c, nearest);
              continue;
            }
            // A point as sparse as its voxels or sparser fills, as a splat does its subsamples
            // (splat.h), the voxels of its slab whose centres lie inside its ellipse, and the
            // one that contains it: a sparse scan's surfaces stay closed.
            const int i0 = int(std::max(0.0, std::ceil(gu - ru - 0.5))), i1 = int(std::min(g.nu - 1.0, std::floor(gu + ru - 0.5)));
            const int j0 = int(std::max(0.0, std::ceil(gv - rv - 0.5))), j1 = int(std::min(g.nv - 1.0, std::floor(gv + rv - 0.5)));
            const double iru2 = 1.0 / (ru * ru), irv2 = 1.0 / (rv * rv);
            bool own = false;
            for (int j = j0; j <= j1; ++j) {
              const double dv = j + 0.5 - gv, rem = 1.0 - dv * dv * irv2;
              if (rem < 0) continue;
              for (int i = i0; i <= i1; ++i) {
                const double du = i + 0.5 - gu;
                if (du * du * iru2 > rem) continue;
                add(cell(i, j), c, nearest);
                own |= i == ci && j == cj;
              }
            }
            if (inside && !own) add(cell(ci, cj), c, nearest);
          }
      }
      unsorted.resize(accum.size());
      const std::uint32_t nu = std::uint32_t(g.nu), nv = std::uint32_t(g.nv);
      for (std::size_t t = 0; t < accum.size(); ++t) {
        const Accum& acc = accum[t];
        slot[acc.cell] = -1;  // (clear only what this frame wrote)
        const std::uint32_t i = acc.cell % nu, j = (acc.cell / nu) % nv, k = acc.cell / (nu * nv);
        std::uint32_t rgb = 0;
        if (options.color == PrrColor::Nearest) {
          rgb = std::uint32_t(acc.nearest) & 0xffffffu;
        } else {
          const std::uint32_t n = acc.n, half = n / 2;
          rgb = ((acc.r + half) / n) | (((acc.g + half) / n) << 8) | (((acc.b + half) / n) << 16);
        }
        unsorted[t] = {k * nu + i, k * nv + j, (k << 24) | rgb};
      }
      // Grouped by row (a counting sort): a task lighting a band of rows visits only the voxel
      // rows that reach it.
      const std::size_t nrow = std::size_t(g.nk) * g.nv;
      row_begin.assign(nrow + 1, 0);
      for (const Voxel& v : unsorted) ++row_begin[v.row + 1];
      lit_rows.clear();
      for (std::size_t r = 0; r < nrow; ++r) {
        if (row_begin[r + 1] > 0) lit_rows.push_back(std::uint32_t(r));
        row_begin[r + 1] += row_begin[r];
      }
      voxels.resize(unsorted.size());
      for (const Voxel& v : unsorted) voxels[row_begin[v.row]++] = v;
      for (std::size_t r = nrow; r > 0; --r) row_begin[r] = row_begin[r - 1];  // (back to each row's start)
      row_begin[0] = 0;
      return binned;
    });
  }
};

PrrWorkspace::PrrWorkspace() : impl_(std::make_unique<Impl>()) {}
PrrWorkspace::~PrrWorkspace() = default;
PrrWorkspace::PrrWorkspace(PrrWorkspace&&) noexcept = default;
PrrWorkspace& PrrWorkspace::operator=(PrrWorkspace&&) noexcept = default;
const PrrGrid& PrrWorkspace::grid() const { return impl_->grid; }
std::size_t PrrWorkspace::table_builds() const { return impl_->builds; }

namespace {

// A lit key as the colour it shows; background where nothing lit the pixel.
inline Rgba8 shown(std::uint32_t key, Rgba8 background) { return key == kEmpty ? background : key | 0xff000000u; }

// The box filter of S x S subsamples at keys[0], with the subsamples of one row `step` apart
// and rows `stride` apart (background where nothing lit one), as MVR's resolve_view rounds it.
inline Rgba8 box_filter(const Rgba8* keys, int S, std::size_t step, std::size_t stride, Rgba8 background) {
  if (S == 1) return shown(*keys, background);
  unsigned r = 0, g = 0, b = 0;
  for (int sy = 0; sy < S; ++sy)
    for (int sx = 0; sx < S; ++sx) {
      const Rgba8 c = shown(keys[std::size_t(sy) * stride + std::size_t(sx) * step], background);
      r += red(c);
      g += green(c);
      b += blue(c);
    }
  const unsigned n = unsigned(S * S), half = n / 2;
  return pack_rgba(std::uint8_t((r + half) / n), std::uint8_t((g + half) / n), std::uint8_t((b + half) / n));
}

// The depth test at pixels row[x[0 .. n)]: each keeps the smaller key.
inline void light(Rgba8* __restrict row, const std::int32_t* __restrict x, std::int32_t n, std::uint32_t key) {
  for (std::int32_t t = 0; t < n; ++t) {
    Rgba8& p = row[x[t]];
    p = std::min(p, key);
  }
}

// One lens row of the EIA from its S subsampled rows `in` (fine_w apart): the views of lens l
// at in[(l S + sx) r_x + k], k = r_x - 1 - a, box-filtered as box_filter does, bit for bit.
// The channels are summed two at a time (red and blue 16 bits apart: S <= 16).
template <int kS>
void filter_lens_row(const Rgba8* in, std::size_t fine_w, int rx, int lenses, Rgba8 background, Rgba8* out, int S = kS) {
  if constexpr (kS > 0) S = kS;
  PX_ASSERT(S >= 1 && S <= 16);
  const unsigned n = unsigned(S * S), half = n / 2;
  constexpr int kChunk = 64;  // views summed at once (the loops over them vectorize)
  std::uint32_t rb[kChunk], g[kChunk];
  for (int l = 0; l < lenses; ++l) {
    const Rgba8* const base = in + std::size_t(l) * S * rx;
    Rgba8* const o = out + std::size_t(l) * rx;
    for (int k0 = 0; k0 < rx; k0 += kChunk) {
      const int nk = std::min(kChunk, rx - k0);
      std::fill(rb, rb + nk, 0u);
      std::fill(g, g + nk, 0u);
      for (int sy = 0; sy < S; ++sy)
        for (int sx = 0; sx < S; ++sx) {
          const Rgba8* const src = base + std::size_t(sy) * fine_w + std::size_t(sx) * rx + k0;
          for (int k = 0; k < nk; ++k) {
            const std::uint32_t c = src[k] == kEmpty ? background : src[k];
            rb[k] += c & 0x00ff00ffu;
            g[k] += (c >> 8) & 0xffu;
          }
        }
      for (int k = 0; k < nk; ++k)
        o[k0 + k] = ((rb[k] & 0xffffu) + half) / n | (((g[k] + half) / n) << 8) | ((((rb[k] >> 16) + half) / n) << 16) | 0xff000000u;
    }
  }
}

}  // namespace

PrrStats render_prr_eia(const ViewPoints& points, const Display& d, const RenderSettings& settings, const PrrOptions& options,
                        Image<Rgba8>& eia, StageTimer& timer, PrrWorkspace& workspace) {
  PX_ASSERT(eia.width == d.panel_px_x && eia.height == d.panel_px_y);
  PrrWorkspace::Impl& w = workspace.impl();
  const PrrStats st = w.voxelize(points, d, settings.supersample, options, timer);
  timer.time("retrace", [&] {
    const PrrGrid& g = w.grid;
    const int S = w.S, ly = d.lenses_y(), ry = d.lens_px_y, rx = d.lens_px_x;
    const std::size_t lens_w = std::size_t(d.lenses_x()) * rx, stride = std::size_t(eia.width);
    const std::size_t fine_w = lens_w * S;  // a subsampled row
    const std::size_t nrow = std::size_t(g.nk) * g.nv;
    const Rgba8 background = settings.background;
    // One task a view row b and band of lens rows [m0, m1): the EIA rows m r_y + r_y - 1 - b
    // (one under each lens row) are its alone. It lights its subsampled rows (S a lens row,
    // each S x wider: the subsampled display's EIA rows of view row b), a band small enough to
    // stay in cache while every voxel that reaches it lights its pixels there, then
    // box-filters them into its EIA rows.
    const int band = std::clamp(int((std::size_t(1) << 19) / (fine_w * S * sizeof(Rgba8))), 1, ly);
    const int bands = (ly + band - 1) / band;
    tbb::parallel_for(0, d.views_y() * bands, [&](int task) {
      const int b = task / bands, m0 = (task % bands) * band, m1 = std::min(ly, m0 + band);
      const int f0 = m0 * S, f1 = m1 * S;
      std::vector<Rgba8>& keys = w.keys.local();
      keys.assign(fine_w * std::size_t(f1 - f0), kEmpty);
      const PrrSpan* const spans = w.rows.data() + std::size_t(b) * nrow;
      const std::int32_t* const pixels = w.pixels.data();
      for (const std::uint32_t r : w.lit_rows) {
        const PrrSpan s = spans[r];
        const int lo = std::max<int>(s.lo, f0), hi = std::min<int>(s.hi, f1);
        if (lo >= hi) continue;
        for (std::uint32_t t = w.row_begin[r]; t < w.row_begin[r + 1]; ++t) {
          const Voxel& v = w.voxels[t];
          const std::uint32_t key = v.key;  // (a local: the stores below cannot change it)
          const std::int32_t* const x0 = pixels + w.pixel_begin[v.column];
          const std::int32_t n = std::int32_t(w.pixel_begin[v.column + 1] - w.pixel_begin[v.column]);
          for (int m = lo; m < hi; ++m) light(keys.data() + std::size_t(m - f0) * fine_w, x0, n, key);
        }
      }
      // EIA pixel (l, view a) of lens row m: the subsamples at subsampled lens (l S + sx, m S + sy),
      // the same view: x = (l S + sx) r_x + r_x - 1 - a.
      for (int m = m0; m < m1; ++m) {
        Rgba8* const out = eia.data.data() + std::size_t(m * ry + ry - 1 - b) * stride;
        const Rgba8* const in = keys.data() + std::size_t(m - m0) * S * fine_w;
        if (S == 1) {
          for (std::size_t x = 0; x < lens_w; ++x) out[x] = shown(in[x], background);
          continue;
        }
        switch (S) {  // (S a constant: the sums' division is a shift and the views of a lens vectorize)
          case 2: filter_lens_row<2>(in, fine_w, rx, d.lenses_x(), background, out); break;
          case 3: filter_lens_row<3>(in, fine_w, rx, d.lenses_x(), background, out); break;
          case 4: filter_lens_row<4>(in, fine_w, rx, d.lenses_x(), background, out); break;
          default: filter_lens_row<0>(in, fine_w, rx, d.lenses_x(), background, out, S);
        }
      }
    });
  });
  return st;
}

PrrStats render_prr_views(const ViewPoints& points, const Display& d, const RenderSettings& settings, const PrrOptions& options,
                          std::span<const ViewId> views, const ColorSink& sink, StageTimer& timer, PrrWorkspace& workspace) {
  PrrWorkspace::Impl& w = workspace.impl();
  const int lx = d.lenses_x(), ly = d.lenses_y();
  const std::size_t view_px = std::size_t(lx) * ly;
  // A panel small enough to hold whole, for much of the grid, is written as a frame is, and
  // the views read from it (what a viewer sees through the lenses): the frame's own work, for
  // eval's timing.
  if (std::int64_t(d.panel_px_x) * d.panel_px_y <= (std::int64_t(1) << 25) && views.size() * 8 >= std::size_t(d.view_count())) {
    if (w.eia.width != d.panel_px_x || w.eia.height != d.panel_px_y) w.eia = Image<Rgba8>(d.panel_px_x, d.panel_px_y);
    const PrrStats st = render_prr_eia(points, d, settings, options, w.eia, timer, workspace);
    timer.time("retrace", [&] {
      tbb::parallel_for(std::size_t(0), views.size(), [&](std::size_t t) {
        std::vector<Rgba8>& out = w.color.local();
        out.resize(view_px);
        extract_view(d, w.eia, views[t], out);
        sink(views[t], out);
      });
    });
    return st;
  }
  const PrrStats st = w.voxelize(points, d, settings.supersample, options, timer);
  timer.time("retrace", [&] {
    const PrrGrid& g = w.grid;
    const int S = w.S, nx = d.views_x(), fw = lx * S;
    const std::size_t nrow = std::size_t(g.nk) * g.nv;
    tbb::parallel_for(std::size_t(0), views.size(), [&](std::size_t t) {
      const ViewId v = views[t];
      std::vector<Rgba8>& key = w.keys.local();
      key.assign(view_px * S * S, kEmpty);  // the view at S x S subsamples a pixel
      const PrrSpan* const spans = w.rows.data() + std::size_t(v.b) * nrow;
      for (const Voxel& vox : w.voxels) {
        const PrrSpan cs = w.columns[std::size_t(vox.column) * nx + v.a];
        if (cs.lo == cs.hi) continue;
        const PrrSpan rs = spans[vox.row];
        for (int m = rs.lo; m < rs.hi; ++m)
          for (int l = cs.lo; l < cs.hi; ++l) {
            Rgba8& p = key[std::size_t(m) * fw + l];
            p = std::min(p, vox.key);
          }
      }
      std::vector<Rgba8>& out = w.color.local();
      out.resize(view_px);
      for (int m = 0; m < ly; ++m)
        for (int l = 0; l < lx; ++l)
          out[std::size_t(m) * lx + l] = box_filter(key.data() + (std::size_t(m) * fw + l) * S, S, 1, std::size_t(fw), settings.background);
      sink(v, out);
    });
  });
  return st;
}

}  // namespace px
