#version 450
// PRR's retrace (src/render/prr.cpp render_prr_views, on the GPU): every occupied voxel writes
// its key into the subsamples it lights in each view of the batch, by the display's table (the
// CPU's, uploaded when it is built): in view (a, b), the lens columns columns[(k nu + i) nx + a]
// of the lens rows rows[b (nk nv) + k nv + j]. A key is the voxel's slab in the alpha byte and
// its colour below, so the unsigned atomicMin is the CPU's depth test (the nearest slab, then
// the smaller colour), whatever the order. One invocation per (listed voxel, view of the batch).
// AVERAGE: the voxel's colour is its points' rounded mean (else the nearest point's colour).
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Counts { uint counts[]; };  // [1] cells listed
layout(std430, binding = 1) readonly buffer List { uint list[]; };
layout(std430, binding = 2) readonly buffer AccN { uint acc_n[]; };
layout(std430, binding = 3) readonly buffer Acc1 { uint acc1[]; };
layout(std430, binding = 4) readonly buffer Acc2 { uint acc2[]; };
layout(std430, binding = 5) readonly buffer Acc3 { uint acc3[]; };
layout(std430, binding = 6) readonly buffer Columns { uint columns[]; };  // PrrSpan: lo | hi << 16
layout(std430, binding = 7) readonly buffer Rows { uint rows[]; };
layout(std430, binding = 13) readonly buffer Ids { ivec2 view_id[]; };  // per slot: (a, b)
layout(std430, binding = 10) buffer Keys { uint key[]; };  // per slot: the view's fw x fh subsamples

uniform int u_nu, u_nv;
uniform int u_nx;        // views across (the table's view columns)
uniform uint u_nrow;     // nk nv
uniform ivec2 u_fine;    // fw, fh: a view's subsamples

uint voxel_key(uint cell, uint k) {
#ifdef AVERAGE
  const uint n = acc_n[cell], half_n = n / 2u;
  const uint rgb = ((acc1[cell] + half_n) / n) | (((acc2[cell] + half_n) / n) << 8) | (((acc3[cell] + half_n) / n) << 16);
#else
  const uint rgb = acc2[cell] & 0xffffffu;
#endif
  return (k << 24) | rgb;
}

void main() {
  const uint count = counts[1], slot = gl_GlobalInvocationID.y;
  const uint stride = gl_NumWorkGroups.x * gl_WorkGroupSize.x;
  const ivec2 v = view_id[slot];
  const uint nu = uint(u_nu), nv = uint(u_nv);
  const uint base = slot * uint(u_fine.x) * uint(u_fine.y);
  for (uint t = gl_GlobalInvocationID.x; t < count; t += stride) {
    const uint cell = list[t];
    const uint i = cell % nu, j = (cell / nu) % nv, k = cell / (nu * nv);
    const uint cs = columns[(k * nu + i) * uint(u_nx) + uint(v.x)];
    const uint l0 = cs & 0xffffu, l1 = cs >> 16;
    if (l0 == l1) continue;
    const uint rs = rows[uint(v.y) * u_nrow + k * nv + j];
    const uint m0 = rs & 0xffffu, m1 = rs >> 16;
    const uint key_ = voxel_key(cell, k);
    for (uint m = m0; m < m1; ++m)
      for (uint l = l0; l < l1; ++l) atomicMin(key[base + m * uint(u_fine.x) + l], key_);
  }
}
