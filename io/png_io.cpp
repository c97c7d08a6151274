#include "io/png_io.h"

#include <algorithm>
#include <csetjmp>
#include <cstdio>
#include <vector>

#include <png.h>

#include "io/file_io.h"

namespace px {

Status write_png(const std::string& path, const Image<Rgba8>& image) {
  return write_file_atomic(path, [&](std::FILE* f) -> Status {
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!info) { png_destroy_write_struct(&png, nullptr); return Status::error(path + ": out of memory"); }
    std::vector<png_byte> row(std::size_t(image.width) * 3);
    if (setjmp(png_jmpbuf(png))) {
      png_destroy_write_struct(&png, &info);
      return Status::error(path + ": PNG encoding failed");
    }
    png_init_io(png, f);
    png_set_compression_level(png, 3);  // 4K EIAs: level 3 is ~3x faster than 6, ~5% larger
    png_set_IHDR(png, info, png_uint_32(image.width), png_uint_32(image.height), 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < image.height; ++y) {
      const Rgba8* src = &image.data[std::size_t(y) * image.width];
      for (int x = 0; x < image.width; ++x) {
        row[3 * x] = red(src[x]);
        row[3 * x + 1] = green(src[x]);
        row[3 * x + 2] = blue(src[x]);
      }
      png_write_row(png, row.data());
    }
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return ok_status();
  });
}

Status write_png(const std::string& path, std::span<const Rgba8> pixels, int w, int h) {
  PX_ASSERT(pixels.size() == std::size_t(w) * std::size_t(h));
  Image<Rgba8> img(w, h);
  std::copy(pixels.begin(), pixels.end(), img.data.begin());
  return write_png(path, img);
}

StatusOr<Image<Rgba8>> read_png(const std::string& path) {
  png_image img{};
  img.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&img, path.c_str()))
    return Status::error(path + ": not a readable PNG: " + img.message);
  img.format = PNG_FORMAT_RGBA;
  Image<Rgba8> out(int(img.width), int(img.height));
  if (!png_image_finish_read(&img, nullptr, out.data.data(), 0, nullptr)) {
    png_image_free(&img);
    return Status::error(path + ": PNG decoding failed: " + img.message);
  }
  for (Rgba8& c : out.data) c |= 0xff000000u;
  return out;
}

}  // namespace px
