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

// Pixels an image carries beyond a view's frame on each side (a guard band): an image of a
// W x H view with a margin is (W + 2 x) x (H + 2 y), and its pixel (u + x, v + y) is the
// view's (u, v). MDIBR's references carry one: what their corner views do not frame but the
// views between them do (the top of a backdrop that the top references crop, seen from below).
struct Margin {
  int x = 0, y = 0;
};

}  // namespace px
