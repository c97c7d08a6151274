// A row-major image, rows from the top. Pixel (x, y) is data[y * width + x].
#pragma once

#include <cstddef>
#include <vector>

namespace px {

template <typename T>
struct Image {
  int width = 0, height = 0;
  std::vector<T> data;

  Image() = default;
  Image(int w, int h, T fill = T{}) : width(w), height(h), data(std::size_t(w) * std::size_t(h), fill) {}
  T& at(int px_x, int px_y) { return data[std::size_t(px_y) * std::size_t(width) + std::size_t(px_x)]; }
  const T& at(int px_x, int px_y) const { return data[std::size_t(px_y) * std::size_t(width) + std::size_t(px_x)]; }
  std::size_t size() const { return data.size(); }
};

}  // namespace px
