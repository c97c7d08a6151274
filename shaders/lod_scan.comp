#version 450
// An exclusive prefix sum of u_count words on the GPU (src/gl/gpu_lod.cpp), in three
// dispatches over blocks of 1024: REDUCE, each block's sum into sums; TOP (one workgroup),
// those sums scanned in place, their total into meta[u_total_at]; SPREAD, each word's sum of
// the words before it into out; or, with STARTS (the words are flags, 1 where a run begins),
// each run's first word at out[its number], and u_count after the last run.
layout(local_size_x = 256) in;

const uint kPer = 4u;
const uint kBlock = 256u * kPer;

layout(std430, binding = 0) readonly buffer In { uint words[]; };
layout(std430, binding = 1) buffer Sums { uint sums[]; };
layout(std430, binding = 2) buffer Out { uint out_[]; };
layout(std430, binding = 3) buffer Meta { uint meta[]; };

uniform uint u_count;     // words
uniform uint u_blocks;    // blocks of kBlock words
uniform uint u_total_at;  // TOP: where in meta the total goes

shared uint s_sum[256];

// The exclusive scan of s_sum (one value an invocation) in place, by its first invocation
// (256 additions: less than the barriers a parallel scan would wait at).
void scan_shared() {
  uint at = 0u;
  for (uint j = 0u; j < 256u; ++j) {
    uint v = s_sum[j];
    s_sum[j] = at;
    at += v;
  }
}

void main() {
  uint t = gl_LocalInvocationID.x;
#if defined(TOP)
  uint per = (u_blocks + 255u) / 256u;
  uint first = t * per, last = min(first + per, u_blocks);
  uint sum = 0u;
  for (uint i = first; i < last; ++i) sum += sums[i];
  s_sum[t] = sum;
  barrier();
  if (t == 0u) scan_shared();
  barrier();
  uint at = s_sum[t];
  for (uint i = first; i < last; ++i) {
    uint v = sums[i];
    sums[i] = at;
    at += v;
  }
  if (t == 255u) meta[u_total_at] = at;
#else
  uint block = gl_WorkGroupID.x;
  uint first = block * kBlock + t * kPer, last = min(first + kPer, u_count);
  uint sum = 0u;
  for (uint i = first; i < last; ++i) sum += words[i];
  s_sum[t] = sum;
#if defined(REDUCE)
  barrier();
  if (t == 0u) {
    uint total = 0u;
    for (uint j = 0u; j < 256u; ++j) total += s_sum[j];
    sums[block] = total;
  }
#else  // SPREAD
  barrier();
  if (t == 0u) scan_shared();
  barrier();
  uint at = sums[block] + s_sum[t];
  for (uint i = first; i < last; ++i) {
    uint v = words[i];
#if defined(STARTS)
    if (v != 0u) out_[at] = i;
    if (i + 1u == u_count) out_[at + v] = u_count;
#else
    out_[i] = at;
#endif
    at += v;
  }
#endif
#endif
}
