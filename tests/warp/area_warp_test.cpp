// The area warp (warp/area_warp.h) against what a box filter of the warped line must give:
// exact pixels for a step edge at fractional shifts, occlusion both ways, disocclusion as
// missing coverage, the two sources' blend, the layers of an edge pixel, and coverage that
// sums to one over a stretched or compressed surface.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/cpu.h"
#include "warp/area_warp.h"
#include "warp/warp_internal.h"

namespace px {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr Premul kRed{255, 0, 0, 1}, kBlue{0, 0, 255, 1};

// A one-line source of n x f samples.
struct Line {
  CoverageImage img;
  Line(int n, int f) { img.resize(1, n * f); }
  void set(int i, float q, Premul c) { img.q[std::size_t(i)] = q; img.color[std::size_t(i)] = pack(c); }
  AreaSource source(float shift, float join_dq = 0.01f) {
    prepare_lines(img, join_dq);
    return {img.line(0), {}, shift};
  }
};

struct Out {
  std::vector<float> q;
  std::vector<Premul> c;
};

Out warp(const AreaSource& a, int n, int f, const AreaSource& b = {}, float weight_b = 0) {
  Out o{std::vector<float>(std::size_t(n)), std::vector<Premul>(std::size_t(n))};
  AreaScratch scratch;
  area_warp_lines(a, b, weight_b, n, f, 0.01f, scratch, o.q.data(), o.c.data());
  return o;
}

// Coverage of pixel j by [lo, hi).
float overlap(int j, float lo, float hi) { return std::max(0.0f, std::min(hi, float(j + 1)) - std::max(lo, float(j))); }

TEST(AreaWarp, StepEdgeIsTheBoxFilterOfTheShiftedEdge) {
  const int n = 8, f = 4;
  for (float shift : {0.0f, 0.3f, 0.5f, -0.5f, 1.0f, 1.37f, -2.2f}) {
    Line line(n, f);
    for (int i = 0; i < n * f; ++i) line.set(i, 1.0f, i < 13 ? kRed : kBlue);  // the edge at 13/4 px
    const Out o = warp(line.source(shift), n, f);
    const float edge = 13.0f / 4.0f + shift, left = shift, right = float(n) + shift;  // q = 1: moves by shift
    for (int j = 0; j < n; ++j) {
      const float red_part = overlap(j, left, edge), blue_part = overlap(j, edge, right);
      EXPECT_NEAR(o.c[std::size_t(j)].r, 255.0f * red_part, 1e-3f) << "shift " << shift << " pixel " << j;
      EXPECT_NEAR(o.c[std::size_t(j)].b, 255.0f * blue_part, 1e-3f) << "shift " << shift << " pixel " << j;
      EXPECT_NEAR(o.c[std::size_t(j)].a, red_part + blue_part, 1e-5f) << "shift " << shift << " pixel " << j;
    }
  }
}

TEST(AreaWarp, ALineWithAMarginBringsItOntoTheTarget) {
  // A line of (n + 2 o) f samples starting o pixels before the target (a reference's margin):
  // a surface in the margin, shifted by o pixels, covers the target's first pixels.
  const int n = 6, f = 4, o = 2;
  Line line(n + 2 * o, f);
  for (int i = 0; i < (n + 2 * o) * f; ++i) line.set(i, 1.0f, i < o * f ? kRed : kBlue);  // red: the top margin
  AreaSource s = line.source(0.0f);
  s.front.origin = float(o);
  const Out still = warp(s, n, f);
  s.shift = float(o);
  const Out moved = warp(s, n, f);
  for (int j = 0; j < n; ++j) {
    EXPECT_NEAR(still.c[std::size_t(j)].b, 255.0f, 1e-3f) << "pixel " << j;  // the margin stays off the target
    EXPECT_NEAR(moved.c[std::size_t(j)].r, j < o ? 255.0f : 0.0f, 1e-3f) << "pixel " << j;
    EXPECT_NEAR(moved.c[std::size_t(j)].a, 1.0f, 1e-5f) << "pixel " << j;
  }
}

TEST(AreaWarp, NearSurfaceHidesFarInBothDirections) {
  // The far surface (q = 2) moves twice as far as the near one (q = 1): placed on the side
  // it moves away from, it slides under the near one, whichever way the shift goes.
  const int n = 8, f = 4;
  for (float shift : {0.6f, -0.6f}) {
    const bool far_left = shift > 0.0f;
    Line line(n, f);
    for (int i = 0; i < n * f; ++i) {
      const bool far = (i < 16) == far_left;
      line.set(i, far ? 2.0f : 1.0f, far ? kRed : kBlue);
    }
    const Out o = warp(line.source(shift), n, f);
    const float near_lo = (far_left ? 4.0f : 0.0f) + shift, near_hi = (far_left ? 8.0f : 4.0f) + shift;
    const float far_lo = (far_left ? 0.0f : 4.0f) + 2.0f * shift, far_hi = (far_left ? 4.0f : 8.0f) + 2.0f * shift;
    for (int j = 0; j < n; ++j) {
      // The near surface wins where they overlap.
      const float blue = overlap(j, near_lo, near_hi);
      const float red = std::max(0.0f, overlap(j, far_lo, far_hi) - overlap(j, std::max(far_lo, near_lo), std::min(far_hi, near_hi)));
      EXPECT_NEAR(o.c[std::size_t(j)].b, 255.0f * blue, 0.05f) << "shift " << shift << " pixel " << j;
      EXPECT_NEAR(o.c[std::size_t(j)].r, 255.0f * red, 0.05f) << "shift " << shift << " pixel " << j;
      EXPECT_NEAR(o.c[std::size_t(j)].a, red + blue, 1e-3f) << "shift " << shift << " pixel " << j;
    }
  }
}

TEST(AreaWarp, SourcesBlendAndCoincideWithTheirOwnPosition) {
  const int n = 6, f = 4;
  Line a(n, f), b(n, f);
  for (int i = 0; i < n * f; ++i) {
    a.set(i, 1.0f, kRed);
    b.set(i, 1.0f, kBlue);
  }
  for (float w : {0.0f, 0.25f, 1.0f}) {
    const Out o = warp(a.source(0.0f), n, f, b.source(0.0f), w);
    for (int j = 0; j < n; ++j) {
      EXPECT_NEAR(o.c[std::size_t(j)].r, 255.0f * (1.0f - w), 0.01f);
      EXPECT_NEAR(o.c[std::size_t(j)].b, 255.0f * w, 0.01f);
      EXPECT_NEAR(o.c[std::size_t(j)].a, 1.0f, 1e-5f);
    }
  }
  // Different surfaces: the nearer covers, whatever the weight (b nearer here).
  Line near(n, f);
  for (int i = 0; i < n * f; ++i) near.set(i, 0.5f, kBlue);
  const Out o = warp(a.source(0.0f), n, f, near.source(0.0f), 0.25f);
  for (int j = 0; j < n; ++j) EXPECT_NEAR(o.c[std::size_t(j)].b, 255.0f, 0.01f);
}

TEST(AreaWarp, CoverageSumsToOneOverStretchedAndCompressedSurfaces) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const int n = 27, f = 4;
  for (int trial = 0; trial < 200; ++trial) {
    Line line(n, f);
    const float q0 = u(rng), slope = (u(rng) - 0.5f) * 0.02f, shift = (u(rng) - 0.5f) * 60.0f;
    for (int i = 0; i < n * f; ++i) line.set(i, q0 + slope * float(i), {100, 100, 100, 1});
    const Out o = warp(line.source(shift, 1.0f), n, f);
    const float start = 0.5f / f + shift * q0 - 0.5f / f, end = (n * f - 0.5f) / f + shift * (q0 + slope * float(n * f - 1)) + 0.5f / f;
    for (int j = 0; j < n; ++j) {
      const float cover = end > start ? overlap(j, start, end) : 0.0f;  // (a fold would reverse it)
      if (!(end > start)) continue;
      EXPECT_NEAR(o.c[std::size_t(j)].a, cover, 2e-3f) << "trial " << trial << " pixel " << j;
      if (o.c[std::size_t(j)].a > 0.01f) {
        EXPECT_NEAR(o.c[std::size_t(j)].r / o.c[std::size_t(j)].a, 100.0f, 0.05f);
      }
    }
  }
}

TEST(AreaWarp, FaintLayerHidesOnlyWhatItCovers) {
  // An opaque far surface (q = 2), then a nearer layer that covers 1% of its extent (an edge
  // pixel's faint front layer, q = 1) slid onto it: it hides 1% of what is under it, not
  // its whole extent.
  const int n = 4, f = 4;
  Line line(n, f);
  const float faint = 3.0f / 255.0f;  // (as 8 bits store it)
  for (int i = 0; i < n * f; ++i) line.set(i, i < 8 ? 2.0f : 1.0f, i < 8 ? kRed : Premul{0, 0, 3.0f, faint});
  const Out o = warp(line.source(1.0f), n, f);  // far: [0, 2) -> [2, 4); near: [2, 4) -> [3, 5)
  EXPECT_NEAR(o.c[2].r, 255.0f, 1e-3f);
  EXPECT_NEAR(o.c[3].r, 255.0f * (1.0f - faint), 0.01f);
  EXPECT_NEAR(o.c[3].b, 3.0f, 0.01f);
  EXPECT_NEAR(o.c[3].a, 1.0f, 1e-4f);
}

TEST(AreaWarp, SplitLayersKeepsTheBoxFilterAndPutsTheNearestInFront) {
  const int f = 4;
  const float q[8] = {1, 1, 2, 2, 2, 2, 2, kInf};
  const Premul c[8] = {kRed, kRed, kBlue, kBlue, kBlue, kBlue, kBlue, {}};
  float fq[2], bq[2];
  PackedPremul fpc[2], bpc[2];
  split_layers(q, c, 2, f, 0.01f, fq, fpc, bq, bpc);
  const Premul fc[2] = {unpack(fpc[0]), unpack(fpc[1])}, bc[2] = {unpack(bpc[0]), unpack(bpc[1])};
  EXPECT_FLOAT_EQ(fq[0], 1.0f);
  EXPECT_NEAR(fc[0].r, 255.0f * 0.5f, 0.5f);  // (8 bits)
  EXPECT_NEAR(fc[0].a, 0.5f, 0.51f / 255.0f);
  EXPECT_FLOAT_EQ(bq[0], 2.0f);
  EXPECT_NEAR(bc[0].b, 255.0f * 0.5f, 0.5f);
  EXPECT_NEAR(bc[0].a, 0.5f, 0.51f / 255.0f);
  // One surface and an empty sample: all in front, 3/4 covered, no back layer.
  EXPECT_FLOAT_EQ(fq[1], 2.0f);
  EXPECT_NEAR(fc[1].a, 0.75f, 0.51f / 255.0f);
  EXPECT_EQ(bq[1], kInf);
  EXPECT_EQ(bc[1].a, 0.0f);
}

TEST(AreaWarp, EdgeLayersMoveApartAndAddUp) {
  // A pixel half red (near, q = 1) and half blue (far, q = 2) across the line: the layers,
  // warped by shift 0, add back up to the pixel; by a shift they land where each belongs.
  const int n = 4, f = 1;
  CoverageImage front, back;
  front.resize(1, n);
  back.resize(1, n);
  for (int i = 0; i < n; ++i) {
    front.q[std::size_t(i)] = 1.0f;
    front.color[std::size_t(i)] = pack({128, 0, 0, 128.0f / 255.0f});
    back.q[std::size_t(i)] = 2.0f;
    back.color[std::size_t(i)] = pack({0, 0, 127, 127.0f / 255.0f});
  }
  prepare_lines(front, 0.01f);
  prepare_lines(back, 0.01f);
  Out o = warp({front.line(0), back.line(0), 0.0f}, n, f);
  for (int j = 0; j < n; ++j) {
    EXPECT_NEAR(o.c[std::size_t(j)].a, 1.0f, 1e-5f);
    EXPECT_NEAR(o.c[std::size_t(j)].r, 128.0f, 1e-3f);
    EXPECT_NEAR(o.c[std::size_t(j)].b, 127.0f, 1e-3f);
  }
  o = warp({front.line(0), back.line(0), 1.0f}, n, f);  // red 1 px right, blue 2 px right
  EXPECT_NEAR(o.c[0].a, 0.0f, 1e-6f);
  EXPECT_NEAR(o.c[1].r, 128.0f, 1e-3f);
  EXPECT_NEAR(o.c[1].b, 0.0f, 1e-3f);
  EXPECT_NEAR(o.c[2].b, 127.0f, 1e-3f);
}

// ---- area_warp_views: the views of a column at once, against area_warp_lines view by view ----

// A random line of n x f samples as the references give them: surfaces (runs whose depth
// steps by less than the join bound, flat, inclined or folding back), jumps between them,
// empty runs, colours of full or partial coverage; `sparse` leaves most samples empty (a back
// layer: edge pixels only).
void random_line(std::mt19937& rng, int n, int f, bool sparse, CoverageImage& img) {
  const int len = n * f;
  img.resize(1, len);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  int i = 0;
  while (i < len) {
    const int run = 1 + int(u(rng) * float(3 * f));
    const float kind = u(rng);
    const float q0 = -1.0f + 4.0f * u(rng);
    const float slope = kind < 0.3f ? 0.0f : (u(rng) - 0.5f) * 0.018f;  // |step| < join (0.01)
    const bool empty = sparse ? u(rng) < 0.8f : kind > 0.9f;
    const bool partial = u(rng) < 0.3f;
    for (int k = 0; k < run && i < len; ++k, ++i) {
      img.q[std::size_t(i)] = empty ? kInf : q0 + slope * float(k);
      const float a = partial ? 0.05f + 0.9f * u(rng) : 1.0f;
      img.color[std::size_t(i)] = empty ? 0u : pack({255.0f * a * u(rng), 255.0f * a * u(rng), 255.0f * a * u(rng), a});
    }
  }
  prepare_lines(img, 0.01f);
}

struct ViewsCase {
  int n = 27, f = 4, views = kAreaViews;
  int margin = 0;  // target pixels the lines start before the target (a reference's margin)
  bool two_sources = true, back_layers = true;
  std::vector<float> shift_a, shift_b, weight_b;
};

using ViewsKernel = void (*)(const AreaSource&, const AreaSource&, const float*, const float*, const float*, int, int, int, float,
                             AreaViewsScratch&, float* const*, Premul* const*);

void views_kernel_v4(const AreaSource& a, const AreaSource& b, const float* sa, const float* sb, const float* wb, int views, int n,
                     int f, float dq, AreaViewsScratch& scratch, float* const* oq, Premul* const* oc) {
#if PX_WARP_HAVE_V4
  warp_isa::v4::area_warp_views_isa(a, b, sa, sb, wb, views, n, f, dq, scratch.lanes, oq, oc);
#else
  (void)a, (void)b, (void)sa, (void)sb, (void)wb, (void)views, (void)n, (void)f, (void)dq, (void)scratch, (void)oq, (void)oc;
#endif
}

void views_kernel_v3(const AreaSource& a, const AreaSource& b, const float* sa, const float* sb, const float* wb, int views, int n,
                     int f, float dq, AreaViewsScratch& scratch, float* const* oq, Premul* const* oc) {
#if PX_WARP_HAVE_V3
  warp_isa::v3::area_warp_views_isa(a, b, sa, sb, wb, views, n, f, dq, scratch.lanes, oq, oc);
#else
  (void)a, (void)b, (void)sa, (void)sb, (void)wb, (void)views, (void)n, (void)f, (void)dq, (void)scratch, (void)oq, (void)oc;
#endif
}

void views_kernel_base(const AreaSource& a, const AreaSource& b, const float* sa, const float* sb, const float* wb, int views,
                       int n, int f, float dq, AreaViewsScratch& scratch, float* const* oq, Premul* const* oc) {
  warp_isa::base::area_warp_views_isa(a, b, sa, sb, wb, views, n, f, dq, scratch.scalar, oq, oc);
}

// Every view of `kernel`'s result equals area_warp_lines' for that view, bit for bit (depth
// and all four channels, every pixel). Returns the pixels compared that some surface covers.
int expect_views_match(ViewsKernel kernel, const ViewsCase& c, const CoverageImage& af, const CoverageImage& ab, const CoverageImage& bf,
                       const CoverageImage& bb, const std::string& what) {
  const auto line = [&](const CoverageImage& img) {
    AreaLine l = img.line(0);
    l.origin = float(c.margin);
    return l;
  };
  const AreaSource a{line(af), c.back_layers ? line(ab) : AreaLine{}, 0.0f};
  const AreaSource b = c.two_sources ? AreaSource{line(bf), c.back_layers ? line(bb) : AreaLine{}, 0.0f} : AreaSource{};
  const std::size_t n = std::size_t(c.n);
  std::vector<float> got_q(n * kAreaViews, -7.0f);
  std::vector<Premul> got_c(n * kAreaViews, Premul{-7, -7, -7, -7});
  std::vector<float*> oq;
  std::vector<Premul*> oc;
  for (int v = 0; v < c.views; ++v) {
    oq.push_back(got_q.data() + std::size_t(v) * n);
    oc.push_back(got_c.data() + std::size_t(v) * n);
  }
  AreaViewsScratch scratch;
  kernel(a, b, c.shift_a.data(), c.shift_b.data(), c.weight_b.data(), c.views, c.n, c.f, 0.01f, scratch, oq.data(), oc.data());
  int covered = 0;
  AreaScratch plain;
  std::vector<float> want_q(n);
  std::vector<Premul> want_c(n);
  for (int v = 0; v < c.views; ++v) {
    AreaSource sa = a, sb = b;
    sa.shift = c.shift_a[std::size_t(v)];
    sb.shift = c.shift_b[std::size_t(v)];
    area_warp_lines(sa, sb, c.weight_b[std::size_t(v)], c.n, c.f, 0.01f, plain, want_q.data(), want_c.data());
    for (std::size_t j = 0; j < n; ++j) {
      const float* g = &got_c[std::size_t(v) * n + j].r;
      const float* w = &want_c[j].r;
      EXPECT_EQ(std::memcmp(&got_q[std::size_t(v) * n + j], &want_q[j], sizeof(float)), 0)
          << what << " view " << v << " pixel " << j << ": q " << got_q[std::size_t(v) * n + j] << " want " << want_q[j];
      for (int ch = 0; ch < 4; ++ch)
        EXPECT_EQ(std::memcmp(g + ch, w + ch, sizeof(float)), 0)
            << what << " view " << v << " pixel " << j << " channel " << ch << ": " << g[ch] << " want " << w[ch];
      covered += want_c[j].a > 0.0f;
    }
    if (::testing::Test::HasFailure()) return covered;  // (one view's report is enough)
  }
  return covered;
}

// Shifts of one column's views: views v = 0.. of rows below source a's row (a's shifts
// negative, b's positive), from `start` rows away, `step` pixels a metre a row.
ViewsCase column_case(std::mt19937& rng, int views, float start, float step) {
  ViewsCase c;
  c.views = views;
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const float rows = 80.0f;
  for (int v = 0; v < kAreaViews; ++v) {
    const float b = start + float(v);
    c.shift_a.push_back(-b * step);
    c.shift_b.push_back((rows - 1.0f - b) * step);
    c.weight_b.push_back(v % 5 == 0 ? float(v % 2) : u(rng));  // weights 0 and 1 included
  }
  return c;
}

void check_views_kernel(ViewsKernel kernel) {
  std::mt19937 rng(12);
  int covered = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    const int views = 1 + trial % kAreaViews;
    ViewsCase c = column_case(rng, views, float(trial % 70), 0.02f + 0.4f * u(rng));
    c.n = trial % 7 == 0 ? 1 + trial % 5 : trial % 11 == 0 ? 40 : 27;  // (over 32 pixels: no occupancy bits)
    c.f = trial % 3 == 0 ? 1 : 4;
    c.two_sources = trial % 4 != 0;
    c.back_layers = trial % 3 != 1;
    c.margin = trial % 5 == 2 ? 1 + trial % 4 : 0;
    const int length = c.n + 2 * c.margin;
    CoverageImage af, ab, bf, bb;
    random_line(rng, length, c.f, false, af);
    random_line(rng, length, c.f, true, ab);
    random_line(rng, length, c.f, false, bf);
    random_line(rng, length, c.f, true, bb);
    covered += expect_views_match(kernel, c, af, ab, bf, bb, "trial " + std::to_string(trial));
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_GT(covered, 20000);  // (what the lines cover: the comparison is not of empty pixels)
}

#if PX_WARP_HAVE_V4
#define PX_NEEDS_V4() \
  if (!cpu_has_x86_64_v4()) GTEST_SKIP() << "this CPU has no x86-64-v4 (AVX-512)"
#else
#define PX_NEEDS_V4() GTEST_SKIP() << "built without the x86-64-v4 kernel"
#endif
#if PX_WARP_HAVE_V3
#define PX_NEEDS_V3() \
  if (!cpu_has_x86_64_v3()) GTEST_SKIP() << "this CPU has no x86-64-v3 (AVX2)"
#else
#define PX_NEEDS_V3() GTEST_SKIP() << "built without the x86-64-v3 kernel"
#endif

// Random columns of views: surfaces, folds, jumps, empty runs, partial coverage, back layers,
// one or two sources, 1 to 16 views, f = 1 and 4, lines of 1 to 40 pixels.
TEST(AreaWarpViews, VectorKernelIsTheScalarKernelBitForBit) {
  PX_NEEDS_V4();
  check_views_kernel(&views_kernel_v4);
}

// The same for x86-64-v3's kernel (8 lanes, two passes for 9 to 16 views), what a CPU with AVX2
// but no AVX-512 runs, called on its own.
TEST(AreaWarpViews, Avx2KernelIsTheScalarKernelBitForBit) {
  PX_NEEDS_V3();
  check_views_kernel(&views_kernel_v3);
}

// The plain loop, what every CPU without AVX-512 runs, called on its own (so it runs on one
// that has AVX-512 too).
TEST(AreaWarpViews, BaselineBuildIsTheScalarKernelBitForBit) { check_views_kernel(&views_kernel_base); }

// What mdibr calls: the AVX-512 kernel where the CPU has it, else the AVX2 one, else the plain
// loop; the AVX2 kernel under PARALLAX_ISA=x86-64-v3 and the plain loop under
// PARALLAX_ISA=baseline, as tools/test.sh runs this program twice more (ctest's
// isa_x86_64_v3.area_warp_test and isa_baseline.area_warp_test).
TEST(AreaWarpViews, DispatchIsTheScalarKernelBitForBit) { check_views_kernel(&area_warp_views); }

// Both traversal directions in one call: the source's own row (shift 0 and -0: forward) among
// views on either side of it, and shifts of both signs in every lane order.
void check_both_directions(ViewsKernel kernel) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 60; ++trial) {
    ViewsCase c = column_case(rng, kAreaViews, 0.0f, 0.3f);
    std::uniform_real_distribution<float> u(-1.5f, 1.5f);
    for (int v = 0; v < kAreaViews; ++v) {
      c.shift_a[std::size_t(v)] = v == 3 ? 0.0f : v == 9 ? -0.0f : u(rng);
      c.shift_b[std::size_t(v)] = v == 5 ? -0.0f : u(rng);
    }
    CoverageImage af, ab, bf, bb;
    random_line(rng, c.n, c.f, false, af);
    random_line(rng, c.n, c.f, true, ab);
    random_line(rng, c.n, c.f, false, bf);
    random_line(rng, c.n, c.f, true, bb);
    expect_views_match(kernel, c, af, ab, bf, bb, "trial " + std::to_string(trial));
    if (::testing::Test::HasFailure()) return;
  }
}
TEST(AreaWarpViews, BothTraversalDirectionsInOneCall) {
  PX_NEEDS_V4();
  check_both_directions(&views_kernel_v4);
}
TEST(AreaWarpViews, BothTraversalDirectionsInOneCallAvx2) {
  PX_NEEDS_V3();
  check_both_directions(&views_kernel_v3);
}

// Empty lines (a source, a layer or both with no sample), samples only at the line's ends,
// and shifts that move everything off the line or onto its ends.
void check_empty_and_edge_lines(ViewsKernel kernel) {
  std::mt19937 rng(3);
  const int n = 27, f = 4;
  CoverageImage empty, ends, full, sparse;
  empty.resize(1, n * f);
  std::fill(empty.q.begin(), empty.q.end(), kInf);
  std::fill(empty.color.begin(), empty.color.end(), 0u);
  prepare_lines(empty, 0.01f);
  ends = empty;
  for (int i : {0, 1, 2, n * f - 3, n * f - 2, n * f - 1}) {
    ends.q[std::size_t(i)] = i < 3 ? 0.5f : 2.0f;
    ends.color[std::size_t(i)] = pack({200, 100, 50, 1});
  }
  prepare_lines(ends, 0.01f);
  random_line(rng, n, f, false, full);
  random_line(rng, n, f, true, sparse);
  for (float step : {0.01f, 0.5f, 3.0f, 1e6f}) {
    const ViewsCase c = column_case(rng, kAreaViews, 0.0f, step);
    const std::string s = " step " + std::to_string(step);
    expect_views_match(kernel, c, empty, empty, empty, empty, "all empty" + s);
    expect_views_match(kernel, c, full, empty, empty, sparse, "b's front empty" + s);
    expect_views_match(kernel, c, empty, sparse, full, empty, "a's front empty" + s);
    expect_views_match(kernel, c, ends, ends, full, sparse, "ends" + s);
    expect_views_match(kernel, c, ends, empty, ends, ends, "ends, both" + s);
    if (::testing::Test::HasFailure()) return;
  }
}
TEST(AreaWarpViews, EmptyLinesAndLinesAtTheEdges) {
  PX_NEEDS_V4();
  check_empty_and_edge_lines(&views_kernel_v4);
}
TEST(AreaWarpViews, EmptyLinesAndLinesAtTheEdgesAvx2) {
  PX_NEEDS_V3();
  check_empty_and_edge_lines(&views_kernel_v3);
}

}  // namespace
}  // namespace px
