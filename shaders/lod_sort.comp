#version 450
// One pass of the level of detail's radix sort (src/gl/gpu_lod.cpp): the 4-bit digit at
// u_shift of every code, least significant first, stable. COUNT: each block's count of every
// digit into hist (digit-major: hist[digit * u_blocks + block]); the host's scan then makes
// them each block's first place for the digit (lod_scan.comp); SCATTER: every code and its
// point moved there, in order. A block is 256 invocations of 16 consecutive codes each, so a
// code's place is its block's for its digit, then the earlier invocations' codes of that
// digit, then the invocation's own earlier ones: input order within a digit.
layout(local_size_x = 256) in;

const uint kPer = 16u;
const uint kBlock = 256u * kPer;

layout(std430, binding = 0) readonly buffer KeyIn { uvec2 key_in[]; };
layout(std430, binding = 1) readonly buffer IndexIn { uint index_in[]; };
layout(std430, binding = 2) buffer Hist { uint hist[]; };
#ifdef SCATTER
layout(std430, binding = 3) writeonly buffer KeyOut { uvec2 key_out[]; };
layout(std430, binding = 4) writeonly buffer IndexOut { uint index_out[]; };
#endif

uniform uint u_count;   // codes
uniform uint u_blocks;  // blocks of kBlock codes
uniform int u_shift;    // the digit's lowest bit, a multiple of 4

shared uint s_count[16u * 256u];  // per digit, per invocation

uint digit(uvec2 k) { return u_shift < 32 ? (k.x >> u_shift) & 15u : (k.y >> (u_shift - 32)) & 15u; }

void main() {
  uint t = gl_LocalInvocationID.x, block = gl_WorkGroupID.x;
  uint first = block * kBlock + t * kPer;
  uint last = min(first + kPer, u_count);
  uint c[16];
  for (uint d = 0u; d < 16u; ++d) c[d] = 0u;
  for (uint i = first; i < last; ++i) ++c[digit(key_in[i])];
  for (uint d = 0u; d < 16u; ++d) s_count[d * 256u + t] = c[d];
  barrier();
#ifdef COUNT
  if (t < 16u) {
    uint sum = 0u;
    for (uint j = 0u; j < 256u; ++j) sum += s_count[t * 256u + j];
    hist[t * u_blocks + block] = sum;
  }
#else
  if (t < 16u) {
    uint at = hist[t * u_blocks + block];
    for (uint j = 0u; j < 256u; ++j) {
      uint v = s_count[t * 256u + j];
      s_count[t * 256u + j] = at;
      at += v;
    }
  }
  barrier();
  for (uint d = 0u; d < 16u; ++d) c[d] = s_count[d * 256u + t];
  for (uint i = first; i < last; ++i) {
    uvec2 k = key_in[i];
    uint at = c[digit(k)]++;
    key_out[at] = k;
    index_out[at] = index_in[i];
  }
#endif
}
