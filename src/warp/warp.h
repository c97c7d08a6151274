// 3D image warping between views of the camera array, in two separable 1-D passes
// (docs/mdibr.md sec. 1, steps 2-3, and sec. 2). A sample of parallax depth q moves by exactly
// (s_target - s_source) q k subpixels along its row (k = subpixels per metre on the ZPP),
// so a horizontal pass changes s_x only and a vertical pass s_y only: exact, no floor().
//
// Beyond the paper: neighbouring source samples of one surface (depths within join_dq)
// are joined, and every target pixel between their warped positions is filled by linear
// interpolation, so stretched surfaces get no cracks; a gap opens only across a depth
// discontinuity (a disocclusion). Where both sources cover a pixel at about the same
// depth (within join_dq), the colours blend towards the source nearer to the target, so a
// target that coincides with a source reproduces it exactly.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/image.h"
#include "core/point_cloud.h"

namespace px {

// A colour + depth image stored line after line; q = +infinity where empty. Row-major for
// references (a line is a row), column-major for the passes' outputs (a line is a column),
// so both passes walk memory contiguously.
struct LineImage {
  int lines = 0, length = 0;  // number of lines, samples per line
  std::vector<float> q;
  std::vector<Rgba8> color;
  // Optional, from mark_joins: (length + 1) flags a line, joins_line(l)[i] = 1 where samples
  // i - 1 and i of line l are one surface. A source warped to many targets marks them once.
  std::vector<std::uint8_t> joins;

  void resize(int n_lines, int line_length) {
    lines = n_lines;
    length = line_length;
    q.resize(std::size_t(lines) * length);
    color.resize(q.size());
    joins.clear();  // stale once the samples change
  }
  float* q_line(int l) { return q.data() + std::size_t(l) * length; }
  const float* q_line(int l) const { return q.data() + std::size_t(l) * length; }
  Rgba8* c_line(int l) { return color.data() + std::size_t(l) * length; }
  const Rgba8* c_line(int l) const { return color.data() + std::size_t(l) * length; }
  const std::uint8_t* joins_line(int l) const {
    return joins.empty() ? nullptr : joins.data() + std::size_t(l) * (std::size_t(length) + 1);
  }
};

// A reference view: a LineImage row-major (lines = rows) at the targets' subpixel
// resolution, and its camera slopes. MDIBR keeps four, in Corner order (display.h). With a
// margin, the image is (W + 2 margin.x) x (H + 2 margin.y) and its pixel
// (u + margin.x, v + margin.y) is the view's subpixel (u, v).
struct ReferenceView {
  LineImage image;
  double sx = 0, sy = 0;
  Margin margin;
};

// Which neighbouring samples of a line are one surface: both finite, depths within join_dq.
// joins has n + 1 entries: joins[i] for samples i - 1 and i (joins[0] = joins[n] = 0).
void mark_joins(const float* q, int n, float join_dq, std::uint8_t* joins);
// Marks every line of img (fills img.joins).
void mark_joins(LineImage& img, float join_dq);

// One source of a 1-D warp: a line of n samples and its shift, subpixels per metre of q.
// paper: the paper's eq. (4) instead, for comparison: the shift truncated to whole
// subpixels with floor() and every sample written to one pixel, nothing joined.
// joins: the line's mark_joins flags (length + 1 entries), or null to mark them per call.
// length: the source's samples (0: as many as the target's); sample i lands at target
// position i - origin (+ its shift): a reference's margin, the samples beyond the target's
// ends that a shift can bring onto it.
struct WarpSource {
  const float* q = nullptr;
  const Rgba8* color = nullptr;
  float shift = 0.0f;
  bool paper = false;
  const std::uint8_t* joins = nullptr;
  int length = 0, origin = 0;
};

// Scratch for warp_lines (one target line); reused across calls, allocates once.
struct WarpScratch {
  std::vector<float> qb, x;
  std::vector<Rgba8> cb;
  std::vector<int> first;
  std::vector<std::uint8_t> joins;
};

// Warps source a (and b, when b.q is not null) into a target line of n samples:
// out_q / out_color hold n entries. weight_b in [0, 1] is b's share where both sources see
// one surface (its fraction of the baseline from a towards the target's position).
void warp_lines(const WarpSource& a, const WarpSource& b, float weight_b, int n, float join_dq,
                WarpScratch& scratch, float* out_q, Rgba8* out_color);

// Transposes src (lines x length) into dst (length x lines): rows <-> columns.
void transpose(const LineImage& src, LineImage& dst);

}  // namespace px
