#version 450
// PRR's occupied voxels as the retrace reads them (gl_prr.cpp), once a frame: for each listed
// cell (k nv + j) nu + i, its table column k nu + i, its table row k nv + j and its key, the
// slab in the alpha byte and the colour below (prr.cpp's), so that no retrace invocation
// divides. One invocation per listed cell. AVERAGE: the colour is its points' rounded mean
// (the CPU's integer arithmetic); else the nearest point's (the colour pass's min).
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Counts { uint counts[]; };  // [1] cells listed
layout(std430, binding = 1) readonly buffer List { uint list[]; };
layout(std430, binding = 2) readonly buffer AccN { uint acc_n[]; };
layout(std430, binding = 3) readonly buffer Acc1 { uint acc1[]; };
layout(std430, binding = 4) readonly buffer Acc2 { uint acc2[]; };
layout(std430, binding = 5) readonly buffer Acc3 { uint acc3[]; };
layout(std430, binding = 6) writeonly buffer Voxels { uvec4 voxel[]; };  // (column, row, key, 0)

uniform int u_nu, u_nv;

void main() {
  const uint count = counts[1], stride = gl_NumWorkGroups.x * gl_WorkGroupSize.x;
  const uint nu = uint(u_nu), nv = uint(u_nv);
  for (uint t = gl_GlobalInvocationID.x; t < count; t += stride) {
    const uint cell = list[t];
    const uint i = cell % nu, j = (cell / nu) % nv, k = cell / (nu * nv);
#ifdef AVERAGE
    const uint n = acc_n[cell], half_n = n / 2u;
    const uint rgb = ((acc1[cell] + half_n) / n) | (((acc2[cell] + half_n) / n) << 8) | (((acc3[cell] + half_n) / n) << 16);
#else
    const uint rgb = acc2[cell] & 0xffffffu;
#endif
    voxel[t] = uvec4(k * nu + i, k * nv + j, (k << 24) | rgb, 0u);
  }
}
