// warp_lines against a plain transcription of its rule (the kernel before it was made
// fast): random lines of surfaces, gaps, folds and steep slopes must warp bit for bit the
// same, with and without precomputed joins, in both traversal directions.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "core/cpu.h"
#include "warp/warp.h"
#include "warp/warp_internal.h"

namespace px {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

int floor_int(float x) { return int(std::floor(x)); }
float on_line(float x, int n) { return std::clamp(x, -2.0f, float(n) + 2.0f); }

Rgba8 lerp(Rgba8 a, Rgba8 b, float t) {
  const std::uint32_t w = std::uint32_t(t * 256.0f + 0.5f), v = 256 - w;
  const std::uint32_t rb = (((a & 0x00ff00ffu) * v + (b & 0x00ff00ffu) * w + 0x00800080u) >> 8) & 0x00ff00ffu;
  const std::uint32_t g = ((((a >> 8) & 0xffu) * v + ((b >> 8) & 0xffu) * w + 0x80u) >> 8) & 0xffu;
  return rb | (g << 8) | 0xff000000u;
}

// The rule, sample by sample (docs/mdibr.md sec. 1 and warp.h).
void reference_line(const float* q, const Rgba8* c, float shift, int n, float join_dq, float* tq, Rgba8* tc) {
  auto joined = [&](int i, int j) { return q[i] < kInf && q[j] < kInf && std::fabs(q[i] - q[j]) <= join_dq; };
  auto write = [&](int j, float qv, Rgba8 cv) { if (qv <= tq[j]) { tq[j] = qv; tc[j] = cv; } };
  const bool forward = shift >= 0.0f;
  for (int k = 0; k < n; ++k) {
    const int i = forward ? k : n - 1 - k;
    const float qi = q[i];
    if (!(qi < kInf)) continue;
    const float x = float(i) + 0.5f + shift * qi;
    const bool jl = i > 0 && joined(i - 1, i), jr = i + 1 < n && joined(i, i + 1);
    if (!jl && !jr) {
      const int j = floor_int(on_line(x, n));
      if (j >= 0 && j < n) write(j, qi, c[i]);
      continue;
    }
    const float x_next = jr ? float(i) + 1.5f + shift * q[i + 1] : 0.0f;
    const float left = jl ? x : x - 0.5f, right = jr ? x_next : x + 0.5f;
    if (!(right > left)) continue;
    const int j0 = std::max(0, int(std::ceil(on_line(left, n) - 0.5f)));
    const int j1 = std::min(n - 1, int(std::ceil(on_line(right, n) - 0.5f)) - 1);
    for (int j = j0; j <= j1; ++j) {
      if (!jr) { write(j, qi, c[i]); continue; }
      const float t = std::clamp((float(j) + 0.5f - x) * (1.0f / (x_next - x)), 0.0f, 1.0f);
      const float qv = qi + (q[i + 1] - qi) * t;
      if (qv <= tq[j]) { tq[j] = qv; tc[j] = t > 0.0f ? lerp(c[i], c[i + 1], t) : c[i]; }
    }
  }
}

struct Line {
  std::vector<float> q;
  std::vector<Rgba8> c;
};

// Piecewise surfaces: runs of smooth depth, jumps, empty runs, the odd steep or folded bit.
Line random_line(std::mt19937& rng, int n) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  Line l;
  float q = 0.0f, slope = 0.0f;
  for (int i = 0; i < n; ++i) {
    const float r = u(rng);
    if (r < 0.06f) q = u(rng) * 2.0f - 1.0f;                // a discontinuity
    if (r > 0.94f) slope = (u(rng) - 0.5f) * 0.2f;          // a new incline (steep ones fold)
    q += slope * 0.05f;
    l.q.push_back(u(rng) < 0.05f ? kInf : q);
    l.c.push_back(pack_rgba(std::uint8_t(rng()), std::uint8_t(rng()), std::uint8_t(rng())));
  }
  return l;
}

using WarpFn = void (*)(const WarpSource&, const WarpSource&, float, int, float, WarpScratch&, float*, Rgba8*);

void check_against_rule(WarpFn warp_lines) {
  std::mt19937 rng(7);
  WarpScratch scratch;
  for (int trial = 0; trial < 3000; ++trial) {
    const int n = 1 + int(rng() % 300);
    const std::size_t N = std::size_t(n);
    const Line a = random_line(rng, n), b = random_line(rng, n);
    const float join = 0.01f + 0.05f * float(rng() % 4);
    const float shift_a = (float(int(rng() % 2001)) - 1000.0f) * 0.1f;  // up to 100 subpixels per unit q
    const float shift_b = shift_a - float(rng() % 200) * 0.5f;
    const float weight = float(rng() % 5) / 4.0f;
    // Expected: each source alone, merged as warp_lines documents.
    std::vector<float> qa(N, kInf), qb(N, kInf);
    std::vector<Rgba8> ca(N), cb(N);
    reference_line(a.q.data(), a.c.data(), shift_a, n, join, qa.data(), ca.data());
    reference_line(b.q.data(), b.c.data(), shift_b, n, join, qb.data(), cb.data());
    std::vector<float> want_q = qa;
    std::vector<Rgba8> want_c = ca;
    for (int j = 0; j < n; ++j) {
      if (weight <= 0.0f && qa[j] < kInf) continue;
      if (weight >= 1.0f && qb[j] < kInf) { want_q[j] = qb[j]; want_c[j] = cb[j]; continue; }
      if (qa[j] < kInf && qb[j] < kInf && std::fabs(qa[j] - qb[j]) <= join) {
        want_q[j] = qa[j] + (qb[j] - qa[j]) * weight;
        want_c[j] = lerp(ca[j], cb[j], weight);
      } else if (qb[j] < qa[j]) {
        want_q[j] = qb[j];
        want_c[j] = cb[j];
      }
    }
    for (bool marked : {false, true}) {
      std::vector<std::uint8_t> ja(N + 1), jb(N + 1);
      mark_joins(a.q.data(), n, join, ja.data());
      mark_joins(b.q.data(), n, join, jb.data());
      const WarpSource sa{a.q.data(), a.c.data(), shift_a, false, marked ? ja.data() : nullptr};
      const WarpSource sb{b.q.data(), b.c.data(), shift_b, false, marked ? jb.data() : nullptr};
      std::vector<float> out_q(N);
      std::vector<Rgba8> out_c(N);
      warp_lines(sa, WarpSource{}, 0.0f, n, join, scratch, out_q.data(), out_c.data());
      for (int j = 0; j < n; ++j) {
        ASSERT_EQ(std::memcmp(&out_q[std::size_t(j)], &qa[std::size_t(j)], sizeof(float)), 0) << "trial " << trial << " j " << j;
        if (qa[std::size_t(j)] < kInf) {
          ASSERT_EQ(out_c[std::size_t(j)], ca[std::size_t(j)]) << "trial " << trial << " j " << j;
        }
      }
      warp_lines(sa, sb, weight, n, join, scratch, out_q.data(), out_c.data());
      for (int j = 0; j < n; ++j) {
        ASSERT_EQ(std::memcmp(&out_q[std::size_t(j)], &want_q[std::size_t(j)], sizeof(float)), 0) << "trial " << trial << " j " << j;
        if (want_q[std::size_t(j)] < kInf) {
          ASSERT_EQ(out_c[std::size_t(j)], want_c[std::size_t(j)]) << "trial " << trial << " j " << j;
        }
      }
    }
  }
}

// warp_lines (the build the dispatch takes: x86-64-v4's where this CPU has it, the baseline's
// under PARALLAX_ISA=x86-64-v3 or baseline, as tools/test.sh runs this program twice more) and
// each build on its own.
TEST(Warp, MatchesTheRuleBitForBit) { check_against_rule(&px::warp_lines); }
TEST(Warp, BaselineBuildMatchesTheRule) { check_against_rule(&warp_isa::base::warp_lines_isa); }
TEST(Warp, X86_64_V4BuildMatchesTheRule) {
#if PX_WARP_HAVE_V4
  if (!cpu_has_x86_64_v4()) GTEST_SKIP() << "this CPU has no x86-64-v4 (AVX-512)";
  check_against_rule(&warp_isa::v4::warp_lines_isa);
#else
  GTEST_SKIP() << "built without the x86-64-v4 kernel";
#endif
}

// The dispatch (warp_lines, area_warp_views) takes x86-64-v4's build only where this CPU has
// it and PARALLAX_ISA allows it, else (area_warp_views) x86-64-v3's where the CPU has that and
// PARALLAX_ISA allows it: never a vector build under baseline (isa_baseline.warp_test), never
// x86-64-v4's under x86-64-v3 (isa_x86_64_v3.warp_test).
TEST(Warp, DispatchFollowsParallaxIsa) {
  const char* isa = std::getenv("PARALLAX_ISA");
  const bool baseline = isa && std::strcmp(isa, "baseline") == 0, v3_cap = isa && std::strcmp(isa, "x86-64-v3") == 0;
  const bool v4 = PX_WARP_HAVE_V4 && cpu_has_x86_64_v4() && !baseline && !v3_cap;
  EXPECT_EQ(warp_isa::have_v4(), v4) << "PARALLAX_ISA=" << (isa ? isa : "");
  EXPECT_EQ(warp_isa::have_v3(), PX_WARP_HAVE_V3 && cpu_has_x86_64_v3() && !baseline && !v4) << "PARALLAX_ISA=" << (isa ? isa : "");
}

TEST(Warp, MarkJoins) {
  const std::vector<float> q = {0.0f, 0.005f, 0.5f, kInf, kInf, 0.5f, std::nanf("")};
  std::vector<std::uint8_t> j(q.size() + 1);
  mark_joins(q.data(), int(q.size()), 0.01f, j.data());
  EXPECT_EQ(j, (std::vector<std::uint8_t>{0, 1, 0, 0, 0, 0, 0, 0}));
}

}  // namespace
}  // namespace px

namespace {

TEST(Warp, ASourceWithAMarginBringsItOntoTheTarget) {
  // A source of n + 2 o samples whose sample o is the target's first (a reference's margin):
  // unshifted, the target is its middle n; shifted by o pixels, its first n, the margin's
  // samples included; nothing beyond the source reaches the target.
  const int n = 8, o = 3, m = n + 2 * o;
  std::vector<float> q(m, 1.0f);
  std::vector<px::Rgba8> c(m);
  for (int i = 0; i < m; ++i) c[std::size_t(i)] = px::pack_rgba(std::uint8_t(10 * i), 0, 0);
  px::WarpScratch scratch;
  std::vector<float> out_q(n);
  std::vector<px::Rgba8> out_c(n);
  for (const bool paper : {false, true})
    for (const float shift : {0.0f, float(o), -float(o)}) {
      px::WarpSource s{q.data(), c.data(), shift, paper};
      s.length = m;
      s.origin = o;
      px::warp_lines(s, px::WarpSource{}, 0.0f, n, 0.5f, scratch, out_q.data(), out_c.data());
      for (int j = 0; j < n; ++j)
        EXPECT_EQ(out_c[std::size_t(j)], c[std::size_t(j + o - int(shift))]) << "shift " << shift << " paper " << paper << " pixel " << j;
    }
}

TEST(Warp, PaperModeTruncatesTheShiftToWholeSubpixels) {
  // mdibr-paper's warp (paper eq. 4): sample i of depth q lands on pixel i + floor(shift q),
  // one pixel per sample, nothing joined; the exact warp puts it at i + 0.5 + shift q and
  // fills between joined samples instead.
  const int n = 16;
  std::vector<float> q(n, 0.5f);
  std::vector<px::Rgba8> c(n);
  for (int i = 0; i < n; ++i) c[std::size_t(i)] = px::pack_rgba(std::uint8_t(10 * i), 0, 0);
  px::WarpScratch scratch;
  std::vector<float> out_q(n);
  std::vector<px::Rgba8> out_c(n);
  for (const float shift : {5.4f, -4.6f}) {  // shift q = 2.7 and -2.3: floor 2 and -3
    const int m = int(std::floor(shift * 0.5f));
    px::warp_lines({q.data(), c.data(), shift, true}, px::WarpSource{}, 0.0f, n, 1.0f, scratch, out_q.data(), out_c.data());
    for (int j = 0; j < n; ++j) {
      const int i = j - m;
      if (i >= 0 && i < n) {
        EXPECT_EQ(out_c[std::size_t(j)], c[std::size_t(i)]) << "shift " << shift << " pixel " << j;
        EXPECT_EQ(out_q[std::size_t(j)], 0.5f);
      } else {
        EXPECT_EQ(out_q[std::size_t(j)], px::kInf) << "shift " << shift << " pixel " << j << " is reached by no sample";
      }
    }
    // The exact warp differs: it interpolates between the samples that straddle each centre.
    std::vector<float> exact_q(n);
    std::vector<px::Rgba8> exact_c(n);
    px::warp_lines({q.data(), c.data(), shift, false}, px::WarpSource{}, 0.0f, n, 1.0f, scratch, exact_q.data(), exact_c.data());
    EXPECT_NE(exact_c, out_c) << "shift " << shift;
  }
}

}  // namespace
