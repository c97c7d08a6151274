#version 450
// Hole filling of a batch of warped views (src/holes/holes.cpp on the GPU). One invocation
// per subsample: a hole (q = +inf after the vertical pass) finds the bounds of its gap along
// its column and its row in the unfilled target (the CPU reads only those, which filling
// never changes), then tries the previous frame's depth and the references exactly as
// fill_holes() does. The filled target goes to a second buffer; the first keeps the holes
// for the resolve. Targets are column-major (sample (x, y) at x * H + y).
// NO_HOLES: mdibr-noholes, every hole the background.
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer TargetQ { float t_q[]; };
layout(std430, binding = 1) readonly buffer TargetC { uint t_c[]; };
layout(std430, binding = 2) writeonly buffer FilledQ { float f_q[]; };
layout(std430, binding = 3) writeonly buffer FilledC { uint f_c[]; };
layout(std430, binding = 4) readonly buffer RefQ { float ref_q[]; };        // this frame's references, row-major each (u_ref)
layout(std430, binding = 5) readonly buffer RefC { uint ref_c[]; };
layout(std430, binding = 6) readonly buffer PrevRefQ { float prev_ref_q[]; };
layout(std430, binding = 7) readonly buffer PrevRefC { uint prev_ref_c[]; };
layout(std430, binding = 8) readonly buffer PrevDepth { float prev_depth[]; };  // every view's, L_x x L_y row-major each
struct View {
  vec4 dsx, dsy;        // float(s_x - ref s_x), float(s_y - ref s_y) per reference
  uint index, order, column, pad;  // v.index(nx); the references nearest first (2 bits each)
};
layout(std430, binding = 9) readonly buffer Views { View view[]; };
layout(std430, binding = 10) buffer Stats { uint stats[]; };  // holes, from_previous, from_side, background, copied

uniform ivec2 u_size;    // W, H: the target in subsamples
uniform ivec4 u_ref;     // this frame's references: width, height, and the margin x, y (subsamples)
uniform ivec4 u_prev_ref;  // the previous frame's (its margin may differ)
uniform ivec2 u_view;    // L_x, L_y
uniform int u_s;         // S
uniform int u_refs;      // references (4, dibr's 1)
uniform int u_has_prev;  // the previous frame's depth and references are there
uniform vec2 u_k;        // k_x, k_y: subsamples per metre on the ZPP
uniform float u_tol;     // a reference sees depth q within this
// The plan's point-dependent values (warp_plan.comp, or the host's plan where it made them):
// the background plane behind the points' depth range.
layout(std430, binding = 15) readonly buffer Plan { float plan_q_min, plan_q_max, q_bg; };
uniform uint u_background;
uniform uint u_first;    // slot's view: view[u_first + slot] (a frame's views in one buffer)


shared uint s_stats[5];

const float kInf = uintBitsToFloat(0x7f800000u);
const float kNegInf = uintBitsToFloat(0xff800000u);
bool is_nan(float v) { return (floatBitsToUint(v) & 0x7fffffffu) > 0x7f800000u; }
bool is_finite(float v) { return (floatBitsToUint(v) & 0x7fffffffu) < 0x7f800000u; }
bool is_plus_inf(float v) { return floatBitsToUint(v) == 0x7f800000u; }

void count(int i) { atomicAdd(s_stats[i], 1u); }

// fetch_from(): the colour where a reference sees depth q along this subsample's ray.
// ray_pixel(): the reference's pixel on the ray of subsample (x, y) at depth q (its margin
// included, ref: width, height, margin x, y); false where the ray leaves the reference.
bool ray_pixel(ivec4 ref, View V, int r, int x, int y, float q, out uint k) {
  precise float xr = float(x) + 0.5 - V.dsx[r] * q * u_k.x + float(ref.z);
  precise float yr = float(y) + 0.5 + V.dsy[r] * q * u_k.y + float(ref.w);
  if (!(xr >= 0.0 && yr >= 0.0 && xr < float(ref.x) && yr < float(ref.y))) return false;
  k = uint(r) * uint(ref.x * ref.y) + uint(int(yr) * ref.x + int(xr));
  return true;
}

bool fetch_from(bool previous, View V, int x, int y, float q, float tol, out uint c) {
  const ivec4 ref = previous ? u_prev_ref : u_ref;
  for (int n = 0; n < u_refs; ++n) {
    const int r = int((V.order >> (2 * n)) & 3u);
    uint k;
    if (!ray_pixel(ref, V, r, x, y, q, k)) continue;
    const float rq = previous ? prev_ref_q[k] : ref_q[k];
    precise float d = abs(rq - q);
    if (d <= tol) { c = previous ? prev_ref_c[k] : ref_c[k]; return true; }
  }
  return false;
}
// sees_beyond(): whether a reference (nearest first) holds something farther than q + tol
// on this subsample's ray at depth q: then no surface at q lies on the ray (a gap, not a
// crack); seen_q and seen_c get what it shows there.
bool sees_beyond(View V, int x, int y, float q, float tol, out float seen_q, out uint seen_c) {
  for (int n = 0; n < u_refs; ++n) {
    const int r = int((V.order >> (2 * n)) & 3u);
    uint k;
    if (!ray_pixel(u_ref, V, r, x, y, q, k)) continue;
    precise float far_bound = q + tol;
    if (ref_q[k] > far_bound) { seen_q = ref_q[k]; seen_c = ref_c[k]; return true; }
  }
  return false;
}
bool fetch(View V, int x, int y, float q, float tol, bool use_previous, out uint c) {
  return fetch_from(false, V, x, y, q, tol, c) || (use_previous && fetch_from(true, V, x, y, q, tol, c));
}

// previous_depth(): the previous frame's depth at view pixel (px, py), or the mean of its
// non-hole neighbours where it was a hole (summed in double, as the CPU does); NaN: none.
float previous_depth(uint base, int px, int py) {
  const int w = u_view.x, h = u_view.y;
  const float p = prev_depth[base + uint(py * w + px)];
  if (!is_nan(p)) return p;
  double sum = 0.0LF;
  int n = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const int x = px + dx, y = py + dy;
      if ((dx == 0 && dy == 0) || x < 0 || y < 0 || x >= w || y >= h) continue;
      const float v = prev_depth[base + uint(y * w + x)];
      if (is_finite(v)) { sum += double(v); ++n; }
    }
  return n > 0 ? float(sum / double(n)) : uintBitsToFloat(0x7fc00000u);
}

void fill(uint slot, int x, int y) {
  const int W = u_size.x, H = u_size.y;
  const uint base = slot * uint(W * H);
  const uint k = base + uint(x * H + y);
  const float q = t_q[k];
  if (q < kInf) { f_q[k] = q; f_c[k] = t_c[k]; return; }
  count(0);
#ifdef NO_HOLES
  f_q[k] = q;
  f_c[k] = u_background;
#else
  const View V = view[u_first + slot];
  const float same = 4.0 * u_tol;
  // The gap's bounds along the column, then along the row: the first sample that is no hole
  // each way (-inf and the background colour: the image edge). (Written as loops that load
  // the bound where they stop: scanning the run's ends with `while` and loading the bound
  // after it read zeros in some invocations on llvmpipe, Mesa 22.3.6.)
  float qu = kNegInf, qd = kNegInf, ql = kNegInf, qr = kNegInf;
  uint cu = u_background, cd = u_background, cl = u_background, cr = u_background;
  for (int i = y - 1; i >= 0; --i) {
    const uint j = base + uint(x * H + i);
    if (t_q[j] < kInf) { qu = t_q[j]; cu = t_c[j]; break; }
  }
  for (int i = y + 1; i < H; ++i) {
    const uint j = base + uint(x * H + i);
    if (t_q[j] < kInf) { qd = t_q[j]; cd = t_c[j]; break; }
  }
  for (int i = x - 1; i >= 0; --i) {
    const uint j = base + uint(i * H + y);
    if (t_q[j] < kInf) { ql = t_q[j]; cl = t_c[j]; break; }
  }
  for (int i = x + 1; i < W; ++i) {
    const uint j = base + uint(i * H + y);
    if (t_q[j] < kInf) { qr = t_q[j]; cr = t_c[j]; break; }
  }
  const bool up_far = qu >= qd;
  const float vq = up_far ? qu : qd;
  const uint vc = up_far ? cu : cd;
  precise float dv = abs(qu - qd);
  const bool venc = qu > kNegInf && qd > kNegInf && qu < q_bg && qd < q_bg && dv <= same;
  const bool left_far = ql >= qr;
  const float q_row = left_far ? ql : qr;
  const uint c_row = left_far ? cl : cr;
  uint c = 0u;
  float q_far = 0.0;
  if (u_has_prev != 0) {
    const float p = previous_depth(V.index * uint(u_view.x * u_view.y), x / u_s, y / u_s);
    if (is_plus_inf(p)) { f_q[k] = q_bg; f_c[k] = u_background; count(3); return; }
    if (is_finite(p) && fetch(V, x, y, p, u_tol, true, c)) { f_q[k] = p; f_c[k] = c; count(1); return; }
  }
  // The farthest of the four bounding surfaces; at or behind the background plane, or only
  // image edges: background.
  const bool vertical_far = vq > q_row;
  const float q_side = vertical_far ? vq : q_row;
  const uint c_side = vertical_far ? vc : c_row;
  precise float dr = abs(ql - qr);
  const bool enclosed = vertical_far ? venc : (ql > kNegInf && qr > kNegInf && ql < q_bg && qr < q_bg && dr <= same);
  if (!(q_side < q_bg) || q_side == kNegInf) { f_q[k] = q_bg; f_c[k] = u_background; count(3); return; }
  if (fetch(V, x, y, q_side, 4.0 * u_tol, false, c)) {
    count(2);
  } else if (!enclosed || fetch(V, x, y, q_bg, 0.0, false, c)) {
    f_q[k] = q_bg; f_c[k] = u_background; count(3); return;
  } else if (sees_beyond(V, x, y, q_side, 4.0 * u_tol, q_far, c)) {
    // A reference sees past the surface on the ray: a gap between two parts of it.
    if (!(q_far < q_bg)) { f_q[k] = q_bg; f_c[k] = u_background; count(3); return; }
    uint seen = 0u;
    if (fetch(V, x, y, q_far, 4.0 * u_tol, false, seen)) c = seen;
    f_q[k] = q_far; f_c[k] = c; count(2); return;
  } else {
    c = c_side;
    count(4);
  }
  f_q[k] = q_side;
  f_c[k] = c;
#endif
}

void main() {
  if (gl_LocalInvocationIndex < 5u) s_stats[gl_LocalInvocationIndex] = 0u;
  barrier();
  const uint i = gl_GlobalInvocationID.x, slot = gl_WorkGroupID.y;
  const int H = u_size.y;
  if (i < uint(u_size.x * H)) fill(slot, int(i) / H, int(i) % H);
  barrier();
  if (gl_LocalInvocationIndex < 5u && s_stats[gl_LocalInvocationIndex] != 0u) atomicAdd(stats[gl_LocalInvocationIndex], s_stats[gl_LocalInvocationIndex]);
}
