#version 450
// MDIBR's references from their splat (splat.comp into a batch of corner views; mdibr.cpp
// splat_reference): each subsample's depth, or the background plane q_bg where no point
// landed, and its colour (the background there). Row-major, W x H each.
// KEY64: the 64-bit keys; else the 32-bit path's depth (empty: u_empty) and colour.
layout(local_size_x = 64) in;

#ifdef KEY64
layout(std430, binding = 10) readonly buffer Keys { uint64_t key[]; };
#else
layout(std430, binding = 10) readonly buffer Depth { uint depth_in[]; };
layout(std430, binding = 11) readonly buffer Color { uint color_in[]; };
#endif
layout(std430, binding = 0) writeonly buffer RefQ { float ref_q[]; };
layout(std430, binding = 1) writeonly buffer RefC { uint ref_c[]; };

uniform uint u_count;  // subsamples over the batch
uniform uint u_empty;  // depth_key(+inf)
uniform uint u_background;
// The plan's point-dependent values (warp_plan.comp, or the host's plan where it made them):
// the background plane behind the points' depth range.
layout(std430, binding = 15) readonly buffer Plan { float plan_q_min, plan_q_max, q_bg; };

// splat.h key_depth: the float back from its order-preserving key.
float key_depth(uint k) { return uintBitsToFloat((k & 0x80000000u) != 0u ? (k & 0x7fffffffu) : ~k); }

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i >= u_count) return;
#ifdef KEY64
  const uint dk = uint(key[i] >> 32), c = uint(key[i] & 0xffffffffUL);
#else
  const uint dk = depth_in[i], c = dk == u_empty ? u_background : color_in[i];
#endif
  const float q = key_depth(dk);
  ref_q[i] = q < uintBitsToFloat(0x7f800000u) ? q : q_bg;
  ref_c[i] = c;
}
