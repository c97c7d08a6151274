#version 450
// The level of detail's cells on the GPU (src/gl/gpu_lod.cpp), the CPU builder's arithmetic
// (lod_internal.h, lod_sort.cpp, lod_cells.cpp) in the same order, so that the levels are the
// CPU's bit for bit where the driver's double arithmetic is IEEE's (every expression
// `precise`: no multiply-add fused that the CPU does not fuse). One invocation per item:
//   POINT_HEADS  flag[i]: point i (Morton order) begins a finest cell;
//   FINEST       cell c from its run of points [start[c], start[c + 1]): its front (largest
//                z), its points, the sums of those within the front slab (in input order:
//                the sort is stable), and its points' bounds into its chunk's;
//   MERGE        parent p from its children [start[p], start[p + 1]): those whose front lies
//                within the parent's front slab summed (merge_children);
//   LEVEL        cell i's level point (level_point) at u_first + i, its radius into its
//                chunk's largest, and where it begins its chunk, its index there (where
//                the plan keeps the level); with HEADS (each depth but the chunk
//                depth) also flag[i]: cell i begins a parent (a cell one depth coarser).
layout(local_size_x = 256) in;

// lod_internal.h CellSum, 64 bytes.
struct Cell {
  uvec2 code;  // low, high word
  float front;
  uint all;
  double x, y, z, radius;
  uint r, g, b, n;
};

#if defined(POINT_HEADS)
uniform uint u_count;  // items
#else
// The items, and LEVEL's place, from the plan on the GPU (lod_scan.comp PLAN: the counts come
// from the scans, nothing is read back before the end); the dispatch is indirect, sized by it.
layout(std430, binding = 11) readonly buffer Plan { uint plan[]; };
uniform uint u_count_at;
#define u_count plan[u_count_at]
#endif

#if !defined(POINT_HEADS)
// The grid's values, made on the GPU (lod_keys.comp GRID, whose block this is), per depth.
layout(std430, binding = 12) readonly buffer GridValues {
  uint g_depth;
  uint g_pad;
  double g_min[3];
  double g_side;
  double g_finest;
  double g_inv_cell;
  double g_least[22];  // per depth d: kLodRadiusPerCell * (side / 2^d)
  float g_slab[22];    // per depth d: front_slab(g, d)
};
uniform int u_depth;  // the depth of the cells written (FINEST, MERGE) or read (LEVEL), the host's
#endif

uvec2 shr(uvec2 c, int s) {
  if (s == 0) return c;
  if (s >= 32) return uvec2(c.y >> (s - 32), 0u);
  return uvec2((c.x >> s) | (c.y << (32 - s)), c.y >> s);
}

#if defined(POINT_HEADS)
layout(std430, binding = 0) readonly buffer Key { uvec2 key[]; };
layout(std430, binding = 1) writeonly buffer Flag { uint flag[]; };
void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= u_count) return;
  flag[i] = i == 0u || key[i] != key[i - 1u] ? 1u : 0u;
}

#elif defined(FINEST)
layout(std430, binding = 0) readonly buffer X { float px[]; };
layout(std430, binding = 1) readonly buffer Y { float py[]; };
layout(std430, binding = 2) readonly buffer Z { float pz[]; };
layout(std430, binding = 3) readonly buffer Radius { float pr[]; };
layout(std430, binding = 4) readonly buffer Color { uint pc[]; };
layout(std430, binding = 5) readonly buffer Key { uvec2 key[]; };
layout(std430, binding = 6) readonly buffer Index { uint index[]; };
layout(std430, binding = 7) readonly buffer Start { uint start[]; };
layout(std430, binding = 8) writeonly buffer Cells { Cell cells[]; };
// Each chunk's bounds, x y z per chunk, as order-preserving words (ordered()).
layout(std430, binding = 9) buffer BoundsMin { uint bmin[]; };
layout(std430, binding = 10) buffer BoundsMax { uint bmax[]; };

uniform int u_chunk_shift;  // 3 (B - kChunkDepth): a code's chunk is the code shifted by it

uint ordered(float v) {
  uint b = floatBitsToUint(v);
  return (b & 0x80000000u) != 0u ? ~b : b | 0x80000000u;
}

void main() {
  uint c = gl_GlobalInvocationID.x;
  if (c >= u_count) return;
  uint s = start[c], e = start[c + 1u];
  float front = uintBitsToFloat(0xff800000u);  // -infinity
  vec3 lo = vec3(px[index[s]], py[index[s]], pz[index[s]]), hi = lo;
  for (uint i = s; i < e; ++i) {
    uint j = index[i];
    vec3 v = vec3(px[j], py[j], pz[j]);
    lo = min(lo, v);
    hi = max(hi, v);
    front = max(front, v.z);
  }
  precise float limit = front - g_slab[u_depth];  // (float(kLodFrontSlab * cell): the same value)
  Cell o;
  o.code = key[s];
  o.front = front;
  o.all = e - s;
  o.x = 0.0lf; o.y = 0.0lf; o.z = 0.0lf; o.radius = 0.0lf;
  o.r = 0u; o.g = 0u; o.b = 0u; o.n = 0u;
  for (uint i = s; i < e; ++i) {
    uint j = index[i];
    if (pz[j] < limit) continue;
    precise double x = o.x + double(px[j]), y = o.y + double(py[j]), z = o.z + double(pz[j]);
    precise double r = o.radius + double(pr[j]);
    o.x = x; o.y = y; o.z = z; o.radius = r;
    uint col = pc[j];
    o.r += col & 255u;
    o.g += (col >> 8) & 255u;
    o.b += (col >> 16) & 255u;
    ++o.n;
  }
  cells[c] = o;
  uint chunk = shr(o.code, u_chunk_shift).x;
  for (uint k = 0u; k < 3u; ++k) {
    atomicMin(bmin[3u * chunk + k], ordered(lo[k]));
    atomicMax(bmax[3u * chunk + k], ordered(hi[k]));
  }
}

#elif defined(MERGE)
layout(std430, binding = 0) readonly buffer Children { Cell cells[]; };
layout(std430, binding = 1) readonly buffer Start { uint start[]; };
layout(std430, binding = 2) writeonly buffer Parents { Cell parents[]; };


void main() {
  uint p = gl_GlobalInvocationID.x;
  if (p >= u_count) return;
  uint s = start[p], e = start[p + 1u];
  Cell o;
  o.code = shr(cells[s].code, 3);
  o.front = uintBitsToFloat(0xff800000u);
  o.all = 0u;
  for (uint k = s; k < e; ++k) {
    o.front = max(o.front, cells[k].front);
    o.all += cells[k].all;
  }
  precise float limit = o.front - g_slab[u_depth];  // (the parents' front slab)
  o.x = 0.0lf; o.y = 0.0lf; o.z = 0.0lf; o.radius = 0.0lf;
  o.r = 0u; o.g = 0u; o.b = 0u; o.n = 0u;
  for (uint k = s; k < e; ++k) {
    Cell c = cells[k];
    if (!(c.front >= limit)) continue;
    precise double x = o.x + c.x, y = o.y + c.y, z = o.z + c.z, r = o.radius + c.radius;
    o.x = x; o.y = y; o.z = z; o.radius = r;
    o.r += c.r;
    o.g += c.g;
    o.b += c.b;
    o.n += c.n;
  }
  parents[p] = o;
}

#elif defined(LEVEL)
layout(std430, binding = 0) readonly buffer Cells { Cell cells[]; };
layout(std430, binding = 1) writeonly buffer OX { float ox[]; };
layout(std430, binding = 2) writeonly buffer OY { float oy[]; };
layout(std430, binding = 3) writeonly buffer OZ { float oz[]; };
layout(std430, binding = 4) writeonly buffer ORadius { float orad[]; };
layout(std430, binding = 5) writeonly buffer OColor { uint ocol[]; };
// This depth's, per chunk (4096 words from u_table): its first cell, its largest radius
// (the float's bits: radii are positive, so their order is the words').
layout(std430, binding = 6) buffer ChunkFirst { uint chunk_first[]; };
layout(std430, binding = 7) buffer ChunkRadius { uint chunk_radius[]; };
#if defined(HEADS)
layout(std430, binding = 8) writeonly buffer Flag { uint flag[]; };
#endif

// The level's first point in the output, the depth's tables' first word (the plan's kFirst,
// kTable), and whether it is kept (kKeep).
#define u_first plan[256u + u_count_at]
#define u_table plan[288u + u_count_at]
#define u_keep plan[224u + u_count_at]
uniform int u_chunk_shift;  // 3 (depth - kChunkDepth)

uint channel(uint sum, double inv) {
  precise double v = double(sum) * inv + 0.5lf;
  return uint(v);
}

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= u_count) return;
#if defined(HEADS)
  flag[i] = i == 0u || shr(cells[i].code, 3) != shr(cells[i - 1u].code, 3) ? 1u : 0u;
#endif
  if (u_keep == 0u) return;
  Cell c = cells[i];
  precise double inv = 1.0lf / double(c.n);
  precise double x = c.x * inv, y = c.y * inv, z = c.z * inv, r = c.radius * inv;
  float radius = float(max(g_least[u_depth], r));  // (kLodRadiusPerCell * the cell edge, as the CPU computes it)
  uint o = u_first + i;
  ox[o] = float(x);
  oy[o] = float(y);
  oz[o] = float(z);
  orad[o] = radius;
  ocol[o] = channel(c.r, inv) | channel(c.g, inv) << 8 | channel(c.b, inv) << 16 | 0xff000000u;
  uint chunk = shr(c.code, u_chunk_shift).x;
  if (i == 0u || shr(cells[i - 1u].code, u_chunk_shift).x != chunk) chunk_first[u_table + chunk] = i;
  atomicMax(chunk_radius[u_table + chunk], floatBitsToUint(radius));
}
#endif
