#version 450
// PRR's accumulators back to empty after a frame (gl_prr.cpp), only the cells the frame's list
// holds (the CPU's bin likewise clears only the slots it wrote): count 0, the others u_init
// (nearest: no depth, no colour yet; AVERAGE: zero sums). One invocation per listed cell.
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Counts { uint counts[]; };
layout(std430, binding = 1) readonly buffer List { uint list[]; };
layout(std430, binding = 2) writeonly buffer AccN { uint acc_n[]; };
layout(std430, binding = 3) writeonly buffer Acc1 { uint acc1[]; };
layout(std430, binding = 4) writeonly buffer Acc2 { uint acc2[]; };
layout(std430, binding = 5) writeonly buffer Acc3 { uint acc3[]; };

uniform uint u_init;
uniform int u_average;  // the blue sums exist (AVERAGE)

void main() {
  const uint count = counts[1], stride = gl_NumWorkGroups.x * gl_WorkGroupSize.x;
  for (uint t = gl_GlobalInvocationID.x; t < count; t += stride) {
    const uint cell = list[t];
    acc_n[cell] = 0u;
    acc1[cell] = u_init;
    acc2[cell] = u_init;
    if (u_average != 0) acc3[cell] = u_init;
  }
}
