#version 450
// The animated default scene's motion on the GPU (src/gl/gpu_motion.h): its moving parts'
// points, from the sphere's first on, moved to the frame's time and placed into the display,
// into the buffers the level of detail reads (gpu_lod.h). The arithmetic is DefaultScene::at's
// then apply_placement's (src/scene/default_scene.cpp, scene.cpp), in double with one rounding
// to float after each, every expression `precise` (no fused multiply-add the host, baseline
// x86-64, does not fuse): where the driver's doubles are IEEE's (llvmpipe) the points are the
// host's bit for bit. The still coordinates (the backdrop's, the sphere's x and y, the cubes'
// y and z) are copied once from the placed points and left alone here. One invocation per
// moving point.
//
// TURN: a still placed cloud turned about the display's vertical axis (bench's --turn), every
// point: turn_about_vertical's float arithmetic (src/scene/scene.cpp), x' = c x + s z,
// z' = -s x + c z, `precise`, from the points uploaded once; y, radius and colour are copied
// once and left alone.
layout(local_size_x = 256) in;

#ifdef TURN
layout(std430, binding = 0) readonly buffer StillX { float sx[]; };
layout(std430, binding = 1) readonly buffer StillZ { float sz[]; };
layout(std430, binding = 2) buffer X { float px[]; };
layout(std430, binding = 3) buffer Z { float pz[]; };

uniform uint u_count;
uniform float u_c, u_s;  // the angle's float cosine and sine, the host's

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= u_count) return;
  float x = sx[i], z = sz[i];
  precise float tx = u_c * x + u_s * z;
  precise float tz = -u_s * x + u_c * z;
  px[i] = tx;
  pz[i] = tz;
}
#else
layout(std430, binding = 0) readonly buffer SphereDz { double sphere_dz[]; };   // depth about the centre
layout(std430, binding = 1) readonly buffer Ring { double ring[]; };            // per sample around the tube
layout(std430, binding = 2) readonly buffer Height { double height[]; };
layout(std430, binding = 3) readonly buffer CubeDx { double cube_dx[]; };       // one cube's
layout(std430, binding = 4) readonly buffer Turn { dvec2 turn[]; };             // the frame's: per ring sample (cos, sin)
layout(std430, binding = 5) buffer X { float px[]; };
layout(std430, binding = 6) buffer Y { float py[]; };
layout(std430, binding = 7) buffer Z { float pz[]; };

uniform uint u_sphere, u_torus, u_cubes, u_count;  // the parts' first points, all points
uniform uint u_nv, u_cube_points;                  // the tube's samples, one cube's points
uniform double u_sphere_z;                         // the frame's
uniform double u_cube_x[5];                        // the frame's
uniform double u_torus_cx, u_torus_cy, u_cos_tilt, u_sin_tilt;
uniform double u_shift[3];                         // the placement: (v + shift) * scale
uniform double u_scale;

float placed(float v, int axis) {
  precise double d = (double(v) + u_shift[axis]) * u_scale;
  return float(d);
}

void main() {
  uint i = u_sphere + gl_GlobalInvocationID.x;
  if (i >= u_count) return;
  if (i < u_torus) {
    precise double z = u_sphere_z + sphere_dz[i - u_sphere];
    pz[i] = placed(float(z), 2);
  } else if (i < u_cubes) {
    uint k = i - u_torus, row = k / u_nv, j = k - row * u_nv;
    dvec2 cs = turn[row];
    precise double x = ring[j] * cs.x;
    precise double y = ring[j] * cs.y;
    double h = height[j];
    precise double ox = u_torus_cx + x;
    precise double oy = u_torus_cy + (y * u_cos_tilt - h * u_sin_tilt);
    precise double oz = y * u_sin_tilt + h * u_cos_tilt;
    px[i] = placed(float(ox), 0);
    py[i] = placed(float(oy), 1);
    pz[i] = placed(float(oz), 2);
  } else {
    uint k = i - u_cubes, c = k / u_cube_points;
    precise double x = u_cube_x[c] + cube_dx[k - c * u_cube_points];
    px[i] = placed(float(x), 0);
  }
}
#endif
