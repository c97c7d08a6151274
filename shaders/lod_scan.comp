#version 450
// An exclusive prefix sum of u_count words on the GPU (src/gl/gpu_lod.cpp), in three
// dispatches over blocks of 1024: REDUCE, each block's sum into sums; TOP (one workgroup),
// those sums scanned in place, their total into meta[u_total_at]; SPREAD, each word's sum of
// the words before it into out; or, with STARTS (the words are flags, 1 where a run begins),
// each run's first word at out[its number], and u_count after the last run. COUNTED: the
// count is meta[u_count_at], which an earlier dispatch wrote (the cells of a depth: nothing
// read back), and the blocks follow from it; REDUCE and SPREAD are then dispatched
// indirectly by the blocks PLAN wrote. WHOLE: the same scan in one dispatch of one workgroup,
// each invocation over its contiguous run of the words, the total into meta[u_total_at]: for
// the radix sort's histograms (16 words a block of 4096 codes: at most 65,536, gpu_lod.cpp
// kWholeScan).
//
// PLAN (with TOP COUNTED: by the invocation that wrote the total, after it; src/gl/gpu_lod.cpp's
// plan layout in meta): for the count the scan wrote (u_total_at, a depth's cells), the
// indirect dispatch sizes over it (workgroups of 256 items, blocks of kBlock words) and
// whether its level is kept (levels_by_chunks' rule, as gpu_lod.cpp's host loop had it: the
// chunk depth, the first, and those that merge a tenth of the points of the finer one kept),
// where its points go and its chunk tables, or that the output (u_capacity points) is too
// small: the host reads the plan once, at the end.
layout(local_size_x = 256) in;

const uint kPer = 4u;
const uint kBlock = 256u * kPer;

layout(std430, binding = 0) readonly buffer In { uint words[]; };
layout(std430, binding = 1) buffer Sums { uint sums[]; };
layout(std430, binding = 2) buffer Out { uint out_[]; };
layout(std430, binding = 3) buffer Meta { uint meta[]; };

uniform uint u_total_at;  // TOP: where in meta the total goes
#if defined(COUNTED) || defined(PLAN)
uniform uint u_count_at;  // where in meta the count is
#endif
#if defined(COUNTED)
#define u_count meta[u_count_at]
#define u_blocks ((meta[u_count_at] + kBlock - 1u) / kBlock)
#else
uniform uint u_count;     // words
uniform uint u_blocks;    // blocks of kBlock words
#endif

#if defined(PLAN)
// The plan's words (gpu_lod.cpp kPlan*): counts, then per count its two dispatch sizes
// (x, y, z each), its level's kept flag, first point and first table word, then the state.
const uint kArgs = 32u, kKeep = 224u, kFirst = 256u, kTable = 288u;
const uint kKept = 320u, kTotal = 321u, kLastKept = 322u, kGrown = 323u;
const uint kChunks = 4096u;
uniform uint u_last;      // 1: the chunk depth's
uniform uint u_capacity;  // the output's points
#endif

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

#if defined(PLAN)
// PLAN's step for count c, a depth's cells.
void plan_step(uint c) {
  uint cells = meta[c];
  meta[kArgs + 6u * c] = (cells + 255u) / 256u;
  meta[kArgs + 6u * c + 1u] = 1u;
  meta[kArgs + 6u * c + 2u] = 1u;
  meta[kArgs + 6u * c + 3u] = (cells + kBlock - 1u) / kBlock;
  meta[kArgs + 6u * c + 4u] = 1u;
  meta[kArgs + 6u * c + 5u] = 1u;
  bool keep = u_last != 0u || meta[kKept] == 0u || double(cells) < 0.9lf * double(meta[kLastKept]);
  if (meta[kGrown] != 0u) keep = false;  // (the build is made again)
  if (keep && meta[kTotal] + cells > u_capacity) {
    meta[kGrown] = 1u;
    keep = false;
  }
  meta[kKeep + c] = keep ? 1u : 0u;
  meta[kFirst + c] = meta[kTotal];
  meta[kTable + c] = meta[kKept] * kChunks;
  if (keep) {
    meta[kKept] += 1u;
    meta[kTotal] += cells;
    meta[kLastKept] = cells;
  }
}
#endif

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
  if (t == 255u) {
    meta[u_total_at] = at;
#if defined(PLAN)
    plan_step(u_total_at);  // (this invocation's own write: nothing to wait for)
#endif
  }
#elif defined(WHOLE)
  uint per = (u_count + 255u) / 256u;
  uint first = t * per, last = min(first + per, u_count);
  uint sum = 0u;
  for (uint i = first; i < last; ++i) sum += words[i];
  s_sum[t] = sum;
  barrier();
  if (t == 0u) scan_shared();
  barrier();
  uint at = s_sum[t];
  for (uint i = first; i < last; ++i) {
    out_[i] = at;
    at += words[i];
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
