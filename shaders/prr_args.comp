#version 450
// PRR's dispatches sized on the GPU (gl_prr.cpp), once a frame after the bin: from the voxels it
// listed (counts[1]), the workgroups of 64 voxels (at most 65,535, the listing's, retrace's and
// clear's grid-stride loops doing the rest) for glDispatchComputeIndirect, and the frame's
// counts kept for a read on demand (the bin's are emptied by the clear). One invocation.
layout(local_size_x = 1) in;

layout(std430, binding = 0) readonly buffer Counts { uint counts[]; };  // [0] points binned, [1] voxels occupied
// [0] points binned, [1] voxels occupied (as counts: GlPrr::stats), then x y z for the listing
// and clear (from word 4), the retrace of a full batch (word 7: y u_slots) and of the last one
// (word 10: y u_last).
layout(std430, binding = 1) writeonly buffer Args { uint args[]; };

uniform uint u_slots, u_last;

void main() {
  const uint voxels = counts[1], x = min((voxels + 63u) / 64u, 65535u);
  args[0] = counts[0];
  args[1] = voxels;
  args[2] = 0u;
  args[3] = 0u;
  args[4] = x;
  args[5] = 1u;
  args[6] = 1u;
  args[7] = x;
  args[8] = u_slots;
  args[9] = 1u;
  args[10] = x;
  args[11] = u_last;
  args[12] = 1u;
}
