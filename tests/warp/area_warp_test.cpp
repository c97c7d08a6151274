// The area warp (warp/area_warp.h) against what a box filter of the warped line must give:
// exact pixels for a step edge at fractional shifts, occlusion both ways, disocclusion as
// missing coverage, the two sources' blend, the layers of an edge pixel, and coverage that
// sums to one over a stretched or compressed surface.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "warp/area_warp.h"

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

}  // namespace
}  // namespace px
