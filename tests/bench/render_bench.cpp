// The frame's kernels at the paper display (48 x 27 views, S = 4: 192 x 108 subpixels):
// the splatter (points per second), each 1-D warping pass (views per second), the fast
// quality's vertical pass (views per second, 16 at once and one by one) and the interleave
// (bytes per second, beside a memcpy of the same bytes). And the machine's roofs for
// docs/performance.md's roofline: memory bandwidth (a copy far past the caches, one thread and
// two) and the vector throughput of the retrace's operation (an unsigned 32-bit min, AVX-512
// and AVX2, on registers).
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include <immintrin.h>

#include <benchmark/benchmark.h>

#include "core/cpu.h"
#include "display/display.h"
#include "interleave/interleave.h"
#include "scene/scene.h"
#include "splat/splat.h"
#include "warp/area_warp.h"
#include "warp/warp.h"

namespace px {
namespace {

constexpr int kS = 4;

const SplatPoints& scene_points() {
  static const SplatPoints p = [] {
    PointCloud c = default_scene(0.0);
    fit_to_display(c, paper_display(), FitMode::Auto);
    return prepare_splat_points(c, paper_display(), kS);
  }();
  return p;
}

void BM_Splat(benchmark::State& state) {
  const Display d = paper_display();
  const SplatPoints& pts = scene_points();
  SplatTarget t;
  for (auto _ : state) {
    t.reset(d.lenses_x() * kS, d.lenses_y() * kS, 0);
    splat_points(pts, 0, pts.size(), d.slope_x(0), d.slope_y(0), t);
    benchmark::DoNotOptimize(t.key.data.data());
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(pts.size()));
}

// A reference as a line image: rows (horizontal pass input) or columns (vertical).
LineImage reference(double sx, double sy, bool columns) {
  const Display d = paper_display();
  const int W = d.lenses_x() * kS, H = d.lenses_y() * kS;
  SplatTarget t;
  t.reset(W, H, 0);
  splat_points(scene_points(), 0, scene_points().size(), sx, sy, t);
  LineImage rows;
  rows.resize(H, W);
  for (std::size_t k = 0; k < t.key.data.size(); ++k) {
    rows.q[k] = key_depth(t.key.data[k]);
    rows.color[k] = key_color(t.key.data[k]);
  }
  if (!columns) return rows;
  LineImage cols;
  transpose(rows, cols);
  return cols;
}

// One pass for one target view: every line of two sources warped and merged, as
// mdibr.cpp does (horizontal: rows of UL + UR; vertical: columns of V_u + V_d).
// (The vertical sources here are references, not horizontally warped views: the same
// kind of content.)
void BM_WarpPass(benchmark::State& state, bool vertical) {
  const Display d = paper_display();
  const double s0 = vertical ? d.slope_y(0) : d.slope_x(0), s1 = vertical ? d.slope_y(79) : d.slope_x(79);
  LineImage a = vertical ? reference(d.slope_x(20), d.slope_y(0), true) : reference(d.slope_x(0), d.slope_y(0), false);
  LineImage b = vertical ? reference(d.slope_x(20), d.slope_y(79), true) : reference(d.slope_x(79), d.slope_y(0), false);
  const float k = float((vertical ? d.lenses_y() : d.lenses_x()) * kS / (vertical ? d.zpp_height_m() : d.zpp_width_m()));
  const float join = 3.0f * float(d.zpp_width_m() / (d.lenses_x() * kS));
  // Marked once, as the frame marks each source it warps to many targets.
  mark_joins(a, join);
  mark_joins(b, join);
  LineImage out;
  out.resize(a.lines, a.length);
  WarpScratch scratch;
  int target = 0;
  for (auto _ : state) {
    const double s = vertical ? d.slope_y(target) : d.slope_x(target);
    const float w = float((s - s0) / (s1 - s0));
    // Vertical: v grows downwards while s_y grows upwards (dv = -q k).
    const float sign = vertical ? -1.0f : 1.0f;
    for (int l = 0; l < a.lines; ++l) {
      const WarpSource sa{a.q_line(l), a.c_line(l), sign * float(s - s0) * k, false, a.joins_line(l)};
      const WarpSource sb{b.q_line(l), b.c_line(l), sign * float(s - s1) * k, false, b.joins_line(l)};
      warp_lines(sa, sb, w, a.length, join, scratch, out.q_line(l), out.c_line(l));
    }
    benchmark::DoNotOptimize(out.q.data());
    target = (target + 7) % 80;
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()));  // views
  state.counters["subpixels_per_view"] = double(a.lines) * a.length;
}

// The fast quality's vertical pass of one grid column (80 views x 48 lines, two sources with
// their two layers, as mdibr.cpp makes them: each reference row cut into view pixels of two
// layers, split_layers, then columns), 16 views at once (area_warp_views) or one by one
// (area_warp_lines).
void BM_AreaVertical(benchmark::State& state, bool lanes) {
  const Display d = paper_display();
  const int Lx = d.lenses_x(), Ly = d.lenses_y();
  const float join = 3.0f * float(d.zpp_width_m() / (Lx * kS)), join_fine = join / float(kS);
  const float ky = float(Ly / d.zpp_height_m());
  struct Layers { CoverageImage front, back; };
  const auto layers = [&](double sy) {
    const LineImage rows = reference(d.slope_x(20), sy, false);
    CoverageImage f, b;
    f.resize(rows.lines, Lx);
    b.resize(rows.lines, Lx);
    std::vector<Premul> premul(std::size_t(rows.length));
    for (int y = 0; y < rows.lines; ++y) {
      const float* q = rows.q_line(y);
      const Rgba8* c = rows.c_line(y);
      for (int i = 0; i < rows.length; ++i)
        premul[std::size_t(i)] = std::isfinite(q[i]) ? Premul{float(red(c[i])), float(green(c[i])), float(blue(c[i])), 1.0f} : Premul{};
      split_layers(q, premul.data(), Lx, kS, join, f.q_line(y), f.c_line(y), b.q_line(y), b.c_line(y));
    }
    Layers out;
    transpose(f, out.front);
    transpose(b, out.back);
    prepare_lines(out.front, join_fine);
    prepare_lines(out.back, join_fine);
    return out;
  };
  const double sy_top = d.slope_y(0), sy_bottom = d.slope_y(d.views_y() - 1);
  const Layers top = layers(sy_top), bottom = layers(sy_bottom);
  std::vector<float> out_q(std::size_t(kAreaViews) * Ly);
  std::vector<Premul> out_c(out_q.size());
  std::array<float*, kAreaViews> oq{};
  std::array<Premul*, kAreaViews> oc{};
  for (int v = 0; v < kAreaViews; ++v) {
    oq[std::size_t(v)] = out_q.data() + std::size_t(v) * Ly;
    oc[std::size_t(v)] = out_c.data() + std::size_t(v) * Ly;
  }
  AreaViewsScratch scratch;
  std::array<float, kAreaViews> sa{}, sb{}, wb{};
  for (auto _ : state) {
    for (int b0 = 0; b0 < d.views_y(); b0 += kAreaViews) {
      const int views = std::min(kAreaViews, d.views_y() - b0);
      for (int v = 0; v < views; ++v) {
        const double sy = d.slope_y(b0 + v);
        sa[std::size_t(v)] = float(-(sy - sy_top) * ky);
        sb[std::size_t(v)] = float(-(sy - sy_bottom) * ky);
        wb[std::size_t(v)] = float((sy - sy_top) / (sy_bottom - sy_top));
      }
      for (int x = 0; x < Lx; ++x) {
        AreaSource st{top.front.line(x), top.back.line(x), 0.0f}, sbt{bottom.front.line(x), bottom.back.line(x), 0.0f};
        if (lanes) {
          area_warp_views(st, sbt, sa.data(), sb.data(), wb.data(), views, Ly, kS, join, scratch, oq.data(), oc.data());
          continue;
        }
        for (int v = 0; v < views; ++v) {
          st.shift = sa[std::size_t(v)];
          sbt.shift = sb[std::size_t(v)];
          area_warp_lines(st, sbt, wb[std::size_t(v)], Ly, kS, join, scratch.scalar, oq[std::size_t(v)], oc[std::size_t(v)]);
        }
      }
      benchmark::DoNotOptimize(out_q.data());
    }
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * d.views_y());  // views
}

void BM_Interleave(benchmark::State& state) {
  const Display d = paper_display();
  ViewSet views(d, pack_rgba(10, 20, 30));
  Image<Rgba8> eia(d.panel_px_x, d.panel_px_y);
  for (auto _ : state) {
    for (int b = 0; b < d.views_y(); ++b)
      for (int a = 0; a < d.views_x(); ++a) interleave_view(d, {a, b}, views.view({a, b}), eia);
    benchmark::DoNotOptimize(eia.data.data());
  }
  state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(eia.data.size() * sizeof(Rgba8)));
}

void BM_MemcpyEia(benchmark::State& state) {
  const Display d = paper_display();
  std::vector<Rgba8> src(std::size_t(d.panel_px_x) * d.panel_px_y, 1), dst(src.size());
  for (auto _ : state) {
    std::memcpy(dst.data(), src.data(), src.size() * sizeof(Rgba8));
    benchmark::DoNotOptimize(dst.data());
  }
  state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(src.size() * sizeof(Rgba8)));
}

// A copy of 128 MB a thread (4 x this machine's 32 MB L3 for the two buffers), bytes read and
// written both counted: the bandwidth a pass that streams its data from memory can reach.
void BM_StreamCopy(benchmark::State& state) {
  const std::size_t n = std::size_t(32) << 20;  // words a buffer
  std::vector<std::uint32_t> src(n, 1), dst(n, 0);
  for (auto _ : state) {
    std::memcpy(dst.data(), src.data(), n * sizeof(std::uint32_t));
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(2 * n * sizeof(std::uint32_t)));
}

// vpminud on registers, 8 independent chains (the asm keeps GCC from folding a min with the
// same operand twice): 32-bit lane operations a second, the throughput light_view's min runs
// against (its keys in L1). kLanes 16: AVX-512's zmm; 8: AVX2's ymm.
#if defined(__GNUC__) && defined(__x86_64__)
// (GCC 12 warns inside avx512fintrin.h, where its intrinsics start from _mm512_undefined_*(),
// as in render/prr_kernel.inc.)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
__attribute__((target("avx512f"))) void min_chains_zmm(std::int64_t iterations, std::uint32_t seed) {
  __m512i a0 = _mm512_set1_epi32(int(seed)), a1 = a0, a2 = a0, a3 = a0, a4 = a0, a5 = a0, a6 = a0, a7 = a0;
  const __m512i b = _mm512_set1_epi32(int(seed >> 1));
  for (std::int64_t i = 0; i < iterations; ++i) {
    a0 = _mm512_min_epu32(a0, b), a1 = _mm512_min_epu32(a1, b), a2 = _mm512_min_epu32(a2, b), a3 = _mm512_min_epu32(a3, b);
    a4 = _mm512_min_epu32(a4, b), a5 = _mm512_min_epu32(a5, b), a6 = _mm512_min_epu32(a6, b), a7 = _mm512_min_epu32(a7, b);
    asm volatile("" : "+v"(a0), "+v"(a1), "+v"(a2), "+v"(a3), "+v"(a4), "+v"(a5), "+v"(a6), "+v"(a7));
  }
  std::array<std::uint32_t, 16> out{};
  _mm512_storeu_si512(out.data(), _mm512_min_epu32(_mm512_min_epu32(_mm512_min_epu32(a0, a1), _mm512_min_epu32(a2, a3)),
                                                   _mm512_min_epu32(_mm512_min_epu32(a4, a5), _mm512_min_epu32(a6, a7))));
  benchmark::DoNotOptimize(out);
}
#pragma GCC diagnostic pop
__attribute__((target("avx2"))) void min_chains_ymm(std::int64_t iterations, std::uint32_t seed) {
  __m256i a0 = _mm256_set1_epi32(int(seed)), a1 = a0, a2 = a0, a3 = a0, a4 = a0, a5 = a0, a6 = a0, a7 = a0;
  const __m256i b = _mm256_set1_epi32(int(seed >> 1));
  for (std::int64_t i = 0; i < iterations; ++i) {
    a0 = _mm256_min_epu32(a0, b), a1 = _mm256_min_epu32(a1, b), a2 = _mm256_min_epu32(a2, b), a3 = _mm256_min_epu32(a3, b);
    a4 = _mm256_min_epu32(a4, b), a5 = _mm256_min_epu32(a5, b), a6 = _mm256_min_epu32(a6, b), a7 = _mm256_min_epu32(a7, b);
    asm volatile("" : "+x"(a0), "+x"(a1), "+x"(a2), "+x"(a3), "+x"(a4), "+x"(a5), "+x"(a6), "+x"(a7));
  }
  std::array<std::uint32_t, 8> out{};
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.data()),
                      _mm256_min_epu32(_mm256_min_epu32(_mm256_min_epu32(a0, a1), _mm256_min_epu32(a2, a3)),
                                       _mm256_min_epu32(_mm256_min_epu32(a4, a5), _mm256_min_epu32(a6, a7))));
  benchmark::DoNotOptimize(out);
}

void BM_VectorMin(benchmark::State& state, int lanes) {
  if (lanes == 16 ? !cpu_has_x86_64_v4() : !cpu_has_x86_64_v3()) {
    state.SkipWithError("this CPU lacks the instruction set");
    return;
  }
  constexpr std::int64_t kIterations = 1 << 20;
  for (auto _ : state) (lanes == 16 ? min_chains_zmm : min_chains_ymm)(kIterations, std::uint32_t(state.iterations()));
  state.SetItemsProcessed(std::int64_t(state.iterations()) * kIterations * 8 * lanes);  // lane operations
}
BENCHMARK_CAPTURE(BM_VectorMin, avx512, 16)->Unit(benchmark::kMicrosecond)->ThreadRange(1, 2)->UseRealTime();
BENCHMARK_CAPTURE(BM_VectorMin, avx2, 8)->Unit(benchmark::kMicrosecond)->ThreadRange(1, 2)->UseRealTime();
#endif

BENCHMARK(BM_Splat)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WarpPass, horizontal, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_WarpPass, vertical, true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_AreaVertical, views_16_at_once, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_AreaVertical, views_one_by_one, false)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Interleave)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MemcpyEia)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StreamCopy)->Unit(benchmark::kMillisecond)->ThreadRange(1, 2)->UseRealTime();

}  // namespace
}  // namespace px

BENCHMARK_MAIN();
