#version 450
// The per-frame level of detail on the GPU (src/gl/gpu_lod.h), its first step: every point's
// Morton code of its finest cell in the CPU builder's grid (lod_internal.h cell_key and
// morton: (v - min) / cell in double, clamped to [0, 2^B - 1] and truncated; x bit above y
// above z at every depth), as two 32-bit words (low, high: llvmpipe has no 64-bit integers),
// and the identity order the sort starts from. One invocation per point. BOUNDS: before it,
// the points' bounds, each invocation's points a grid-stride apart, as order-preserving words
// (min x, y, z, max x, y, z). GRID: then, in one invocation, the grid from them (make_grid,
// lod_cells.cpp, in the same double arithmetic) and what the later shaders derive from it,
// into Grid: nothing read back, the host's depth speculated (gpu_lod.cpp).
layout(local_size_x = 256) in;

layout(std430, binding = 0) readonly buffer X { float px[]; };
layout(std430, binding = 1) readonly buffer Y { float py[]; };
layout(std430, binding = 2) readonly buffer Z { float pz[]; };

#if defined(GRID)
#define GRID_ACCESS writeonly
#else
#define GRID_ACCESS readonly
uniform uint u_count;     // points
#endif

// The grid (lod_internal.h Grid and its derived values; gpu_lod.cpp kGrid*: the first 12
// words, depth to finest, are copied into the plan the host reads). As lod_cells.comp's.
layout(std430, binding = 12) GRID_ACCESS buffer GridValues {
  uint g_depth;        // B: the finest cells are side / 2^B
  uint g_pad;
  double g_min[3];     // the cube's low corner
  double g_side;       // its edge
  double g_finest;     // the finest cell edge asked for (given, or the rule's): the cells are at most it
  double g_inv_cell;   // 1 / (side / 2^B), as the CPU's 1.0 / g.cell()
  double g_least[22];  // per depth d: kLodRadiusPerCell * (side / 2^d), a level point's least radius
  float g_slab[22];    // per depth d: front_slab(g, d)
};

#if defined(BOUNDS)
layout(std430, binding = 3) buffer Box { uint box[6]; };  // the host's: ~0 three times, 0 three times

shared uint s_box[6];

uint ordered(float v) {  // as lod_cells.comp's
  uint b = floatBitsToUint(v);
  return (b & 0x80000000u) != 0u ? ~b : b | 0x80000000u;
}

void main() {
  uint t = gl_LocalInvocationID.x;
  if (t < 6u) s_box[t] = t < 3u ? 0xffffffffu : 0u;
  uvec3 lo = uvec3(0xffffffffu), hi = uvec3(0u);
  for (uint i = gl_GlobalInvocationID.x; i < u_count; i += gl_NumWorkGroups.x * 256u) {
    uvec3 v = uvec3(ordered(px[i]), ordered(py[i]), ordered(pz[i]));
    lo = min(lo, v);
    hi = max(hi, v);
  }
  barrier();
  for (uint k = 0u; k < 3u; ++k) {
    atomicMin(s_box[k], lo[k]);
    atomicMax(s_box[3u + k], hi[k]);
  }
  barrier();
  if (t < 3u) atomicMin(box[t], s_box[t]);
  else if (t < 6u) atomicMax(box[t], s_box[t]);
}
#elif defined(GRID)
layout(std430, binding = 3) readonly buffer Box { uint box[6]; };  // BOUNDS'

// The finest cell: u_cell where positive, else (u_rule) the display's rule at the points'
// largest z (lod_view.h FinestCellRule::cell, its fields as the host computed them).
uniform double u_cell;
uniform int u_rule;
uniform double u_tolerance_px, u_view_px_per_m, u_distance_m, u_nearest_m;
uniform int u_infinite;
// The CPU's constants (lod.h, lod_internal.h), from the host so that they cannot drift.
uniform double u_margin, u_floor;       // kGridMargin, kGridFloor
uniform float u_radius_per_cell;        // kLodRadiusPerCell
uniform float u_front_slab;             // kLodFrontSlab
uniform int u_least_depth, u_most_depth;  // kChunkDepth, kMaxDepth (21: the tables' 22 depths)

float from_ordered(uint u) {  // ordered()'s inverse
  return uintBitsToFloat((u & 0x80000000u) != 0u ? u & 0x7fffffffu : ~u);
}

void main() {
  if (gl_GlobalInvocationID.x != 0u) return;
  float lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    lo[k] = from_ordered(box[k]);
    hi[k] = from_ordered(box[3 + k]);
  }
  // make_grid: the largest extent (Bounds::extent, in float), a margin, a floor.
  precise float ex = hi[0] - lo[0], ey = hi[1] - lo[1], ez = hi[2] - lo[2];
  double side = max(max(double(ex), double(ey)), double(ez));
  precise double margined = side * u_margin;
  side = max(margined, u_floor);
  double cell = u_cell;
  if (u_rule != 0) {
    double m = 1.0lf;
    if (u_infinite == 0) {
      double z = min(double(hi[2]), u_nearest_m);
      precise double q = u_distance_m / (u_distance_m - z);
      m = q;
    }
    precise double c = u_tolerance_px / (m * u_view_px_per_m);
    cell = double(float(c));
  }
  // lod_detail::grid_depth: ceil(log2(side / cell)) from frexp's exponent, exactly.
  precise double x = side / cell;
  int depth = u_most_depth;
  if (cell > 0.0lf && x <= double(1u << uint(u_most_depth))) {
    if (x <= double(1u << uint(u_least_depth))) {
      depth = u_least_depth;
    } else {
      int e;
      double mant = frexp(x, e);
      depth = mant == 0.5lf ? e - 1 : e;
    }
  }
  g_depth = uint(depth);
  g_pad = 0u;
  for (int k = 0; k < 3; ++k) g_min[k] = double(lo[k]);
  g_side = side;
  g_finest = cell;
  precise double finest = side / double(1u << uint(depth));
  precise double inv = 1.0lf / finest;
  g_inv_cell = inv;
  for (int d = 0; d < 22; ++d) {
    precise double edge = side / double(1u << uint(d));
    precise double least = double(u_radius_per_cell) * edge;
    precise double slab = double(u_front_slab) * side / double(1u << uint(d));
    g_least[d] = least;
    g_slab[d] = float(slab);
  }
}
#else
layout(std430, binding = 3) writeonly buffer Key { uvec2 key[]; };
layout(std430, binding = 4) writeonly buffer Index { uint index[]; };

uniform int u_depth;      // B, the host's (speculated: the grid's g_depth, else the build is redone)

uint cell_key(float v, double lo) {
  precise double k = (double(v) - lo) * g_inv_cell;
  double top = double((1u << u_depth) - 1u);
  return uint(min(max(k, 0.0lf), top));
}

void put(inout uvec2 c, uint bit, int at) {
  if (bit == 0u) return;
  if (at < 32) c.x |= 1u << at;
  else c.y |= 1u << (at - 32);
}

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= u_count) return;
  uint kx = cell_key(px[i], g_min[0]), ky = cell_key(py[i], g_min[1]), kz = cell_key(pz[i], g_min[2]);
  uvec2 c = uvec2(0u);
  for (int b = 0; b < u_depth; ++b) {
    put(c, (kx >> b) & 1u, 3 * b + 2);
    put(c, (ky >> b) & 1u, 3 * b + 1);
    put(c, (kz >> b) & 1u, 3 * b);
  }
  key[i] = c;
  index[i] = i;
}
#endif
