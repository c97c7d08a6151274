#version 450
// The warp plan's point-dependent values on the GPU (render/warp_plan.cpp warp_geometry and
// reference_margin over LodViewPoints' depth range, lod/lod_view.cpp): the depth range of a
// level of detail's chunk boxes, each box's eight corners under the frame's pose with
// box_reach()'s q in double (display/view_reach.cpp), then the background plane behind it
// and the guard band, into the buffer the reference, area-warp, hole-filling and resolve
// shaders read. The same operations in the same precision as the host's (`precise`: no fused
// multiply-add), so the values are the host plan's bit for bit where doubles are IEEE's.
// One workgroup: a chunk an invocation at a time, the float minimum and maximum (exact in
// any order) reduced in shared memory. The GPU builder (gl/gpu_lod.cpp reduce_range) runs it
// too, for the depth range alone, which the host reads with the builder's plan where the
// views choose on the GPU.
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Lo { uint lo[]; };  // per chunk slot: x, y, z of the box's least corner
layout(std430, binding = 1) readonly buffer Hi { uint hi[]; };  // and of its greatest
layout(std430, binding = 15) writeonly buffer Plan {
  float q_min, q_max, q_background, pad0;  // the depth range, the background plane
  int guard_x, guard_y, pad1, pad2;         // the guard band, view pixels (0 without one)
};

uniform uint u_slots;      // chunk slots
uniform int u_ordered;     // 1: lod_cells.comp's order-preserving words, ~0u an empty slot; 0: floats
uniform int u_posed;       // 0: the identity pose (not applied, as the host skips it)
uniform double u_r[9];     // PointPose::r, row-major
uniform double u_t[3];     // PointPose::t
uniform double u_distance; // viewing distance D
uniform double u_near;     // kNearPlaneM
uniform int u_parallel;    // D infinite: m = 1
uniform float u_join;      // WarpGeometry::join (the display's alone)
uniform int u_guard;       // the plan carries a guard band
uniform double u_baseline[2];  // |last view's slope - first's|, x and y
uniform double u_px_per_m[2];  // view pixels per metre on the ZPP, x and y
uniform ivec2 u_cap;       // a quarter of the view, each axis

shared float s_lo[64], s_hi[64];
shared uint s_any[64];

const float kInf = uintBitsToFloat(0x7f800000u);

float word(uint w) {  // gpu_lod.cpp from_ordered
  if (u_ordered == 0) return uintBitsToFloat(w);
  return uintBitsToFloat((w & 0x80000000u) != 0u ? (w & 0x7fffffffu) : ~w);
}
float minf(float a, float b) { return b < a ? b : a; }  // std::min
float maxf(float a, float b) { return a < b ? b : a; }  // std::max

// grid_parallax_px's one axis for the largest |q|.
int margin(double q, double baseline, double px_per_m, int cap) {
  precise double shift = abs(q) * baseline * px_per_m;
  const bool finite = !isinf(shift) && !isnan(shift);
  return finite ? int(min(ceil(shift), double(cap))) : cap;
}

void main() {
  const uint i0 = gl_LocalInvocationIndex;
  float qlo = kInf, qhi = -kInf;
  uint any = 0u;
  for (uint k = i0; k < u_slots; k += 64u) {
    if (u_ordered != 0 && lo[3u * k] == ~0u) continue;  // (no point in the slot)
    any = 1u;
    for (int c = 0; c < 8; ++c) {
      double x = double(word((c & 1) != 0 ? hi[3u * k] : lo[3u * k]));
      double y = double(word((c & 2) != 0 ? hi[3u * k + 1u] : lo[3u * k + 1u]));
      double z = double(word((c & 4) != 0 ? hi[3u * k + 2u] : lo[3u * k + 2u]));
      if (u_posed != 0) {
        precise double mx = u_r[0] * x + u_r[1] * y + u_r[2] * z + u_t[0];
        precise double my = u_r[3] * x + u_r[4] * y + u_r[5] * z + u_t[1];
        precise double mz = u_r[6] * x + u_r[7] * y + u_r[8] * z + u_t[2];
        x = mx;
        y = my;
        z = mz;
      }
      double m = 1.0LF;
      if (u_parallel == 0) {
        precise double limit = u_distance - u_near;
        z = limit < z ? limit : z;  // std::min(Z, D - near)
        precise double gap = u_distance - z;
        precise double mm = u_distance / gap;
        m = mm;
      }
      precise double q = -z * m;
      qlo = minf(qlo, float(q));
      qhi = maxf(qhi, float(q));
    }
  }
  s_lo[i0] = qlo;
  s_hi[i0] = qhi;
  s_any[i0] = any;
  barrier();
  if (i0 != 0u) return;
  for (uint j = 1u; j < 64u; ++j) {
    qlo = minf(qlo, s_lo[j]);
    qhi = maxf(qhi, s_hi[j]);
    any |= s_any[j];
  }
  if (any == 0u) {  // no chunk: LodViewPoints' range (0, 0)
    qlo = 0.0;
    qhi = 0.0;
  }
  q_min = qlo;
  q_max = qhi;
  precise float spread = 0.1 * (qhi - qlo);
  precise float least = 4.0 * u_join;
  precise float q_bg = qhi + maxf(spread, least);
  q_background = q_bg;
  const double far = max(abs(double(qlo)), abs(double(qhi)));
  guard_x = u_guard != 0 ? margin(far, u_baseline[0], u_px_per_m[0], u_cap.x) : 0;
  guard_y = u_guard != 0 ? margin(far, u_baseline[1], u_px_per_m[1], u_cap.y) : 0;
}
