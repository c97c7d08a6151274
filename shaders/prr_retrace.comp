#version 450
// PRR's retrace (src/render/prr.cpp render_prr_views, on the GPU): every occupied voxel writes
// its key into the subsamples it lights in each view of the batch, by the display's table (the
// CPU's, uploaded when it is built): in view (a, b), the lens columns columns[column nx + a] of
// the lens rows rows[b (nk nv) + row] (prr_voxels.comp's column and row). A key is the voxel's
// slab in the alpha byte and its colour below, so the unsigned atomicMin is the CPU's depth
// test (the nearest slab, then the smaller colour), whatever the order. One invocation per
// (occupied voxel, view of the batch).
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Counts { uint counts[]; };  // [1] voxels occupied
layout(std430, binding = 6) readonly buffer Voxels { uvec4 voxel[]; };  // (column, row, key, 0)
layout(std430, binding = 7) readonly buffer Columns { uint columns[]; };  // PrrSpan: lo | hi << 16
layout(std430, binding = 8) readonly buffer Rows { uint rows[]; };
layout(std430, binding = 13) readonly buffer Ids { ivec2 view_id[]; };  // per slot: (a, b)
layout(std430, binding = 10) buffer Keys { uint key[]; };  // per slot: the view's fw x fh subsamples

uniform int u_nx;        // views across (the table's view columns)
uniform uint u_nrow;     // nk nv
uniform ivec2 u_fine;    // fw, fh: a view's subsamples

void main() {
  const uint count = counts[1], slot = gl_GlobalInvocationID.y;
  const uint stride = gl_NumWorkGroups.x * gl_WorkGroupSize.x;
  const ivec2 v = view_id[slot];
  const uint base = slot * uint(u_fine.x) * uint(u_fine.y), row_base = uint(v.y) * u_nrow;
  for (uint t = gl_GlobalInvocationID.x; t < count; t += stride) {
    const uvec4 vox = voxel[t];
    const uint cs = columns[vox.x * uint(u_nx) + uint(v.x)];
    const uint l0 = cs & 0xffffu, l1 = cs >> 16;
    if (l0 == l1) continue;
    const uint rs = rows[row_base + vox.y];
    const uint m0 = rs & 0xffffu, m1 = rs >> 16;
    for (uint m = m0; m < m1; ++m)
      for (uint l = l0; l < l1; ++l) atomicMin(key[base + m * uint(u_fine.x) + l], vox.z);
  }
}
