#version 330 core
// Draws `image` (rows from the top) at `origin` (window pixels from the top left) with an
// integer or fractional `scale`: window pixel -> image texel by floor, so at scale 1 every
// texel lands on exactly one pixel (nearest-neighbour otherwise). Outside: `outside`.
// from_buffer 1: the image is `pixels`, a buffer texture of buffer_size.x x buffer_size.y
// texels, rows from the top (a GL backend's EIA where it was written, Window::show_buffer).
// one_view 1: what is drawn is one view of that image, an EIA: view_size texels, texel t at
// EIA pixel t lens_px + lens_px - 1 - view (Display::eia_pixel: the pixel under each lens).
uniform sampler2D image;
uniform samplerBuffer pixels;
uniform int from_buffer;
uniform ivec2 buffer_size;
uniform int one_view;
uniform ivec2 view_size, lens_px, view;
uniform vec2 origin;
uniform float scale;
uniform float window_height;
uniform vec4 outside;
out vec4 color;
void main() {
  vec2 from_top = vec2(gl_FragCoord.x, window_height - gl_FragCoord.y);  // pixel centres at .5
  ivec2 eia = from_buffer == 1 ? buffer_size : textureSize(image, 0);
  ivec2 size = one_view == 1 ? view_size : eia;
  ivec2 t = ivec2(floor((from_top - origin) / scale));
  if (t.x < 0 || t.y < 0 || t.x >= size.x || t.y >= size.y) {
    color = outside;
  } else {
    ivec2 p = one_view == 1 ? t * lens_px + lens_px - 1 - view : t;
    color = from_buffer == 1 ? texelFetch(pixels, p.y * eia.x + p.x) : texelFetch(image, p, 0);
  }
}
