// The 1-D warp at view resolution with exact area weights (docs/performance.md, "Fast
// quality: the area warp"). A source line has f samples per target pixel (the references
// are splatted f times finer than the views); every source sample owns an interval of the
// line: between the midpoints of its warped position and its neighbours' where they are one
// surface (joined, warp.h mark_joins), else 1/f pixel wide. Warped, each interval adds its
// colour to the target pixels it overlaps, weighted by the overlap, so a target pixel is the
// box filter of what lands in it: the anti-aliasing that the S x S supersampled warp gets
// from its subsamples, from S x fewer samples in each pass.
//
// Visibility: surfaces (runs of joined samples) are visited in the occlusion-compatible
// order (along the shift: later ones land nearer), and each surface's share of a pixel is
// laid over what is already there, hiding the part of it that it overlaps (exact for one
// interval per pixel, which a line's pixel holds unless three surfaces meet in it). What no
// interval covers stays uncovered: the pixel's coverage (alpha) is below 1.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace px {

// A premultiplied colour with its coverage: r, g, b in [0, 255] x a, a in [0, 1].
struct Premul {
  float r = 0, g = 0, b = 0, a = 0;
};

// The same in 8 bits a channel, as the warp's sources store it (r, g, b, a x 255 from the
// low byte up): a quarter of the memory, so that the lines a block of views warps stay in
// the core's cache (docs/performance.md).
using PackedPremul = std::uint32_t;
inline PackedPremul pack(const Premul& c) {
  const auto byte = [](float v) { return PackedPremul(v <= 0.0f ? 0.0f : v >= 255.0f ? 255.0f : v + 0.5f); };
  return byte(c.r) | byte(c.g) << 8 | byte(c.b) << 16 | byte(c.a * 255.0f) << 24;
}
inline Premul unpack(PackedPremul c) {
  return {float(c & 0xffu), float((c >> 8) & 0xffu), float((c >> 16) & 0xffu), float(c >> 24) * (1.0f / 255.0f)};
}

// One line of samples as a warp source: depths, premultiplied colours and joins (length + 1
// flags, warp.h mark_joins). [first, end) holds every finite sample (end < 0: the whole
// line), so that a line that is mostly empty (a back layer) costs only its samples.
// length: the line's samples (0: f x the target's pixels); origin: target pixels the line
// starts before the target (a reference's margin, warp.h Margin).
struct AreaLine {
  const float* q = nullptr;
  const PackedPremul* color = nullptr;
  const std::uint8_t* joins = nullptr;
  int first = 0, end = -1;
  int length = 0;
  float origin = 0.0f;
};

// A line image of premultiplied colours and depths; q = +infinity where nothing is. Row-major
// or column-major as LineImage (warp.h).
struct CoverageImage {
  int lines = 0, length = 0;
  std::vector<float> q;
  std::vector<PackedPremul> color;
  // From prepare_lines:
  std::vector<std::uint8_t> joins;  // (length + 1) a line
  std::vector<int> finite;          // each line's [first, end) of finite samples

  void resize(int n_lines, int line_length) {
    lines = n_lines;
    length = line_length;
    q.resize(std::size_t(lines) * length);
    color.resize(q.size());
    joins.clear();
    finite.clear();
  }
  float* q_line(int l) { return q.data() + std::size_t(l) * length; }
  const float* q_line(int l) const { return q.data() + std::size_t(l) * length; }
  PackedPremul* c_line(int l) { return color.data() + std::size_t(l) * length; }
  const PackedPremul* c_line(int l) const { return color.data() + std::size_t(l) * length; }
  // Line l as a warp source (after prepare_lines).
  AreaLine line(int l) const;
};

// Marks every line's joins (depths within join_dq) and finite range: what every warp of
// the lines shares.
void prepare_lines(CoverageImage& img, float join_dq);
// Transposes src (lines x length) into dst (length x lines).
void transpose(const CoverageImage& src, CoverageImage& dst);

// One source of n = f x (target length) samples and its shift in target pixels per metre
// of q: a line, and optionally the line of what lies beside it where a pixel holds two
// surfaces (an edge across the line: split_layers), which moves by its own depth.
struct AreaSource {
  AreaLine front, back;
  float shift = 0;
};

// Groups of f samples of a line (f <= 16) into one pixel each, in two layers: the nearest
// surface (samples within join_dq of the nearest) in front, the rest behind (q = +inf
// where there is none). Colours and coverage are the group's mean, so front + back is the
// box filter of the group.
void split_layers(const float* q, const Premul* color, int n_pixels, int f, float join_dq, float* front_q,
                  PackedPremul* front_c, float* back_q, PackedPremul* back_c);

// Per-thread scratch (reused; allocates once).
struct AreaScratch {
  std::vector<float> x, l, r, lo, hi, qb, q2;
  std::vector<Premul> cb, c2;
};

// Warps `a` (and `b`, when b.front.q is not null) into a target line of n pixels, f source
// samples a pixel: out_q (the depth of the surface that covers most of the pixel, +inf
// where nothing does) and out_color. weight_b in [0, 1] is b's share where both sources
// see one surface (depths within join_dq), as warp_lines (warp.h); elsewhere the nearer
// source's coverage is laid over the farther's.
void area_warp_lines(const AreaSource& a, const AreaSource& b, float weight_b, int n, int f, float join_dq,
                     AreaScratch& scratch, float* out_q, Premul* out_color);

// The views of one grid column warp the same sources in the vertical pass, with the same joins
// and traversal; only each view's shifts and weight_b differ. area_warp_views warps up to
// kAreaViews of them at once (x86-64-v4: one AVX-512 lane a view, warp_internal.h), giving bit
// for bit what area_warp_lines gives each view (tests/warp/area_warp_test.cpp); without
// AVX-512 it is that loop.
constexpr int kAreaViews = 16;

// Per-thread scratch of area_warp_views (reused; allocates once).
struct AreaViewsScratch {
  std::vector<float> lanes;  // the lane-major lines of the vector kernel
  AreaScratch scalar;        // the plain fallback's
};

// Warps sources a and b (their `shift` unused) for views v < views (1..kAreaViews) with shifts
// shift_a[v], shift_b[v] and weight_b[v] into out_q[v] and out_color[v] (n pixels each), as
// area_warp_lines(a with shift_a[v], b with shift_b[v], weight_b[v], ...) does. b.front.q null:
// a alone (shift_b and weight_b unused).
void area_warp_views(const AreaSource& a, const AreaSource& b, const float* shift_a, const float* shift_b, const float* weight_b,
                     int views, int n, int f, float join_dq, AreaViewsScratch& scratch, float* const* out_q,
                     Premul* const* out_color);

}  // namespace px
