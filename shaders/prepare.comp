#version 450
// A level of detail's points prepared for the splat on the GPU, under the frame's pose
// (src/splat/splat.cpp prepare_splat_points() with keep_indices, on the GPU): the levels'
// display-space points stay on the GPU from the first frame; a frame that turns the camera
// changes only these uniforms. The arithmetic is the CPU's, in double as it is, every
// expression `precise` so that no multiply-add is fused the CPU does not fuse; the seven
// values rounded to float once each, as the CPU rounds them. A culled point (behind the near
// plane, not finite, or any value beyond float range) keeps its place with NaN values, which
// the splat skips. One invocation per point of [u_first, u_first + u_count).
layout(local_size_x = 64) in;

layout(std430, binding = 0) writeonly buffer U0 { float u0[]; };
layout(std430, binding = 1) writeonly buffer V0 { float v0[]; };
layout(std430, binding = 2) writeonly buffer Du { float du[]; };
layout(std430, binding = 3) writeonly buffer Dv { float dv[]; };
layout(std430, binding = 4) writeonly buffer Rx { float rx[]; };
layout(std430, binding = 5) writeonly buffer Ry { float ry[]; };
layout(std430, binding = 6) writeonly buffer Q { float q[]; };
layout(std430, binding = 7) readonly buffer X { float px[]; };  // display-space metres (the level's PointCloud)
layout(std430, binding = 8) readonly buffer Y { float py[]; };
layout(std430, binding = 9) readonly buffer Z { float pz[]; };
layout(std430, binding = 10) readonly buffer Radius { float pr[]; };

uniform uint u_first;         // the level's first point in the buffers
uniform uint u_count;         // its points
uniform int u_posed;          // 0: the identity pose (not applied, as the CPU skips it)
uniform double u_r[9];        // PointPose::r, row-major
uniform double u_t[3];        // PointPose::t, metres
uniform double u_splat_scale;
uniform double u_k[2];        // subpixels per metre on the ZPP (kx, ky)
uniform double u_c[2];        // the view's centre, subpixels (cx, cy)
uniform double u_distance;    // the viewing distance D, metres
uniform double u_near;        // kNearPlaneM
uniform int u_parallel;       // an infinite viewing distance: m = 1

// NaN tested on the bits (which no compiler can assume away).
bool is_nan(double v) {
  uvec2 b = unpackDouble2x32(v);
  uint hi = b.y & 0x7fffffffu;
  return hi > 0x7ff00000u || (hi == 0x7ff00000u && b.x != 0u);
}
bool finite(float v) { return (floatBitsToUint(v) & 0x7fffffffu) < 0x7f800000u; }

void cull(uint i) {
  float nan = uintBitsToFloat(0x7fc00000u);
  u0[i] = nan; v0[i] = nan; du[i] = nan; dv[i] = nan; rx[i] = nan; ry[i] = nan; q[i] = nan;
}

void main() {
  uint n = gl_GlobalInvocationID.x;
  if (n >= u_count) return;
  uint i = u_first + n;
  precise double X = double(px[i]), Y = double(py[i]), Z = double(pz[i]);
  if (u_posed != 0) {
    precise double mx = u_r[0] * X + u_r[1] * Y + u_r[2] * Z + u_t[0];
    precise double my = u_r[3] * X + u_r[4] * Y + u_r[5] * Z + u_t[1];
    precise double mz = u_r[6] * X + u_r[7] * Y + u_r[8] * Z + u_t[2];
    X = mx; Y = my; Z = mz;
  }
  precise double radius = double(pr[i]) * u_splat_scale;
  precise double m = 1.0lf;
  if (u_parallel == 0) {
    precise double z = u_distance - Z;
    if (is_nan(z) || z <= u_near) { cull(i); return; }
    m = u_distance / z;
  }
  precise double qq = -Z * m;
  precise float f0 = float(u_c[0] + X * m * u_k[0]);
  precise float f1 = float(u_c[1] - Y * m * u_k[1]);
  precise float f2 = float(qq * u_k[0]);
  precise float f3 = float(-qq * u_k[1]);
  precise float f4 = float(radius * m * u_k[0]);
  precise float f5 = float(radius * m * u_k[1]);
  precise float f6 = float(qq);
  if (!(finite(f0) && finite(f1) && finite(f2) && finite(f3) && finite(f4) && finite(f5) && finite(f6))) { cull(i); return; }
  u0[i] = f0; v0[i] = f1; du[i] = f2; dv[i] = f3; rx[i] = f4; ry[i] = f5; q[i] = f6;
}
