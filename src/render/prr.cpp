#include "render/prr.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "core/cpu.h"
#include "interleave/interleave.h"
#include "render/prr_internal.h"
#include "splat/splat.h"

namespace px {
namespace {

// A pixel's key while a frame is written: the voxel's depth slab in the alpha byte, its colour
// below, so that the nearest slab wins by an unsigned min (and, within a slab, the smaller
// colour: no write order changes the result). kEmpty: nothing lit it (slabs stop at 253).
using prr_isa::kEmpty;
using prr_isa::kIrregular;
static_assert(kPrrMaxSlabs <= 254);

// Voxels of one row at most this many columns apart light their keys as one run (the gap's
// keys kEmpty): a vector of 16 keys costs what one key does.
constexpr std::uint32_t kRunGap = 16;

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
  // Slab k's centre on the lattice of dq from the ZPP, (k0 + k) dq: in the outermost views it
  // then moves its voxels by a whole number of h, so their centres project onto pixel centres
  // as in the central view. (With the slabs' faces on that lattice instead, those views put
  // every voxel centre on a pixel edge, half a subsample from either pixel: the dragon's
  // outermost row and column of views scored 0.9819 mean SSIM against 0.9910 for the rest.)
  const auto slab = [&](double q) { return std::floor(q / dq + 0.5); };
  const auto slabs = [&] { return slab(q_max) - slab(q_min) + 1; };
  for (;; dq *= 2) {  // (a deep range or a large panel: coarser slabs, on a lattice still)
    if (slabs() > kPrrMaxSlabs) continue;
    g.dq = dq;
    const double k0 = slab(q_min);
    g.nk = int(slabs());
    g.q_origin = (k0 - 0.5) * dq;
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
    if (double(g.nk) * g.nu * g.nv <= double(kPrrMaxVoxels) || g.nk == 1) return g;
  }
}

namespace {

// The pixels whose centres l + 0.5 lie in [edge(i), edge(i + 1)): the voxel's centre plane
// projected. Each edge is computed by one expression, whichever voxel asks, so the voxels of a
// slab tile a view exactly, also where an edge falls on a pixel centre (a view between the
// central and the outermost, whose slab moves its voxels by h / 2). (Rounding each voxel's
// centre +- h / 2 on its own could leave a pixel to neither neighbour or to both; the dragon's
// scores were the same.)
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
  // [a nk + k]: voxel column i of slab k lights lens column i + shift in view column a alone
  // (prr_internal.h; kIrregular: see columns), and whether slab k (view a) has a kIrregular
  // view (slab).
  std::vector<std::int32_t> shift;
  std::vector<std::uint8_t> irregular, irregular_view;
  std::int32_t shift_lo = 0, shift_hi = 0;  // the least and greatest shift
  // The frame's voxels:
  std::vector<std::int32_t> slot;  // per cell of the grid: its Accum, or -1 (reset after each frame)
  std::vector<Accum> accum;
  std::vector<Voxel> voxels, unsorted;    // the frame's, by voxel row (k nv + j), then column
  std::vector<std::uint32_t> row_begin;  // voxel row r's voxels: [row_begin[r], row_begin[r + 1])
  std::vector<std::uint32_t> by_column;  // (the counting sort's first pass: column counts)
  std::vector<prr_isa::Run> runs;        // voxel row r's runs: [run_begin[r], run_begin[r + 1])
  std::vector<std::uint32_t> run_begin;
  std::vector<std::uint32_t> run_keys;   // the runs' keys
  std::vector<std::uint8_t> lit_slabs;   // per slab, whether a voxel lies in it
  tbb::enumerable_thread_specific<std::vector<Rgba8>> keys;   // a view's (render_prr_views, view by view)
  // A task's keys of one view column, and scratch (render_prr_eia: kEmpty between tasks).
  tbb::enumerable_thread_specific<std::vector<Rgba8>> band_keys;
  tbb::enumerable_thread_specific<std::vector<prr_isa::BandRow>> band_rows;  // the voxel rows that reach a task's band
  tbb::enumerable_thread_specific<std::vector<Rgba8>> color;  // a view, box-filtered
  ViewSelection selection;
  Image<Rgba8> eia;  // render_prr_views' EIA, when the panel is small enough to write whole

  void build(const Display& display, int subsamples, const Display& fine_display, const PrrGrid& g, StageTimer& timer) {
    timer.time("table", [&] {
      const Display& f = fine_display;  // (the table's pixels: the subsampled display's)
      grid = g;
      const int nx = f.views_x(), ny = f.views_y();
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
      // Each slab's shift a view column, where its columns have one (h = 1 subsample: every
      // voxel column lights the one lens column its edges hold, i + shift), checked against
      // every voxel column's span; the others light span by span.
      shift.assign(std::size_t(g.nk) * nx, kIrregular);
      irregular.assign(std::size_t(g.nk), 0);
      irregular_view.assign(std::size_t(nx), 0);
      const int fl = f.lenses_x();
      tbb::parallel_for(0, g.nk, [&](int k) {
        for (int a = 0; a < nx; ++a) {
          const PrrSpan* const col = columns.data() + std::size_t(k) * g.nu * nx + a;
          std::int32_t off = kIrregular;
          for (int i = 0; i < g.nu && off == kIrregular; ++i) {
            const PrrSpan s = col[std::size_t(i) * nx];
            if (s.hi == s.lo + 1 && s.lo > 0 && s.hi < fl) off = s.lo - i;  // (a span no clipping made)
          }
          for (int i = 0; i < g.nu && off != kIrregular; ++i) {
            const PrrSpan s = col[std::size_t(i) * nx];
            if (s.lo != std::clamp(i + off, 0, fl) || s.hi != std::clamp(i + off + 1, 0, fl)) off = kIrregular;
          }
          shift[std::size_t(a) * g.nk + k] = off;
          if (off == kIrregular) irregular[std::size_t(k)] = 1;
        }
      });
      shift_lo = shift_hi = 0;
      for (int a = 0; a < nx; ++a)
        for (int k = 0; k < g.nk; ++k) {
          const std::int32_t off = shift[std::size_t(a) * g.nk + k];
          irregular_view[std::size_t(a)] |= off == kIrregular;
          if (off == kIrregular) continue;
          shift_lo = std::min(shift_lo, off);
          shift_hi = std::max(shift_hi, off);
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
    st.runs = runs.size();
    return st;
  }

  // How far beyond the view's frame the binning selects points (R: their supersample): the
  // grid's extent, in the points' pixels.
  Margin select_margin(double R) const {
    const PrrGrid& g = grid;
    const int lx = fine.lenses_x(), ly = fine.lenses_y();
    return {int(std::ceil(std::max(-g.u_origin, g.u_origin + g.nu * g.h - lx) * R / S)),
            int(std::ceil(std::max(-g.v_origin, g.v_origin + g.nv * g.h - ly) * R / S))};
  }

  // Bins the points the views can show into the grid's voxels, one key each.
  std::size_t bin(const ViewPoints& points, const PrrOptions& options, StageTimer& timer) {
    return timer.time("voxels", [&] {
      const PrrGrid& g = grid;
      // Grid units are the subsampled display's pixels, S a view pixel; the points' are R.
      const double R = points.supersample();
      points.select(0.0, 0.0, select_margin(R), selection);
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
      // By row, then column (two counting sorts, the second stable): a task lighting a band of
      // rows visits only the voxel rows that reach it, and a row's voxels that touch one
      // another are one run.
      const std::size_t nrow = std::size_t(g.nk) * g.nv, n = unsorted.size();
      voxels.resize(n);
      by_column.assign(std::size_t(nu) + 1, 0);
      for (const Voxel& v : unsorted) ++by_column[v.column % nu + 1];
      for (std::size_t i = 0; i < nu; ++i) by_column[i + 1] += by_column[i];
      for (const Voxel& v : unsorted) voxels[by_column[v.column % nu]++] = v;
      row_begin.assign(nrow + 1, 0);
      for (const Voxel& v : voxels) ++row_begin[v.row + 1];
      for (std::size_t r = 0; r < nrow; ++r) row_begin[r + 1] += row_begin[r];
      for (const Voxel& v : voxels) unsorted[row_begin[v.row]++] = v;
      for (std::size_t r = nrow; r > 0; --r) row_begin[r] = row_begin[r - 1];  // (back to each row's start)
      row_begin[0] = 0;
      voxels.swap(unsorted);
      runs.clear();
      run_keys.clear();
      run_begin.assign(nrow + 1, 0);
      lit_slabs.assign(std::size_t(g.nk), 0);
      const auto pad = [&] {  // (a run's keys kEmpty to a multiple of 16: prr_internal.h)
        while ((run_keys.size() - runs.back().key) % 16) run_keys.push_back(kEmpty);
      };
      for (std::size_t r = 0; r < nrow; ++r) {
        for (std::uint32_t t = row_begin[r]; t < row_begin[r + 1]; ++t) {
          const std::uint32_t i = voxels[t].column % nu;
          const bool join = t > row_begin[r] && i - std::uint32_t(runs.back().i0 + runs.back().n) <= kRunGap;
          if (!join) {
            if (t > row_begin[r]) pad();
            runs.push_back({std::int32_t(i), 0, std::uint32_t(run_keys.size())});
          }
          prr_isa::Run& run = runs.back();
          for (; std::uint32_t(run.i0 + run.n) < i; ++run.n) run_keys.push_back(kEmpty);
          run_keys.push_back(voxels[t].key);
          ++run.n;
        }
        if (row_begin[r + 1] > row_begin[r]) pad();
        run_begin[r + 1] = std::uint32_t(runs.size());
        if (row_begin[r + 1] > row_begin[r]) lit_slabs[r / nv] = 1;
      }
      return binned;
    });
  }
};

PrrTable prr_table(PrrWorkspace& workspace, const ViewPoints& points, const Display& d, int S, double voxel_px, StageTimer& timer) {
  PrrWorkspace::Impl& w = workspace.impl();
  w.prepare(points, d, S, voxel_px, timer);
  return {&w.grid, &w.fine, w.S, w.columns, w.rows, w.builds, w.select_margin(points.supersample())};
}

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

// The write kernels this run takes (prr_internal.h): x86-64-v4's where have_v4() says so,
// else x86-64-v3's where have_v3() does.
struct Kernels {
  decltype(&prr_isa::base::light_view) light_view;
  decltype(&prr_isa::base::filter_view) filter_view;
};
Kernels kernels() {
#if PX_PRR_HAVE_V4
  if (prr_isa::have_v4()) return {prr_isa::v4::light_view, prr_isa::v4::filter_view};
#endif
#if PX_PRR_HAVE_V3
  if (prr_isa::have_v3()) return {prr_isa::v3::light_view, prr_isa::v3::filter_view};
#endif
  return {prr_isa::base::light_view, prr_isa::base::filter_view};
}

}  // namespace

bool prr_isa::have_v4() {
#if PX_PRR_HAVE_V4
  return use_x86_64_v4();
#else
  return false;
#endif
}

bool prr_isa::have_v3() {
#if PX_PRR_HAVE_V3
  return !have_v4() && use_x86_64_v3();
#else
  return false;
#endif
}

PrrStats render_prr_eia(const ViewPoints& points, const Display& d, const RenderSettings& settings, const PrrOptions& options,
                        Image<Rgba8>& eia, StageTimer& timer, PrrWorkspace& workspace) {
  PX_ASSERT(eia.width == d.panel_px_x && eia.height == d.panel_px_y);
  PrrWorkspace::Impl& w = workspace.impl();
  const PrrStats st = w.voxelize(points, d, settings.supersample, options, timer);
  timer.time("retrace", [&] {
    const PrrGrid& g = w.grid;
    const int S = w.S, ly = d.lenses_y(), ry = d.lens_px_y, rx = d.lens_px_x, nx = d.views_x(), lx = d.lenses_x();
    const int fl = lx * S;  // a view's subsampled lens columns
    // A row of keys (prr_internal.h): every column a voxel reaches, lens column 0 at x_origin.
    const int x_origin = -std::min(0, w.shift_lo);
    const int width = (x_origin + std::max(fl, g.nu + w.shift_hi) + 16 + 15) / 16 * 16;
    const std::size_t stride = std::size_t(eia.width), nrow = std::size_t(g.nk) * g.nv;
    const Rgba8 background = settings.background;
    const auto [light_view, filter_view] = kernels();
    // One task a view row b and band of lens rows [m0, m1): the EIA rows m r_y + r_y - 1 - b
    // (one under each lens row) are its alone. It lists the voxel rows that reach its
    // subsampled rows (S a lens row, the subsampled display's EIA rows of view row b), then,
    // one view column at a time, lights their runs in its keys (prr_internal.h: a band small
    // enough to stay in L1) and box-filters them into its EIA pixels of that view.
    const int band = std::clamp(int((std::size_t(1) << 14) / (std::size_t(width) * S * sizeof(Rgba8))), 1, ly);
    const int bands = (ly + band - 1) / band;
    tbb::parallel_for(0, d.views_y() * bands, [&](int task) {
      const int b = task / bands, m0 = (task % bands) * band, m1 = std::min(ly, m0 + band);
      const int f0 = m0 * S, f1 = m1 * S;
      const std::size_t band_keys = std::size_t(band) * S * width;
      std::vector<Rgba8>& keys = w.band_keys.local();
      if (keys.size() != band_keys + 2 * std::size_t(fl)) keys.assign(band_keys + 2 * std::size_t(fl), kEmpty);
      std::uint32_t* const scratch = keys.data() + band_keys;
      std::vector<prr_isa::BandRow>& rows = w.band_rows.local();
      rows.clear();
      bool irregular = false;
      const PrrSpan* const spans = w.rows.data() + std::size_t(b) * nrow;
      for (int k = 0; k < g.nk; ++k) {
        if (!w.lit_slabs[std::size_t(k)]) continue;
        // The slab's voxel rows that reach the band: their spans grow with j.
        const PrrSpan* const slab = spans + std::size_t(k) * g.nv;
        const std::size_t r0 = std::size_t(k) * g.nv;
        for (std::size_t j = std::size_t(std::partition_point(slab, slab + g.nv, [&](PrrSpan s) { return s.hi <= f0; }) - slab);
             j < std::size_t(g.nv) && slab[j].lo < f1; ++j) {
          const std::uint32_t run0 = w.run_begin[r0 + j], run1 = w.run_begin[r0 + j + 1];
          if (run0 == run1) continue;
          for (int m = std::max<int>(slab[j].lo, f0); m < std::min<int>(slab[j].hi, f1); ++m)
            rows.push_back({std::uint32_t(m - f0) * std::uint32_t(width) + std::uint32_t(x_origin), std::uint32_t(k), run0, run1,
                            std::uint32_t(r0 + j)});
          irregular |= w.irregular[std::size_t(k)] != 0;
        }
      }
      for (int a = 0; a < nx; ++a) {
        const std::int32_t* const shift = w.shift.data() + std::size_t(a) * g.nk;
        light_view(keys.data(), rows.data(), rows.size(), shift, w.runs.data(), w.run_keys.data());
        if (irregular && w.irregular_view[std::size_t(a)])  // (the slabs without one shift in this view: span by span)
          for (const prr_isa::BandRow& row : rows) {
            if (shift[row.slab] != kIrregular) continue;
            std::uint32_t* const dst = keys.data() + row.row;
            for (std::uint32_t t = w.row_begin[row.voxel_row]; t < w.row_begin[row.voxel_row + 1]; ++t) {
              const Voxel& v = w.voxels[t];
              const PrrSpan cs = w.columns[std::size_t(v.column) * nx + a];
              for (int l = cs.lo; l < cs.hi; ++l) dst[l] = std::min(dst[l], v.key);
            }
          }
        // EIA pixel (l, a) of lens row m: the subsamples at subsampled lens (l S + sx, m S + sy).
        Rgba8* const out = eia.data.data() + std::size_t(m0 * ry + ry - 1 - b) * stride + std::size_t(rx - 1 - a);
        filter_view(keys.data(), width, x_origin, fl, S, m1 - m0, lx, rx, background, scratch, out, std::size_t(ry) * stride);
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
