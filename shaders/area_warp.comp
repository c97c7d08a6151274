#version 450
// The area warp's vertical pass (warp/area_warp.cpp area_warp_lines on the GPU) and the
// coverage rule after it (mdibr.cpp area_vertical). One invocation per (view, column) line,
// walking it in the CPU's order, every float operation `precise` (no fused multiply-add), so
// that the intervals, the pieces laid over one another and the merge are the CPU's. A job
// (workgroup y) is a view: its column's top layers at a (front, then back u_layer later) and
// bottom layers at b (when has_b), each column x's line of u_len samples at x * u_len, u_f
// samples a view pixel; the line's sample positions start u_origin view pixels before the
// view (the references' margin). Out: the view's premultiplied colour and depth (column-major,
// L_x lines of u_n), and the target hole filling reads (kCovered: less covered is a hole).
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer LayerQ { float l_q[]; };
layout(std430, binding = 1) readonly buffer LayerC { uint l_c[]; };  // area_warp.h PackedPremul
layout(std430, binding = 2) buffer ViewQ { float v_q[]; };
layout(std430, binding = 3) buffer ViewC { vec4 v_c[]; };            // Premul: r, g, b, a
struct Scratch {
  vec4 c2, cb;        // a back layer's warp; source b's
  float q2, qb, lo, hi;  // their depths; the extent of what a pixel holds (lay_over)
};
layout(std430, binding = 4) buffer Scratches { Scratch sc[]; };  // one a target pixel
struct Job {
  uint a, b, dst, has_b;
  float shift_a, shift_b, weight_b, pad;
};
layout(std430, binding = 5) readonly buffer Jobs { Job job[]; };
layout(std430, binding = 6) writeonly buffer TargetQ { float t_q[]; };  // +inf: a hole
layout(std430, binding = 7) writeonly buffer TargetC { uint t_c[]; };

uniform int u_lines;       // lines a view (L_x)
uniform int u_len;         // samples a line (the fine references' height)
uniform uint u_layer;      // from a front layer to its back layer
uniform int u_n;           // pixels a target line (L_y)
uniform int u_f;           // samples a pixel (R)
uniform float u_origin;    // view pixels the line starts before the view (the margin)
uniform float u_join;      // one surface in the merge: depths within this (join_dq)
uniform float u_join_fine; // neighbouring samples joined (prepare_lines)
// The plan's point-dependent values (warp_plan.comp, or the host's plan where it made them):
// the background plane behind the points' depth range.
layout(std430, binding = 15) readonly buffer Plan { float plan_q_min, plan_q_max, q_bg; };
uniform uint u_background;
uniform uint u_first;      // workgroup y's job: job[u_first + y] (a frame's jobs in one buffer)
uniform uint u_src;        // job's a and b: layers u_src samples apart
uniform uint u_dst;        // job's dst: views u_dst samples apart

const float kInf = uintBitsToFloat(0x7f800000u);
const float kSliver = 1e-3;
const float kTie = 1e-3;
const float kCovered = 0.99;

float minf(float a, float b) { return b < a ? b : a; }  // std::min
float maxf(float a, float b) { return a < b ? b : a; }  // std::max
float clampf(float x, float lo, float hi) { return x < lo ? lo : hi < x ? hi : x; }  // std::clamp

// Targets: 0 the view, 1 a back layer's scratch, 2 source b's.
float get_q(int t, uint k) { return t == 0 ? v_q[k] : t == 1 ? sc[k].q2 : sc[k].qb; }
vec4 get_c(int t, uint k) { return t == 0 ? v_c[k] : t == 1 ? sc[k].c2 : sc[k].cb; }
void set_q(int t, uint k, float q) {
  if (t == 0) v_q[k] = q; else if (t == 1) sc[k].q2 = q; else sc[k].qb = q;
}
void set_c(int t, uint k, vec4 c) {
  if (t == 0) v_c[k] = c; else if (t == 1) sc[k].c2 = c; else sc[k].cb = c;
}

vec4 unpack(uint c) {
  precise float a = float(c >> 24) * (1.0 / 255.0);
  return vec4(float(c & 0xffu), float((c >> 8) & 0xffu), float((c >> 16) & 0xffu), a);
}

// One line's samples [first, end) as a source: s its first sample.
struct Line {
  uint s;
  int first, end;
};
Line line_at(uint s) {
  int first = 0, end = u_len;
  while (first < end && !(abs(l_q[s + uint(first)]) < kInf)) ++first;
  while (end > first && !(abs(l_q[s + uint(end - 1)]) < kInf)) --end;
  return Line(s, first, end);
}
// mark_joins: samples i - 1 and i are one surface.
bool joined(uint s, int i) {
  if (i <= 0 || i >= u_len) return false;
  const float p = l_q[s + uint(i - 1)], q = l_q[s + uint(i)];
  precise float d = abs(q - p);
  return p < kInf && q < kInf && d <= u_join_fine;
}
// Sample i's warped position (X[i]).
float warped(uint s, int i, float shift) {
  const float q = l_q[s + uint(i)];
  const float qi = abs(q) < kInf ? q : 0.0;
  precise float inv_f = 1.0 / float(u_f);
  precise float x = ((float(i) + 0.5) * inv_f - u_origin) + shift * qi;
  return clampf(x, -2.0, float(u_n) + 2.0);
}

struct Piece {
  int j;
  vec4 c;
  float lo, hi, qw;
};

// lay_over: piece p over its pixel of target t (line at o).
void lay_over(Piece p, int t, uint o) {
  if (!(p.c.a > kSliver)) return;
  const uint k = o + uint(p.j);
  precise float q = p.qw / p.c.a;
  const float lo = sc[k].lo, hi = sc[k].hi;
  if (!(hi > lo)) {
    set_c(t, k, p.c);
    set_q(t, k, q);
    sc[k].lo = p.lo;
    sc[k].hi = p.hi;
    return;
  }
  precise float span = p.hi - p.lo;
  precise float overlap = maxf(0.0, minf(p.hi, hi) - maxf(p.lo, lo));
  precise float density = minf(1.0, p.c.a / maxf(span, 1e-6));
  precise float share = overlap / (hi - lo) * density;
  precise float keep = 1.0 - share;
  const vec4 c = get_c(t, k);
  precise float kept_a = c.a * keep;
  precise float r = c.r * keep + p.c.r, g = c.g * keep + p.c.g, b = c.b * keep + p.c.b, a = kept_a + p.c.a;
  set_c(t, k, vec4(r, g, b, a));
  precise float above = kept_a + kTie, below = kept_a - kTie;
  if (p.c.a > above || (p.c.a >= below && q < get_q(t, k))) set_q(t, k, q);
  sc[k].lo = minf(lo, p.lo);
  sc[k].hi = maxf(hi, p.hi);
}

// area_warp_line: line L warped by shift into target t (line at o), which starts empty.
void warp_line(Line L, float shift, int t, uint o) {
  const int first = L.first, end = L.end, n = u_n;
  if (first >= end) return;
  for (int j = 0; j < n; ++j) { sc[o + uint(j)].lo = 0.0; sc[o + uint(j)].hi = 0.0; }
  precise float inv_f = 1.0 / float(u_f);
  precise float half_f = 0.5 * inv_f;
  const float fn = float(n);
  const bool forward = shift >= 0.0;
  const int step = forward ? 1 : -1;
  Piece p = Piece(-1, vec4(0.0), 0.0, 0.0, 0.0);
  for (int i = forward ? first : end - 1; i >= first && i < end; i += step) {
    if (p.j >= 0 && !joined(L.s, forward ? i : i + 1)) {  // a new surface: lay the last one's piece
      lay_over(p, t, o);
      p.j = -1;
    }
    const float qi = l_q[L.s + uint(i)];
    if (!(abs(qi) < kInf)) continue;
    const float x = warped(L.s, i, shift);
    precise float left_mid = 0.5 * (warped(L.s, max(i - 1, first), shift) + x);
    precise float left_half = x - half_f;
    precise float right_mid = 0.5 * (x + warped(L.s, min(i + 1, end - 1), shift));
    precise float right_half = x + half_f;
    const float left = joined(L.s, i) ? left_mid : left_half;
    const float right = joined(L.s, i + 1) ? right_mid : right_half;
    const float lb = maxf(0.0, left), rb = minf(fn, right);
    if (!(rb > lb)) continue;  // folded over (hidden by its own surface) or off the line
    const vec4 c = unpack(l_c[L.s + uint(i)]);
    const int j0 = int(lb), j1 = min(n - 1, int(ceil(rb)) - 1);
    for (int kk = 0; kk <= j1 - j0; ++kk) {
      const int j = forward ? j0 + kk : j1 - kk;  // pixels in the order of the traversal
      precise float l = maxf(lb, float(j)) - float(j), h = minf(rb, float(j + 1)) - float(j);
      precise float ov = h - l;
      if (!(ov > 0.0)) continue;
      if (j != p.j) {
        if (p.j >= 0) lay_over(p, t, o);
        p = Piece(j, vec4(0.0), l, h, 0.0);
      }
      precise float r = p.c.r + c.r * ov, g = p.c.g + c.g * ov, b = p.c.b + c.b * ov, a = p.c.a + c.a * ov;
      p.c = vec4(r, g, b, a);
      precise float w = qi * c.a * ov;
      precise float qw = p.qw + w;
      p.qw = qw;
      p.lo = minf(p.lo, l);
      p.hi = maxf(p.hi, h);
    }
  }
  if (p.j >= 0) lay_over(p, t, o);
}

// area_warp_source: both layers of a source (front at s, back at s + u_layer) into target t.
void warp_source(uint s, float shift, int t, uint o) {
  warp_line(line_at(s), shift, t, o);
  const Line back = line_at(s + u_layer);
  if (back.first >= back.end) return;  // (most lines have no edge pixel)
  for (int j = 0; j < u_n; ++j) { sc[o + uint(j)].q2 = kInf; sc[o + uint(j)].c2 = vec4(0.0); }
  warp_line(back, shift, 1, o);
  for (int j = 0; j < u_n; ++j) {
    const uint k = o + uint(j);
    const vec4 cb = sc[k].c2;
    if (!(cb.a > kSliver)) continue;
    const vec4 cf = get_c(t, k);
    if (!(cf.a > kSliver)) { set_c(t, k, cb); set_q(t, k, sc[k].q2); continue; }
    precise float room = (1.0 - cf.a) / cb.a;
    const float kk = minf(1.0, room);
    precise vec4 add = cb * kk;
    precise vec4 sum = cf + add;
    set_c(t, k, sum);
    if (add.a > cf.a) set_q(t, k, sc[k].q2);
  }
}

// mdibr.cpp over(): a premultiplied colour laid over an opaque one, in 8 bits.
uint channel(float p, float rest, uint under) {
  precise float v = p + rest * float(under) + 0.5;
  return uint(minf(255.0, v));
}
uint over8(vec4 p, uint under) {
  precise float rest = 1.0 - p.a;
  return channel(p.r, rest, under & 0xffu) | channel(p.g, rest, (under >> 8) & 0xffu) << 8 |
         channel(p.b, rest, (under >> 16) & 0xffu) << 16 | 0xff000000u;
}

void main() {
  const int x = int(gl_GlobalInvocationID.x);
  if (x >= u_lines) return;
  const Job J = job[u_first + gl_WorkGroupID.y];
  const int n = u_n;
  const uint o = J.dst * u_dst + uint(x * n);
  for (int j = 0; j < n; ++j) { v_q[o + uint(j)] = kInf; v_c[o + uint(j)] = vec4(0.0); }
  warp_source(J.a * u_src + uint(x * u_len), J.shift_a, 0, o);
  if (J.has_b != 0u) {
    for (int j = 0; j < n; ++j) { sc[o + uint(j)].qb = kInf; sc[o + uint(j)].cb = vec4(0.0); }
    warp_source(J.b * u_src + uint(x * u_len), J.shift_b, 2, o);
    // One surface seen by both: the colours blend towards the nearer source (weights by
    // coverage), covering what either covers. Otherwise the nearer is laid over the farther.
    const float wb = J.weight_b;
    precise float wa = 1.0 - wb;
    for (int j = 0; j < n; ++j) {
      const uint k = o + uint(j);
      const vec4 ca = v_c[k], cb = sc[k].cb;
      const float qa = v_q[k], qb = sc[k].qb;
      if (!(cb.a > kSliver)) continue;
      if (!(ca.a > kSliver)) { v_c[k] = cb; v_q[k] = qb; continue; }
      precise float dq = abs(qa - qb);
      if (dq <= u_join) {
        const float cover = maxf(ca.a, cb.a);
        precise float norm = wa * ca.a + wb * cb.a;
        precise float ratio = cover / norm;
        const float kn = norm > 0.0 ? ratio : 0.0;
        precise float r = (wa * ca.r + wb * cb.r) * kn, g = (wa * ca.g + wb * cb.g) * kn, b = (wa * ca.b + wb * cb.b) * kn;
        v_c[k] = vec4(r, g, b, cover);
        precise float q = qa + (qb - qa) * wb;
        v_q[k] = q;
        continue;
      }
      // (a target at a source is that source wherever it has a sample)
      const bool a_near = wb <= 0.0 ? true : wb >= 1.0 ? false : qa <= qb;
      const vec4 cn = a_near ? ca : cb, cf = a_near ? cb : ca;
      const float qn = a_near ? qa : qb, qf = a_near ? qb : qa;
      precise float rest = 1.0 - cn.a;
      precise vec4 under = cf * rest;
      precise vec4 sum = cn + under;
      v_c[k] = sum;
      v_q[k] = cn.a >= under.a ? qn : qf;
    }
  }
  // The coverage rule: a pixel less covered than kCovered is a hole (hole filling finds its
  // uncovered part), unless mostly the background plane (the rest is background too).
  for (int j = 0; j < n; ++j) {
    const uint k = o + uint(j);
    const vec4 p = v_c[k];
    const float q = v_q[k];
    if (p.a >= 0.5 && p.a < kCovered && !(q < q_bg)) {
      t_q[k] = q;
      t_c[k] = over8(p, u_background);
    } else if (p.a < kCovered) {
      t_q[k] = kInf;
      t_c[k] = 0u;
    } else {
      precise float r = p.r / p.a, g = p.g / p.a, b = p.b / p.a;
      t_q[k] = q;
      t_c[k] = over8(vec4(r, g, b, 1.0), 0u);
    }
  }
}
