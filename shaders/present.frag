#version 330 core
// Draws `image` (rows from the top) at `origin` (window pixels from the top left) with an
// integer or fractional `scale`: window pixel -> image texel by floor, so at scale 1 every
// texel lands on exactly one pixel (nearest-neighbour otherwise). Outside: `outside`.
uniform sampler2D image;
uniform vec2 origin;
uniform float scale;
uniform float window_height;
uniform vec4 outside;
out vec4 color;
void main() {
  vec2 from_top = vec2(gl_FragCoord.x, window_height - gl_FragCoord.y);  // pixel centres at .5
  ivec2 size = textureSize(image, 0);
  ivec2 t = ivec2(floor((from_top - origin) / scale));
  if (t.x < 0 || t.y < 0 || t.x >= size.x || t.y >= size.y) {
    color = outside;
  } else {
    color = texelFetch(image, t, 0);
  }
}
