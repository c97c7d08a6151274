#version 450
// The area warp's views from their filled targets (mdibr.cpp area_resolve on the GPU): a
// hole's pixel is what covers part of it (its premultiplied warp) over what the filling
// found; its depth for the next frame's hole filling +inf where it shows the background
// plane, NaN where it was a hole, else the depth. Targets are column-major, view pixels.
layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, binding = 0) readonly buffer TargetQ { float t_q[]; };  // before filling: +inf marks a hole
layout(std430, binding = 2) readonly buffer FilledQ { float f_q[]; };
layout(std430, binding = 3) readonly buffer FilledC { uint f_c[]; };
layout(std430, binding = 4) readonly buffer ViewC { vec4 v_c[]; };      // the area warp's premultiplied colours
struct View {
  vec4 dsx, dsy;
  uint index, order, column, pad;
};
layout(std430, binding = 9) readonly buffer Views { View view[]; };
layout(std430, binding = 11) writeonly buffer Depth { float depth[]; };      // every view's, L_x x L_y row-major each
layout(std430, binding = 12) writeonly buffer Colors { uint view_color[]; };  // slot after slot, L_x x L_y each

uniform ivec2 u_view;  // L_x, L_y
// The plan's point-dependent values (warp_plan.comp, or the host's plan where it made them):
// the background plane behind the points' depth range.
uniform uint u_first;  // slot's view: view[u_first + slot] (a frame's views in one buffer)
layout(std430, binding = 15) readonly buffer Plan { float plan_q_min, plan_q_max, q_bg; };

const float kInf = uintBitsToFloat(0x7f800000u);

float minf(float a, float b) { return b < a ? b : a; }  // std::min
uint channel(float p, float rest, uint under) {
  precise float v = p + rest * float(under) + 0.5;
  return uint(minf(255.0, v));
}
uint over8(vec4 p, uint under) {  // mdibr.cpp over()
  precise float rest = 1.0 - p.a;
  return channel(p.r, rest, under & 0xffu) | channel(p.g, rest, (under >> 8) & 0xffu) << 8 |
         channel(p.b, rest, (under >> 16) & 0xffu) << 16 | 0xff000000u;
}

void main() {
  const ivec2 p = ivec2(gl_GlobalInvocationID.xy);
  const uint slot = gl_GlobalInvocationID.z;
  if (p.x >= u_view.x || p.y >= u_view.y) return;
  const uint px = uint(u_view.x * u_view.y);
  const uint i = slot * px + uint(p.x * u_view.y + p.y), o = uint(p.y * u_view.x + p.x);
  const bool hole = !(t_q[i] < kInf);
  const float q = f_q[i];
  view_color[slot * px + o] = hole ? over8(v_c[i], f_c[i]) : f_c[i];
  depth[view[u_first + slot].index * px + o] = !(q < q_bg) ? kInf : hole ? uintBitsToFloat(0x7fc00000u) : q;
}
