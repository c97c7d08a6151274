#version 450
// The area warp's references at view resolution (mdibr.cpp downsample_reference on the GPU),
// what hole filling and the next frame read: from references splatted u_f x finer, each
// pixel's colour the rounded mean of its u_f x u_f (integers, as the CPU) and its depth their
// median (nth_element's (n/2)-th smallest: the value with at most n/2 below it and more than
// n/2 at or below it). One invocation per pixel of every reference; row-major, the guard band
// included (a fine reference is exactly u_f x the size of its downsampled one).
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer FineQ { float fine_q[]; };
layout(std430, binding = 1) readonly buffer FineC { uint fine_c[]; };
layout(std430, binding = 2) writeonly buffer RefQ { float ref_q[]; };
layout(std430, binding = 3) writeonly buffer RefC { uint ref_c[]; };

uniform ivec2 u_size;  // a downsampled reference: width, height (pixels)
uniform int u_f;       // the fine references' scale (R <= 16)
uniform uint u_count;  // pixels over all references

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i >= u_count) return;
  const int w = u_size.x, f = u_f, fw = w * f;
  const uint px = uint(w * u_size.y), r = i / px, k = i % px;
  const int x = int(k) % w, y = int(k) / w;
  const uint base = r * px * uint(f * f);
  uint red = 0u, green = 0u, blue = 0u;
  for (int yy = y * f; yy < (y + 1) * f; ++yy)
    for (int xx = x * f; xx < (x + 1) * f; ++xx) {
      const uint c = fine_c[base + uint(yy * fw + xx)];
      red += c & 0xffu; green += (c >> 8) & 0xffu; blue += (c >> 16) & 0xffu;
    }
  const int n = f * f, m = n / 2;
  float median = 0.0;
  for (int a = 0; a < n; ++a) {
    const float v = fine_q[base + uint((y * f + a / f) * fw + x * f + a % f)];
    int below = 0, at_or_below = 0;
    for (int b = 0; b < n; ++b) {
      const float u = fine_q[base + uint((y * f + b / f) * fw + x * f + b % f)];
      below += int(u < v);
      at_or_below += int(u <= v);
    }
    if (below <= m && m < at_or_below) { median = v; break; }
  }
  const uint nn = uint(n), half_n = nn / 2u;
  ref_q[i] = median;
  ref_c[i] = ((red + half_n) / nn) | (((green + half_n) / nn) << 8) | (((blue + half_n) / nn) << 16) | 0xff000000u;
}
