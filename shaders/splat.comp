#version 450
// MVR's splat of points into a batch of supersampled views (src/splat/splat.cpp on the GPU).
// One invocation per (point, view) item: items are numbered over the batch's segments, each
// a run of points one view splats (its level-of-detail ranges), found by binary search.
// The arithmetic is splat_points()'s, `precise` so the compiler fuses no multiply-add the
// CPU does not, so positions and coverage are the CPU's bit for bit.
//
// Variants (#defines from src/gl/gl_backend.cpp):
//   KEY64       one pass: the 64-bit key depth_key(q) << 32 | colour, atomicMin
//               (GL_NV_shader_atomic_int64 + GL_ARB_gpu_shader_int64);
//   DEPTH_PASS  the 32-bit path's first pass: atomicMin of depth_key(q) alone;
//   COLOR_PASS  its second: where the subpixel's depth is this point's, atomicMin of the
//               colour, so equal depths keep the smaller colour, as the 64-bit min does.
//   COUNTED     (with any of them) the batch's segments and items from a buffer that an
//               earlier dispatch wrote (lod_select.comp PACK: each camera's level and
//               chunks chosen on the GPU), the dispatch indirect, sized by it.
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer U0 { float u0[]; };
layout(std430, binding = 1) readonly buffer V0 { float v0[]; };
layout(std430, binding = 2) readonly buffer Du { float du[]; };
layout(std430, binding = 3) readonly buffer Dv { float dv[]; };
layout(std430, binding = 4) readonly buffer Rx { float rx[]; };
layout(std430, binding = 5) readonly buffer Ry { float ry[]; };
layout(std430, binding = 6) readonly buffer Q { float q[]; };
layout(std430, binding = 7) readonly buffer Col { uint color[]; };
// segment k: (view slot in the batch, first point, points, first item)
layout(std430, binding = 8) readonly buffer Segments { uvec4 segment[]; };
layout(std430, binding = 9) readonly buffer Slopes { vec2 slope[]; };  // per slot: (s_x, s_y)
#ifdef KEY64
layout(std430, binding = 10) buffer Keys { uint64_t key[]; };
#else
layout(std430, binding = 10) buffer Depth { uint depth[]; };
#ifdef COLOR_PASS
layout(std430, binding = 11) buffer Color { uint color_out[]; };
#endif
#endif

#ifdef COUNTED
layout(std430, binding = 13) readonly buffer Counts { uint counts[]; };  // segments, items
#define u_segments counts[0]
#define u_items counts[1]
#else
uniform uint u_segments;  // segments in the batch
uniform uint u_items;     // items in the batch (points summed over its views)
#endif
uniform ivec2 u_size;     // the supersampled view, subpixels (a reference's margin included)
uniform vec2 u_offset;    // where the view's frame starts in it: a reference's margin, subpixels (splat_points' margin)

// q as an unsigned key that sorts like the float (splat.h depth_key).
uint depth_key(float v) {
  uint u = floatBitsToUint(v);
  return (u & 0x80000000u) != 0u ? ~u : (u | 0x80000000u);
}

void write(uint index, uint dk, uint c) {
#if defined(KEY64)
  atomicMin(key[index], (uint64_t(dk) << 32) | uint64_t(c));
#elif defined(DEPTH_PASS)
  atomicMin(depth[index], dk);
#else
  if (depth[index] == dk) atomicMin(color_out[index], c);
#endif
}

void splat(uint i, uint slot) {
  // Culled points kept in place (a level of detail's) have NaN positions: tested on the
  // bits, which no compiler can assume away.
  if ((floatBitsToUint(u0[i]) & 0x7fffffffu) > 0x7f800000u) return;
  const vec2 s = slope[slot];
  precise float U = u0[i] + s.x * du[i] + u_offset.x;
  precise float V = v0[i] + s.y * dv[i] + u_offset.y;
  const float r_x = rx[i], r_y = ry[i];
  const float fW = float(u_size.x), fH = float(u_size.y);
  precise float right = U + r_x, bottom = V + r_y, left = U - r_x, top = V - r_y;
  if (!(right >= 0.0 && bottom >= 0.0 && left < fW && top < fH)) return;
  const uint dk = depth_key(q[i]);
  const uint c = color[i];
  const uint base = slot * uint(u_size.x) * uint(u_size.y);
  const bool inside = U >= 0.0 && V >= 0.0 && U < fW && V < fH;
  if (r_x < 0.5 && r_y < 0.5) {
    // No subpixel centre but the containing one can lie inside the ellipse.
    if (inside) write(base + uint(V) * uint(u_size.x) + uint(U), dk, c);
    return;
  }
  // Centres (x + 0.5, y + 0.5) inside the ellipse, clipped in float before the conversion,
  // plus the containing subpixel (so thin ellipses never vanish between centres).
  precise float ex0 = U - r_x - 0.5, ex1 = U + r_x - 0.5, ey0 = V - r_y - 0.5, ey1 = V + r_y - 0.5;
  const int x0 = int(max(0.0, ceil(ex0)));
  const int x1 = int(min(fW - 1.0, floor(ex1)));
  const int y0 = int(max(0.0, ceil(ey0)));
  const int y1 = int(min(fH - 1.0, floor(ey1)));
  precise float irx2 = 1.0 / (r_x * r_x), iry2 = 1.0 / (r_y * r_y);
  for (int y = y0; y <= y1; ++y) {
    precise float dy = float(y) + 0.5 - V;
    precise float rem = 1.0 - dy * dy * iry2;
    if (rem < 0.0) continue;
    const uint row = base + uint(y) * uint(u_size.x);
    for (int x = x0; x <= x1; ++x) {
      precise float dx = float(x) + 0.5 - U;
      precise float e = dx * dx * irx2;
      if (e <= rem) write(row + uint(x), dk, c);
    }
  }
  if (inside) write(base + uint(V) * uint(u_size.x) + uint(U), dk, c);
}

void main() {
  const uint stride = gl_NumWorkGroups.x * gl_WorkGroupSize.x;
  for (uint item = gl_GlobalInvocationID.x; item < u_items; item += stride) {
    // The last segment whose first item is <= item.
    uint lo = 0u, hi = u_segments - 1u;
    while (lo < hi) {
      const uint mid = (lo + hi + 1u) >> 1;
      if (segment[mid].w <= item) lo = mid; else hi = mid - 1u;
    }
    const uvec4 seg = segment[lo];
    splat(seg.y + (item - seg.w), seg.x);
  }
}
