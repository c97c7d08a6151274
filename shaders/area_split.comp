#version 450
// The area warp's layers (warp/area_warp.cpp split_layers on the GPU): the horizontal pass's
// rows, warped at the references' resolution (u_f samples a view pixel, +inf where a hole:
// it covers nothing), grouped u_f at a time into view pixels of two layers, the nearest
// surface (samples within u_join of the nearest) in front and the rest behind, each its
// samples' mean premultiplied colour and coverage packed in 8 bits a channel, its
// coverage-weighted depth (+inf where it has none). Written transposed (mdibr.cpp's
// transpose: pixel column j's line of u_rows at j * u_rows), front then back layer.
// One invocation per (row, pixel); a workgroup row per column's reference pair.
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer RowQ { float row_q[]; };  // a pair's rows: u_rows x (u_pixels u_f)
layout(std430, binding = 1) readonly buffer RowC { uint row_c[]; };
layout(std430, binding = 2) writeonly buffer LayerQ { float layer_q[]; };  // a pair's layers: 2 x u_pixels x u_rows
layout(std430, binding = 3) writeonly buffer LayerC { uint layer_c[]; };

uniform int u_rows;    // rows (the fine references' height, their margin included)
uniform int u_pixels;  // L_x
uniform int u_f;       // samples a pixel (R)
uniform float u_join;  // one surface: depths within this of the nearest
uniform uint u_pair_step;  // workgroup y to pair: 1, or 2 for dibr (its one pair is the top one)

const float kInf = uintBitsToFloat(0x7f800000u);

float minf(float a, float b) { return b < a ? b : a; }  // std::min
uint byte_of(float v) {                                 // area_warp.h pack
  precise float r = v + 0.5;
  return uint(v <= 0.0 ? 0.0 : v >= 255.0 ? 255.0 : r);
}
uint pack(vec4 c) {
  precise float a = c.a * 255.0;
  return byte_of(c.r) | byte_of(c.g) << 8 | byte_of(c.b) << 16 | byte_of(a) << 24;
}

void main() {
  const int i = int(gl_GlobalInvocationID.x);
  if (i >= u_rows * u_pixels) return;
  const uint pair = gl_WorkGroupID.y * u_pair_step;
  const int y = i / u_pixels, j = i % u_pixels, f = u_f;
  const uint src = pair * uint(u_rows * u_pixels * f) + uint(y * u_pixels * f + j * f);
  float qmin = kInf;
  for (int k = 0; k < f; ++k) {
    const float q = row_q[src + uint(k)];
    if (q < kInf) qmin = minf(qmin, q);  // (a covered sample: alpha 1 > the sliver)
  }
  precise vec4 fc = vec4(0.0), bc = vec4(0.0);
  precise float fqw = 0.0, bqw = 0.0;
  precise float bound = qmin + u_join;
  for (int k = 0; k < f; ++k) {
    const float q = row_q[src + uint(k)];
    if (!(q < kInf)) continue;
    const uint c = row_c[src + uint(k)];
    const vec4 p = vec4(float(c & 0xffu), float((c >> 8) & 0xffu), float((c >> 16) & 0xffu), 1.0);
    if (q <= bound) {
      fc = fc + p;
      fqw = fqw + q * p.a;
    } else {
      bc = bc + p;
      bqw = bqw + q * p.a;
    }
  }
  precise float inv_f = 1.0 / float(f);
  precise vec4 fs = fc * inv_f, bs = bc * inv_f;
  const uint fp = pack(fs), bp = pack(bs);
  precise float fq = fqw / fc.a, bq = bqw / bc.a;
  const uint dst = pair * uint(2 * u_pixels * u_rows) + uint(j * u_rows + y), back = uint(u_pixels * u_rows);
  layer_c[dst] = (fp >> 24) != 0u ? fp : 0u;
  layer_q[dst] = (fp >> 24) != 0u ? fq : kInf;
  layer_c[dst + back] = (bp >> 24) != 0u ? bp : 0u;
  layer_q[dst + back] = (bp >> 24) != 0u ? bq : kInf;
}
