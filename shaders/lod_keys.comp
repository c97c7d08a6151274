#version 450
// The per-frame level of detail on the GPU (src/gl/gpu_lod.h), its first step: every point's
// Morton code of its finest cell in the CPU builder's grid (lod_internal.h cell_key and
// morton: (v - min) / cell in double, clamped to [0, 2^B - 1] and truncated; x bit above y
// above z at every depth), as two 32-bit words (low, high: llvmpipe has no 64-bit integers),
// and the identity order the sort starts from. One invocation per point. BOUNDS: before it,
// the points' bounds (the grid's cube is the host's, from them: make_grid), each invocation's
// points a grid-stride apart, as order-preserving words (min x, y, z, max x, y, z).
layout(local_size_x = 256) in;

layout(std430, binding = 0) readonly buffer X { float px[]; };
layout(std430, binding = 1) readonly buffer Y { float py[]; };
layout(std430, binding = 2) readonly buffer Z { float pz[]; };

uniform uint u_count;     // points

#if defined(BOUNDS)
layout(std430, binding = 3) buffer Box { uint box[6]; };  // the host's: ~0 three times, 0 three times

shared uint s_box[6];

uint ordered(float v) {  // as lod_cells.comp's
  uint b = floatBitsToUint(v);
  return (b & 0x80000000u) != 0u ? ~b : b | 0x80000000u;
}

void main() {
  uint t = gl_LocalInvocationID.x;
  if (t < 6u) s_box[t] = t < 3u ? 0xffffffffu : 0u;
  uvec3 lo = uvec3(0xffffffffu), hi = uvec3(0u);
  for (uint i = gl_GlobalInvocationID.x; i < u_count; i += gl_NumWorkGroups.x * 256u) {
    uvec3 v = uvec3(ordered(px[i]), ordered(py[i]), ordered(pz[i]));
    lo = min(lo, v);
    hi = max(hi, v);
  }
  barrier();
  for (uint k = 0u; k < 3u; ++k) {
    atomicMin(s_box[k], lo[k]);
    atomicMax(s_box[3u + k], hi[k]);
  }
  barrier();
  if (t < 3u) atomicMin(box[t], s_box[t]);
  else if (t < 6u) atomicMax(box[t], s_box[t]);
}
#else
layout(std430, binding = 3) writeonly buffer Key { uvec2 key[]; };
layout(std430, binding = 4) writeonly buffer Index { uint index[]; };

uniform double u_min[3];  // the grid's low corner
uniform double u_inv_cell;
uniform int u_depth;      // B

uint cell_key(float v, double lo) {
  precise double k = (double(v) - lo) * u_inv_cell;
  double top = double((1u << u_depth) - 1u);
  return uint(min(max(k, 0.0lf), top));
}

void put(inout uvec2 c, uint bit, int at) {
  if (bit == 0u) return;
  if (at < 32) c.x |= 1u << at;
  else c.y |= 1u << (at - 32);
}

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= u_count) return;
  uint kx = cell_key(px[i], u_min[0]), ky = cell_key(py[i], u_min[1]), kz = cell_key(pz[i], u_min[2]);
  uvec2 c = uvec2(0u);
  for (int b = 0; b < u_depth; ++b) {
    put(c, (kx >> b) & 1u, 3 * b + 2);
    put(c, (ky >> b) & 1u, 3 * b + 1);
    put(c, (kz >> b) & 1u, 3 * b);
  }
  key[i] = c;
  index[i] = i;
}
#endif
