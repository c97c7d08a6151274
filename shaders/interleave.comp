#version 450
// Views into the EIA (src/interleave/interleave.cpp, paper eq. 5-7): pixel (l, m) of view
// (a, b) lands at EIA (l r_x + r_x - 1 - a, m r_y + r_y - 1 - b), a lens inverting its image.
// Integer only: equal to the CPU's bit for bit. One invocation per view pixel of the batch.
layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, binding = 12) readonly buffer Views { uint view_color[]; };  // slot after slot, L_x * L_y each
layout(std430, binding = 13) readonly buffer Ids { ivec2 view_id[]; };      // per slot: (a, b)
layout(std430, binding = 14) writeonly buffer Eia { uint eia[]; };          // panel_w x panel_h, row-major

uniform ivec2 u_view;   // L_x, L_y
uniform ivec2 u_lens;   // r_x, r_y: the lens pitch in pixels
uniform int u_panel_w;
uniform uint u_first;   // slot's id: view_id[u_first + slot] (a frame's ids in one buffer)

void main() {
  const ivec2 p = ivec2(gl_GlobalInvocationID.xy);
  const uint slot = gl_GlobalInvocationID.z;
  if (p.x >= u_view.x || p.y >= u_view.y) return;
  const ivec2 v = view_id[u_first + slot];
  const int x = p.x * u_lens.x + u_lens.x - 1 - v.x;
  const int y = p.y * u_lens.y + u_lens.y - 1 - v.y;
  eia[uint(y) * uint(u_panel_w) + uint(x)] = view_color[slot * uint(u_view.x * u_view.y) + uint(p.y * u_view.x + p.x)];
}
