// PNG images (libpng), 8-bit RGB on disk.
#pragma once

#include <span>
#include <string>

#include "core/image.h"
#include "core/point_cloud.h"
#include "core/status.h"

namespace px {

// Writes RGB (alpha dropped), whole or not at all (file_io.h).
Status write_png(const std::string& path, const Image<Rgba8>& image);
// The same for w x h row-major pixels held elsewhere (a view of a ViewSet, say).
Status write_png(const std::string& path, std::span<const Rgba8> pixels, int w, int h);

// Reads an 8-bit RGB, RGBA, grey or palette PNG; alpha is set to 255.
StatusOr<Image<Rgba8>> read_png(const std::string& path);

}  // namespace px
