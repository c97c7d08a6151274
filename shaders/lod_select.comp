#version 450
// Each camera's level and chunks chosen on the GPU (src/gl/gl_backend.cpp, PARALLAX_GL_GPU_SELECT=1):
// LodViewPoints::choose and select_ranges (src/lod/lod_view.cpp) over the GPU builder's
// chunk tables (src/gl/gpu_lod.h), which stay on the GPU, and the splat's segments and
// counts written for an indirect dispatch (nothing read back: the points the cameras chose,
// summed, only when the frame's report is asked for). The arithmetic is the host's:
// box_reach (src/display/view_reach.cpp) in double, the culling (reaches_view) in float,
// every expression `precise` (the host, baseline x86-64, fuses no multiply-add), so the
// ranges are the host's wherever the driver's arithmetic is IEEE's (llvmpipe's).
//   TABLES  (one workgroup) the occupied chunks in order (the host shape's chunks), each
//           one's reach under the pose from its bounds, each kept level's chunk ranges and
//           radii in subpixels at the chunk's nearest (LodViewPoints' constructor);
//   SELECT  (a workgroup a camera) its level (the coarsest within the tolerance at the
//           nearest visible chunk, then coarser while over the budget), its points and its
//           ranges' count (runs of visible chunks), and its level marked chosen;
//   LEVELS  (one invocation) each level's prepare.comp dispatch size: its points' workgroups
//           where a camera chose it, else none; and every camera's points summed (the
//           frame's points splatted, as the host sums its selections: read back only when
//           the report is asked for);
//   PACK    (one invocation) a batch of cameras' first items and first segments (exclusive
//           sums in camera order), the batch's segments and items and the splat's dispatch
//           size (splat.comp COUNTED);
//   EMIT    (a workgroup a camera of the batch) its segments (view slot, first point,
//           points, first item), in chunk order.
#if defined(TABLES) || defined(SELECT) || defined(EMIT)
layout(local_size_x = 256) in;
#else
layout(local_size_x = 1) in;
#endif

// A chunk's reach (view_reach.h BoxReach, q left out), 48 bytes.
struct Reach {
  float u0_min, u0_max, du_min, du_max;
  float v0_min, v0_max, dv_min, dv_max;
  float m_max;
  uint behind;
  float pad0, pad1;
};
// A kept level: its first point in the backend's arrays, its points, its cell edge (a double's words).
struct Level {
  uint base, count, cell_lo, cell_hi;
};
// A camera's choice (SELECT), and where its items and segments start in its batch (PACK).
struct Choice {
  uint level, points, segments, first_item, first_segment, pad0, pad1, pad2;
};

layout(std430, binding = 3) readonly buffer Levels { Level levels[]; };
uniform uint u_levels;  // kept levels
uniform uint u_nocc;    // occupied chunks (the chunk depth's cells)

#if defined(TABLES)
// The builder's tables, over every chunk slot (u_slots): the bounds as order-preserving
// words (~0 min: no point), each kept level's first cell and largest radius (the float's bits).
layout(std430, binding = 0) readonly buffer BoundsMin { uint bmin[]; };
layout(std430, binding = 1) readonly buffer BoundsMax { uint bmax[]; };
layout(std430, binding = 2) readonly buffer ChunkFirst { uint chunk_first[]; };
layout(std430, binding = 4) readonly buffer ChunkRadius { uint chunk_radius[]; };
layout(std430, binding = 5) writeonly buffer Reaches { Reach reach[]; };
layout(std430, binding = 6) writeonly buffer Begin { uint begin[]; };        // [level][chunk + 1]
layout(std430, binding = 7) writeonly buffer RadiusPx { float radius_px[]; };  // [level][chunk]

uniform uint u_slots;         // chunk slots (4096)
uniform int u_posed;          // 0: the identity pose (not applied, as the host skips it)
uniform double u_r[9];        // PointPose::r, row-major
uniform double u_t[3];
uniform double u_splat_scale;
uniform double u_k[2];        // subpixels per metre (kx, ky)
uniform double u_c[2];        // the view's centre (cx, cy)
uniform double u_k_max;       // max(kx, ky)
uniform double u_distance;    // D
uniform double u_near;        // kNearPlaneM
uniform int u_parallel;       // an infinite viewing distance: m = 1

shared uint s_part[256];

float from_ordered(uint u) { return uintBitsToFloat((u & 0x80000000u) != 0u ? u & 0x7fffffffu : ~u); }

void main() {
  const uint t = gl_LocalInvocationIndex;
  const uint per = (u_slots + 255u) / 256u, k0 = min(t * per, u_slots), k1 = min(k0 + per, u_slots);
  uint n = 0u;
  for (uint k = k0; k < k1; ++k)
    if (bmin[3u * k] != 0xffffffffu) ++n;
  s_part[t] = n;
  barrier();
  if (t == 0u) {
    uint sum = 0u;
    for (uint i = 0u; i < 256u; ++i) {
      const uint v = s_part[i];
      s_part[i] = sum;
      sum += v;
    }
  }
  barrier();
  uint c = s_part[t];
  for (uint k = k0; k < k1; ++k) {
    if (bmin[3u * k] == 0xffffffffu) continue;
    const double lo[3] = double[3](double(from_ordered(bmin[3u * k])), double(from_ordered(bmin[3u * k + 1u])),
                                   double(from_ordered(bmin[3u * k + 2u])));
    const double hi[3] = double[3](double(from_ordered(bmax[3u * k])), double(from_ordered(bmax[3u * k + 1u])),
                                   double(from_ordered(bmax[3u * k + 2u])));
    Reach r;
    const float inf = uintBitsToFloat(0x7f800000u);
    r.u0_min = inf; r.v0_min = inf; r.du_min = inf; r.dv_min = inf;
    r.u0_max = -inf; r.v0_max = -inf; r.du_max = -inf; r.dv_max = -inf;
    r.m_max = 0.0;
    r.pad0 = 0.0; r.pad1 = 0.0;
    int in_front = 0;
    for (int corner = 0; corner < 8; ++corner) {
      precise double X = (corner & 1) != 0 ? hi[0] : lo[0];
      precise double Y = (corner & 2) != 0 ? hi[1] : lo[1];
      precise double Z = (corner & 4) != 0 ? hi[2] : lo[2];
      if (u_posed != 0) {  // PointPose::apply
        precise double mx = u_r[0] * X + u_r[1] * Y + u_r[2] * Z + u_t[0];
        precise double my = u_r[3] * X + u_r[4] * Y + u_r[5] * Z + u_t[1];
        precise double mz = u_r[6] * X + u_r[7] * Y + u_r[8] * Z + u_t[2];
        X = mx; Y = my; Z = mz;
      }
      precise double m = 1.0lf;
      if (u_parallel == 0) {
        precise double ahead = u_distance - Z;
        if (ahead > u_near) ++in_front;
        precise double nearest = u_distance - u_near;
        Z = min(Z, nearest);
        precise double ahead2 = u_distance - Z;
        m = u_distance / ahead2;
      }
      precise double q = -Z * m;
      precise float u0 = float(u_c[0] + X * m * u_k[0]);
      precise float v0 = float(u_c[1] - Y * m * u_k[1]);
      precise float du = float(q * u_k[0]);
      precise float dv = float(-q * u_k[1]);
      r.u0_min = min(r.u0_min, u0); r.u0_max = max(r.u0_max, u0);
      r.v0_min = min(r.v0_min, v0); r.v0_max = max(r.v0_max, v0);
      r.du_min = min(r.du_min, du); r.du_max = max(r.du_max, du);
      r.dv_min = min(r.dv_min, dv); r.dv_max = max(r.dv_max, dv);
      r.m_max = max(r.m_max, float(m));
    }
    r.behind = u_parallel == 0 && in_front == 0 ? 1u : 0u;
    reach[c] = r;
    for (uint l = 0u; l < u_levels; ++l) {
      begin[l * (u_nocc + 1u) + c] = chunk_first[l * u_slots + k];
      precise float rm = uintBitsToFloat(chunk_radius[l * u_slots + k]) * r.m_max;
      precise double px = double(rm) * u_k_max * u_splat_scale;
      precise float rad = float(px) + 1.0;
      radius_px[l * u_nocc + c] = rad;
    }
    ++c;
  }
  if (t == 0u)
    for (uint l = 0u; l < u_levels; ++l) begin[l * (u_nocc + 1u) + u_nocc] = levels[l].count;
}

#elif defined(SELECT) || defined(EMIT)
layout(std430, binding = 0) readonly buffer Reaches { Reach reach[]; };
layout(std430, binding = 1) readonly buffer Begin { uint begin[]; };
layout(std430, binding = 2) readonly buffer RadiusPx { float radius_px[]; };
layout(std430, binding = 4) readonly buffer Slopes { vec2 slope[]; };  // every camera's (s_x, s_y), as floats
#if defined(SELECT)
layout(std430, binding = 5) writeonly buffer Choices { Choice choice[]; };
layout(std430, binding = 6) writeonly buffer Chosen { uint chosen[]; };  // per level: a camera splats it
uniform double u_px_per_m;    // view pixels per metre on the ZPP (L_x / W_zpp)
uniform double u_tolerance;   // LodSelection::tolerance_px
uniform uint u_budget;        // LodSelection::budget (0: none)
#else
layout(std430, binding = 5) readonly buffer Choices { Choice choice[]; };
layout(std430, binding = 8) writeonly buffer Segments { uvec4 segment[]; };
shared uint s_end[2048];  // each run's end, in items of the camera (at most a run per two chunks)
#endif
uniform uint u_first;   // the first camera (of the frame's: SELECT 0; EMIT: the batch's)
uniform vec2 u_size;    // the view, subpixels (float(L_x S), float(L_y S))
uniform vec2 u_margin;  // the margin, subpixels

shared uint s_part[256], s_part2[256];
shared uint s_total;

// reaches_view: chunk c with level l's radii touches the camera's view grown by the margin.
bool visible(uint c, uint l, vec2 s) {
  const Reach r = reach[c];
  if (r.behind != 0u) return false;
  const float rad = radius_px[l * u_nocc + c];
  precise float ua = s.x * r.du_min, ub = s.x * r.du_max, va = s.y * r.dv_min, vb = s.y * r.dv_max;
  precise float u_lo = r.u0_min + min(ua, ub) - rad, u_hi = r.u0_max + max(ua, ub) + rad;
  precise float v_lo = r.v0_min + min(va, vb) - rad, v_hi = r.v0_max + max(va, vb) + rad;
  precise float w = u_size.x + u_margin.x, h = u_size.y + u_margin.y;
  return u_hi >= -u_margin.x && v_hi >= -u_margin.y && u_lo < w && v_lo < h;
}
uint points_of(uint c, uint l) { return begin[l * (u_nocc + 1u) + c + 1u] - begin[l * (u_nocc + 1u) + c]; }

// The sum of every invocation's v (all call it).
uint workgroup_sum(uint v) {
  const uint t = gl_LocalInvocationIndex;
  s_part[t] = v;
  barrier();
  if (t == 0u) {
    uint sum = 0u;
    for (uint i = 0u; i < 256u; ++i) sum += s_part[i];
    s_total = sum;
  }
  barrier();
  const uint total = s_total;
  barrier();
  return total;
}

#if defined(SELECT)
// The largest of every invocation's v >= 0 (all call it).
float workgroup_max(float v) {
  const uint t = gl_LocalInvocationIndex;
  s_part[t] = floatBitsToUint(v);  // (non-negative floats order as their bits)
  barrier();
  if (t == 0u) {
    uint m = 0u;
    for (uint i = 0u; i < 256u; ++i) m = max(m, s_part[i]);
    s_total = m;
  }
  barrier();
  const float most = uintBitsToFloat(s_total);
  barrier();
  return most;
}

void main() {
  const uint t = gl_LocalInvocationIndex, cam = u_first + gl_WorkGroupID.x;
  const uint per = (u_nocc + 255u) / 256u, c0 = min(t * per, u_nocc), c1 = min(c0 + per, u_nocc);
  const vec2 s = slope[cam];
  // The nearest visible chunk, culled with the finest level's radii (choose()).
  float m = 0.0;
  for (uint c = c0; c < c1; ++c)
    if (visible(c, 0u, s)) m = max(m, reach[c].m_max);
  const float m_max = workgroup_max(m);
  uint level = 0u, points = 0u, runs = 0u;
  if (m_max != 0.0) {
    for (int l = int(u_levels) - 1; l >= 0; --l) {
      precise double px = packDouble2x32(uvec2(levels[l].cell_lo, levels[l].cell_hi)) * double(m_max) * u_px_per_m;
      if (px <= u_tolerance || l == 0) {
        level = uint(l);
        break;
      }
    }
    uint n = 0u;
    for (uint c = c0; c < c1; ++c)
      if (visible(c, level, s)) n += points_of(c, level);
    points = workgroup_sum(n);
    while (u_budget > 0u && points > u_budget && level + 1u < u_levels) {
      ++level;
      n = 0u;
      for (uint c = c0; c < c1; ++c)
        if (visible(c, level, s)) n += points_of(c, level);
      points = workgroup_sum(n);
    }
    if (points > 0u) {  // the runs of visible chunks (select_ranges joins ranges that meet: a run's)
      uint r = 0u;
      bool before = c0 > 0u && visible(c0 - 1u, level, s);
      for (uint c = c0; c < c1; ++c) {
        const bool v = visible(c, level, s);
        if (v && !before) ++r;
        before = v;
      }
      runs = workgroup_sum(r);
    }
  }
  if (t == 0u) {
    choice[cam] = Choice(level, points, runs, 0u, 0u, 0u, 0u, 0u);
    if (points > 0u) chosen[level] = 1u;
  }
}

#else  // EMIT
void main() {
  const uint t = gl_LocalInvocationIndex, slot = gl_WorkGroupID.x, cam = u_first + slot;
  const Choice ch = choice[cam];
  if (ch.points == 0u) return;  // (the whole workgroup)
  const uint per = (u_nocc + 255u) / 256u, c0 = min(t * per, u_nocc), c1 = min(c0 + per, u_nocc);
  const vec2 s = slope[cam];
  const uint l = ch.level, base = levels[l].base;
  // Each invocation's runs begun and points before it (exclusive sums in chunk order).
  const bool first_before = c0 > 0u && visible(c0 - 1u, l, s);
  uint r = 0u, n = 0u;
  bool before = first_before;
  for (uint c = c0; c < c1; ++c) {
    const bool v = visible(c, l, s);
    if (v && !before) ++r;
    if (v) n += points_of(c, l);
    before = v;
  }
  s_part[t] = r;
  s_part2[t] = n;
  barrier();
  if (t == 0u) {
    uint sr = 0u, sn = 0u;
    for (uint i = 0u; i < 256u; ++i) {
      const uint a = s_part[i], b = s_part2[i];
      s_part[i] = sr;
      s_part2[i] = sn;
      sr += a;
      sn += b;
    }
  }
  barrier();
  // Each run's end (in the camera's items), where it ends: before a chunk not visible, or at the last.
  uint run = s_part[t], item = s_part2[t];
  before = first_before;
  for (uint c = c0; c < c1; ++c) {
    const bool v = visible(c, l, s);
    if (!v && before) s_end[run - 1u] = item;
    if (v && !before) ++run;
    if (v) item += points_of(c, l);
    before = v;
  }
  if (c1 == u_nocc && c0 < c1 && before) s_end[run - 1u] = item;
  barrier();
  // Each run as a segment, where it begins.
  run = s_part[t];
  item = s_part2[t];
  before = first_before;
  for (uint c = c0; c < c1; ++c) {
    const bool v = visible(c, l, s);
    if (v && !before) {
      segment[ch.first_segment + run] = uvec4(slot, base + begin[l * (u_nocc + 1u) + c], s_end[run] - item, ch.first_item + item);
      ++run;
    }
    if (v) item += points_of(c, l);
    before = v;
  }
}
#endif

#elif defined(LEVELS)
layout(std430, binding = 5) readonly buffer Choices { Choice choice[]; };
layout(std430, binding = 6) readonly buffer Chosen { uint chosen[]; };
layout(std430, binding = 7) writeonly buffer Sizes { uint sizes[]; };  // per level: x y z workgroups of prepare.comp's 64
layout(std430, binding = 8) writeonly buffer Splatted { uint splatted[]; };  // every camera's points: low, high word
uniform uint u_cameras;  // the frame's
void main() {
  for (uint l = 0u; l < u_levels; ++l) {
    sizes[3u * l] = chosen[l] != 0u ? (levels[l].count + 63u) / 64u : 0u;
    sizes[3u * l + 1u] = 1u;
    sizes[3u * l + 2u] = 1u;
  }
  uint lo = 0u, hi = 0u;  // (a 64-bit sum without int64: a camera's points are below 2^32, their sum need not be)
  for (uint i = 0u; i < u_cameras; ++i) {
    const uint p = choice[i].points;
    lo += p;
    if (lo < p) ++hi;
  }
  splatted[0] = lo;
  splatted[1] = hi;
}

#else  // PACK
layout(std430, binding = 5) buffer Choices { Choice choice[]; };
// The batch's segments and items (splat.comp COUNTED's), then the splat's workgroups x y z
// (64 items each, at most 65,535: its loop strides over the rest).
layout(std430, binding = 8) writeonly buffer Counts { uint counts[]; };
uniform uint u_first, u_count;  // the batch's cameras
void main() {
  uint items = 0u, segments = 0u;
  for (uint i = u_first; i < u_first + u_count; ++i) {
    choice[i].first_item = items;
    choice[i].first_segment = segments;
    items += choice[i].points;
    segments += choice[i].segments;
  }
  counts[0] = segments;
  counts[1] = items;
  counts[2] = min((items + 63u) / 64u, 65535u);
  counts[3] = 1u;
  counts[4] = 1u;
}
#endif
