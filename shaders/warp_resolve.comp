#version 450
// The box filter of a batch of warped, filled views (mdibr.cpp resolve_warped on the GPU):
// each view pixel the rounded mean of its S x S subsamples (integers, as the CPU), and its
// depth for the next frame's hole filling: the farthest surface under it, +inf where it shows
// only background, NaN where a hole was filled with a surface. Targets are column-major.
layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, binding = 0) readonly buffer TargetQ { float t_q[]; };  // before filling: +inf marks a hole
layout(std430, binding = 2) readonly buffer FilledQ { float f_q[]; };
layout(std430, binding = 3) readonly buffer FilledC { uint f_c[]; };
struct View {
  vec4 dsx, dsy;
  uint index, order, column, pad;
};
layout(std430, binding = 9) readonly buffer Views { View view[]; };
layout(std430, binding = 11) writeonly buffer Depth { float depth[]; };      // every view's, L_x x L_y row-major each
layout(std430, binding = 12) writeonly buffer Colors { uint view_color[]; };  // slot after slot, L_x x L_y each

uniform ivec2 u_view;  // L_x, L_y
uniform int u_s;       // S
// The plan's point-dependent values (warp_plan.comp, or the host's plan where it made them):
// the background plane behind the points' depth range.
uniform uint u_first;  // slot's view: view[u_first + slot] (a frame's views in one buffer)
layout(std430, binding = 15) readonly buffer Plan { float plan_q_min, plan_q_max, q_bg; };


const float kInf = uintBitsToFloat(0x7f800000u);

void main() {
  const ivec2 p = ivec2(gl_GlobalInvocationID.xy);
  const uint slot = gl_GlobalInvocationID.z;
  if (p.x >= u_view.x || p.y >= u_view.y) return;
  const int S = u_s, H = u_view.y * S;
  const uint base = slot * uint(u_view.x * S * H);
  uint r = 0u, g = 0u, b = 0u;
  float far = -kInf;
  bool hole = false;
  for (int x = p.x * S; x < (p.x + 1) * S; ++x)
    for (int y = p.y * S; y < (p.y + 1) * S; ++y) {
      const uint k = base + uint(x * H + y);
      const uint c = f_c[k];
      r += c & 0xffu; g += (c >> 8) & 0xffu; b += (c >> 16) & 0xffu;
      const float q = f_q[k];
      const bool surface = q < q_bg;  // not background
      hole = hole || (!(t_q[k] < kInf) && surface);
      far = surface && far < q ? q : far;
    }
  const uint n = uint(S * S), half_n = n / 2u;
  const uint o = uint(p.y * u_view.x + p.x);
  view_color[slot * uint(u_view.x * u_view.y) + o] =
      ((r + half_n) / n) | (((g + half_n) / n) << 8) | (((b + half_n) / n) << 16) | 0xff000000u;
  depth[view[u_first + slot].index * uint(u_view.x * u_view.y) + o] =
      hole ? uintBitsToFloat(0x7fc00000u) : far > -kInf ? far : kInf;
}
