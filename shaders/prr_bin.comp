#version 450
// PRR's voxels (src/render/prr.cpp, PrrWorkspace::Impl::bin, on the GPU): each selected point
// binned into the voxels of its slab whose centres lie inside its splat's ellipse, and the one
// that contains it (a point smaller than a voxel: that one alone). The arithmetic is the CPU's,
// in double as it is, every expression `precise` so that no multiply-add is fused the CPU does
// not fuse: the same voxels, bit for bit. One invocation per point of the segments (the
// selection's ranges, as splat.comp finds them). Each voxel's accumulators live at its cell
// (k nv + j) nu + i; the first point to reach a cell appends it to the frame's list.
//
// Variants (#defines from src/gl/gl_prr.cpp):
//   DEPTH_PASS  nearest colour, first pass: a cell's count (and list), atomicMin of depth_key(q);
//   COLOR_PASS  its second: where the cell's depth is this point's, atomicMin of its colour, so
//               the CPU's 64-bit min of depth_key(q) << 32 | colour comes out of two 32-bit ones;
//   AVERAGE     the mean colour: a cell's count (and list) and its channel sums, 32-bit, as the
//               CPU's sums wrap.
//   COUNTED     (with any of them) the segments and items from a buffer (binding 15) that the
//               backend's choice on the GPU wrote (lod_select.comp PACK), the dispatch indirect.
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer U0 { float u0[]; };
layout(std430, binding = 1) readonly buffer V0 { float v0[]; };
layout(std430, binding = 4) readonly buffer Rx { float rx[]; };
layout(std430, binding = 5) readonly buffer Ry { float ry[]; };
layout(std430, binding = 6) readonly buffer Q { float q[]; };
layout(std430, binding = 7) readonly buffer Col { uint color[]; };
// segment k: (unused, first point, points, first item)
layout(std430, binding = 8) readonly buffer Segments { uvec4 segment[]; };
layout(std430, binding = 9) buffer Counts { uint counts[]; };  // [0] points binned, [1] cells listed
layout(std430, binding = 10) buffer AccN { uint acc_n[]; };    // per cell: points binned into it
layout(std430, binding = 11) buffer Acc1 { uint acc1[]; };     // DEPTH/COLOR_PASS: nearest depth_key; AVERAGE: red sum
layout(std430, binding = 12) buffer Acc2 { uint acc2[]; };     // its colour (0xffffffff: none yet); AVERAGE: green sum
layout(std430, binding = 13) buffer Acc3 { uint acc3[]; };     // AVERAGE: blue sum
layout(std430, binding = 14) buffer List { uint list[]; };     // the occupied cells, in no order

#ifdef COUNTED  // the segments and items from the backend's choice on the GPU (lod_select.comp PACK), the dispatch indirect
layout(std430, binding = 15) readonly buffer BinCounts { uint bin_counts[]; };
#define u_segments bin_counts[0]
#define u_items bin_counts[1]
#else
uniform uint u_segments;
uniform uint u_items;
#endif
uniform double u_inv_s;   // S / R: the grid's pixels per point pixel
uniform double u_inv_h;   // 1 / h
uniform double u_inv_dq;  // 1 / dq
uniform double u_u_origin, u_v_origin, u_q_origin;
uniform int u_nu, u_nv, u_nk;

// q as an unsigned key that sorts like the float (splat.h depth_key).
uint depth_key(float v) {
  uint u = floatBitsToUint(v);
  return (u & 0x80000000u) != 0u ? ~u : (u | 0x80000000u);
}
bool finite(float v) { return (floatBitsToUint(v) & 0x7fffffffu) < 0x7f800000u; }

void add(uint cell, uint dk, uint c) {
#if defined(COLOR_PASS)
  if (acc1[cell] == dk) atomicMin(acc2[cell], c & 0xffffffu);
#else
  if (atomicAdd(acc_n[cell], 1u) == 0u) list[atomicAdd(counts[1], 1u)] = cell;
#if defined(AVERAGE)
  atomicAdd(acc1[cell], c & 0xffu);
  atomicAdd(acc2[cell], (c >> 8) & 0xffu);
  atomicAdd(acc3[cell], (c >> 16) & 0xffu);
#else
  atomicMin(acc1[cell], dk);
#endif
#endif
}

void bin(uint t) {
  // The prepared points are finite or culled (NaN, a level of detail's kept in place): a culled
  // one fails the CPU's tests below, and is tested on the bits here, which no compiler assumes away.
  if (!(finite(u0[t]) && finite(v0[t]) && finite(q[t]) && finite(rx[t]) && finite(ry[t]))) return;
  // The point in voxel units of its slab; its splat's semi-axes likewise.
  precise double gu = (double(u0[t]) * u_inv_s - u_u_origin) * u_inv_h;
  precise double gv = (double(v0[t]) * u_inv_s - u_v_origin) * u_inv_h;
  precise double fk = floor((double(q[t]) - u_q_origin) * u_inv_dq);
  precise double ru = double(rx[t]) * u_inv_s * u_inv_h;
  precise double rv = double(ry[t]) * u_inv_s * u_inv_h;
  const double nu = double(u_nu), nv = double(u_nv);
  precise double right = gu + ru, bottom = gv + rv, left = gu - ru, top = gv - rv;
  if (!(fk >= 0.0lf && fk < double(u_nk) && right >= 0.0lf && bottom >= 0.0lf && left < nu && top < nv)) return;
  const uint c = color[t];
  const uint dk = depth_key(q[t]);
  const uint slab = uint(fk) * uint(u_nv);
  const bool inside = gu >= 0.0lf && gv >= 0.0lf && gu < nu && gv < nv;
  const int ci = int(gu), cj = int(gv);  // (the containing voxel, when inside)
#if !defined(COLOR_PASS)
  atomicAdd(counts[0], 1u);
#endif
  if (ru < 0.5lf && rv < 0.5lf) {  // no voxel centre but the containing one's within reach
    if (inside) add((slab + uint(cj)) * uint(u_nu) + uint(ci), dk, c);
    return;
  }
  precise double ei0 = gu - ru - 0.5lf, ei1 = gu + ru - 0.5lf, ej0 = gv - rv - 0.5lf, ej1 = gv + rv - 0.5lf;
  const int i0 = int(max(0.0lf, ceil(ei0))), i1 = int(min(nu - 1.0lf, floor(ei1)));
  const int j0 = int(max(0.0lf, ceil(ej0))), j1 = int(min(nv - 1.0lf, floor(ej1)));
  precise double iru2 = 1.0lf / (ru * ru), irv2 = 1.0lf / (rv * rv);
  bool own = false;
  for (int j = j0; j <= j1; ++j) {
    precise double dv = double(j) + 0.5lf - gv;
    precise double rem = 1.0lf - dv * dv * irv2;
    if (rem < 0.0lf) continue;
    for (int i = i0; i <= i1; ++i) {
      precise double du = double(i) + 0.5lf - gu;
      precise double e = du * du * iru2;
      if (e > rem) continue;
      add((slab + uint(j)) * uint(u_nu) + uint(i), dk, c);
      own = own || (i == ci && j == cj);
    }
  }
  if (inside && !own) add((slab + uint(cj)) * uint(u_nu) + uint(ci), dk, c);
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
    bin(seg.y + (item - seg.w));
  }
}
