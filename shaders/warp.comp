#version 450
// The 1-D warp of MDIBR (src/warp/warp_kernel.inc on the GPU): one invocation per line,
// walking it in the CPU's order, so the painter's ties, the joins and every float
// operation (`precise`: no fused multiply-add) are the CPU's. A job warps source a (and b)
// into a target line and merges them as warp_lines() does; a source line may be longer than
// the target's (the references' margin: u_origin of its samples lie before the target's
// first, WarpSource.origin); lines are contiguous in the
// sources, and the target's samples are u_out_step apart (the horizontal pass writes its
// output transposed: columns are its lines, as mdibr.cpp's transpose() leaves them).
//   horizontal pass: a job per (view column, reference pair), a line per reference row;
//   vertical pass:   a job per view, a line per column of the column's intermediate pair.
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer SrcQ { float src_q[]; };
layout(std430, binding = 1) readonly buffer SrcC { uint src_c[]; };
layout(std430, binding = 2) buffer OutQ { float out_q[]; };
layout(std430, binding = 3) buffer OutC { uint out_c[]; };
layout(std430, binding = 4) buffer TmpQ { float tmp_q[]; };  // source b's warp, before the merge
layout(std430, binding = 5) buffer TmpC { uint tmp_c[]; };
struct Job {
  uint a, b, dst, has_b;   // source a's and b's index (u_src apart), the output's (u_dst apart); b present
  float shift_a, shift_b, weight_b, pad;
};
layout(std430, binding = 6) readonly buffer Jobs { Job job[]; };

uniform int u_lines;      // lines per job
uniform int u_m;          // source samples per line (more than u_n: a reference's margin)
uniform int u_n;          // target samples per line
uniform int u_origin;     // source sample u_origin lands on the target's first (the margin)
uniform uint u_out_line;  // output: offset of line l is l * u_out_line, sample j at j * u_out_step
uniform uint u_out_step;
uniform float u_join;     // surface-joining bound (warp.h mark_joins)
uniform int u_paper;      // the paper's eq. (4): floor()-truncated shifts, nothing joined
uniform uint u_first;     // workgroup y's job: job[u_first + y] (a frame's jobs in one buffer)
uniform uint u_src;       // samples from one source to the next
uniform uint u_dst;       // samples from one output to the next


const float kInf = uintBitsToFloat(0x7f800000u);

int fast_floor(float x) {
  const int i = int(x);
  return i - int(float(i) > x);
}
float clampf(float x, float lo, float hi) { return x < lo ? lo : hi < x ? hi : x; }  // std::clamp
float on_line(float x, int n) { return clampf(x, -2.0, float(n) + 2.0); }
int first_centre(float y, int n) {
  precise float z = 0.5 - on_line(y, n);
  return -fast_floor(z);
}

uint lerp_fixed(uint a, uint b, uint w) {
  const uint v = 256u - w;
  const uint rb = (((a & 0x00ff00ffu) * v + (b & 0x00ff00ffu) * w + 0x00800080u) >> 8) & 0x00ff00ffu;
  const uint g = ((((a >> 8) & 0xffu) * v + ((b >> 8) & 0xffu) * w + 0x80u) >> 8) & 0xffu;
  return rb | (g << 8) | 0xff000000u;
}
uint lerp_color(uint a, uint b, float t) {
  precise float w = t * 256.0 + 0.5;
  return lerp_fixed(a, b, uint(w));
}

// Samples i - 1 and i of the line at s are one surface (mark_joins).
bool joined(uint s, int i, int n) {
  if (i <= 0 || i >= n) return false;
  const float p = src_q[s + uint(i - 1)], q = src_q[s + uint(i)];
  precise float d = abs(q - p);
  return p < kInf && q < kInf && d <= u_join;
}

// Sample i's warped position (splat_line's X[i]; non-finite samples at their own place).
float warped(uint s, int i, float shift) {
  const float q = src_q[s + uint(i)];
  const float qi = abs(q) < kInf ? q : 0.0;
  precise float start = 0.5 - float(u_origin);
  precise float x = float(i) + start + shift * qi;
  return x;
}

float target_q(bool tmp, uint k) { return tmp ? tmp_q[k] : out_q[k]; }
void put(bool tmp, uint k, float q, uint c) {
  if (tmp) { tmp_q[k] = q; tmp_c[k] = c; } else { out_q[k] = q; out_c[k] = c; }
}

// paper_line / splat_line of the source line at s (m samples) into the target line at o (n).
void warp_source(uint s, float shift, int m, int n, bool tmp, uint o) {
  const uint st = u_out_step;
  const bool forward = shift >= 0.0;
  if (u_paper != 0) {
    for (int k = 0; k < m; ++k) {
      const int i = forward ? k : m - 1 - k;
      const float qi = src_q[s + uint(i)];
      if (!(qi < kInf)) continue;
      precise float d = shift * qi;
      const int j = i - u_origin + fast_floor(clampf(d, -float(m) - 2.0, float(m) + 2.0));
      if (j >= 0 && j < n && qi <= target_q(tmp, o + uint(j) * st)) put(tmp, o + uint(j) * st, qi, src_c[s + uint(i)]);
    }
    return;
  }
  for (int k = 0; k < m; ++k) {
    const int i = forward ? k : m - 1 - k;
    const float qi = src_q[s + uint(i)];
    if (!(abs(qi) < kInf)) continue;
    const bool join_left = joined(s, i, m), join_right = joined(s, i + 1, m);
    const float x = warped(s, i, shift);
    const uint ci = src_c[s + uint(i)];
    if (join_right) {
      const float x_next = warped(s, i + 1, shift);
      precise float left_edge = x - 0.5;
      if (!(x_next > (join_left ? x : left_edge))) continue;  // folded over: hidden by its own surface
      const int j0 = max(0, join_left ? first_centre(x, n) : first_centre(left_edge, n));
      const int j1 = min(n - 1, first_centre(x_next, n) - 1);
      precise float inv_span = 1.0 / (x_next - x);
      precise float dq = src_q[s + uint(i + 1)] - qi;
      const uint cn = src_c[s + uint(i + 1)];
      for (int j = j0; j <= j1; ++j) {
        precise float u = (float(j) + 0.5 - x) * inv_span;
        const float t = clampf(u, 0.0, 1.0);
        precise float qv = qi + dq * t;
        const uint k2 = o + uint(j) * st;
        if (qv <= target_q(tmp, k2)) put(tmp, k2, qv, t > 0.0 ? lerp_color(ci, cn, t) : ci);
      }
    } else if (join_left) {
      precise float right_edge = x + 0.5;
      if (!(right_edge > x)) continue;
      const int j0 = max(0, first_centre(x, n));
      const int j1 = min(n - 1, first_centre(right_edge, n) - 1);
      for (int j = j0; j <= j1; ++j) {
        const uint k2 = o + uint(j) * st;
        if (qi <= target_q(tmp, k2)) put(tmp, k2, qi, ci);
      }
    } else {  // an isolated sample: the one pixel whose centre it covers
      const int j = fast_floor(on_line(x, n));
      if (j >= 0 && j < n && qi <= target_q(tmp, o + uint(j) * st)) put(tmp, o + uint(j) * st, qi, ci);
    }
  }
}

void main() {
  const int l = int(gl_GlobalInvocationID.x);
  if (l >= u_lines) return;
  const Job J = job[u_first + gl_WorkGroupID.y];
  const int m = u_m, n = u_n;
  const uint sa = J.a * u_src + uint(l * m), sb = J.b * u_src + uint(l * m), o = J.dst * u_dst + uint(l) * u_out_line;
  const uint st = u_out_step;
  for (int j = 0; j < n; ++j) out_q[o + uint(j) * st] = kInf;
  warp_source(sa, J.shift_a, m, n, false, o);
  if (J.has_b == 0u) return;
  for (int j = 0; j < n; ++j) tmp_q[o + uint(j) * st] = kInf;
  warp_source(sb, J.shift_b, m, n, true, o);
  // The merge (warp_lines): a target that coincides with a source is that source wherever it
  // has a sample; in between one surface seen by both blends towards the nearer source.
  const float wb = J.weight_b;
  precise float wf = wb * 256.0 + 0.5;  // as lerp_color rounds it
  const uint w = uint(wf);
  for (int j = 0; j < n; ++j) {
    const uint k = o + uint(j) * st;
    const float qa = out_q[k], qb = tmp_q[k];
    if (wb <= 0.0) {
      if (!(qa < kInf) && qb < kInf) { out_q[k] = qb; out_c[k] = tmp_c[k]; }
    } else if (wb >= 1.0) {
      if (qb < kInf) { out_q[k] = qb; out_c[k] = tmp_c[k]; }
    } else {
      precise float d = abs(qa - qb);
      const bool same = qa < kInf && qb < kInf && d <= u_join;
      const bool take_b = !same && qb < qa;
      precise float blended = qa + (qb - qa) * wb;
      out_q[k] = same ? blended : take_b ? qb : qa;
      const uint ca = out_c[k];
      out_c[k] = same ? lerp_fixed(ca, tmp_c[k], w) : take_b ? tmp_c[k] : ca;
    }
  }
}
