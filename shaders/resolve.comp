#version 450
// The box filter of MVR's supersampled views (src/splat/splat.cpp resolve_view): each view
// pixel is the rounded mean of its S x S subsamples' colours, integer arithmetic, so equal
// to the CPU's wherever the subsamples are. Uncovered subsamples are the background.
// KEY64: the 64-bit keys (colour in the low half); else the 32-bit path's depth (empty:
// u_empty) and colour buffers.
layout(local_size_x = 8, local_size_y = 8) in;

#ifdef KEY64
layout(std430, binding = 10) readonly buffer Keys { uint64_t key[]; };
#else
layout(std430, binding = 10) readonly buffer Depth { uint depth[]; };
layout(std430, binding = 11) readonly buffer Color { uint color_out[]; };
#endif
layout(std430, binding = 12) writeonly buffer Views { uint view_color[]; };  // slot after slot, L_x * L_y each

uniform ivec2 u_view;    // L_x, L_y
uniform int u_s;         // S
uniform uint u_empty;    // depth_key(+inf)
uniform uint u_background;

uint subsample(uint index) {
#ifdef KEY64
  return uint(key[index] & 0xffffffffUL);
#else
  return depth[index] == u_empty ? u_background : color_out[index];
#endif
}

void main() {
  const ivec2 p = ivec2(gl_GlobalInvocationID.xy);
  const uint slot = gl_GlobalInvocationID.z;
  if (p.x >= u_view.x || p.y >= u_view.y) return;
  const uint sw = uint(u_view.x * u_s), base = slot * sw * uint(u_view.y * u_s);
  uint r = 0u, g = 0u, b = 0u;
  for (int sy = 0; sy < u_s; ++sy) {
    const uint row = base + uint(p.y * u_s + sy) * sw + uint(p.x * u_s);
    for (int sx = 0; sx < u_s; ++sx) {
      const uint c = subsample(row + uint(sx));
      r += c & 0xffu; g += (c >> 8) & 0xffu; b += (c >> 16) & 0xffu;
    }
  }
  const uint n = uint(u_s * u_s), half_n = n / 2u;
  view_color[slot * uint(u_view.x * u_view.y) + uint(p.y * u_view.x + p.x)] =
      ((r + half_n) / n) | (((g + half_n) / n) << 8) | (((b + half_n) / n) << 16) | 0xff000000u;
}
