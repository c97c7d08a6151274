// A point set as structure of arrays. Positions are float offsets in metres from a
// double-precision origin, so georeferenced scans (hundreds of km) keep millimetre detail.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace px {

// Packed colour, R in the lowest byte: 0xAABBGGRR.
using Rgba8 = std::uint32_t;

constexpr Rgba8 pack_rgba(std::uint8_t r, std::uint8_t g, std::uint8_t b, std::uint8_t a = 255) {
  return Rgba8(r) | (Rgba8(g) << 8) | (Rgba8(b) << 16) | (Rgba8(a) << 24);
}
constexpr std::uint8_t red(Rgba8 c) { return std::uint8_t(c); }
constexpr std::uint8_t green(Rgba8 c) { return std::uint8_t(c >> 8); }
constexpr std::uint8_t blue(Rgba8 c) { return std::uint8_t(c >> 16); }

// A coordinate axis of a file: the one a scan's format says is up (LAS: Z; PLY and most
// meshes: Y).
enum class Axis : std::uint8_t { X = 0, Y = 1, Z = 2 };

struct PointCloud {
  std::array<double, 3> origin{0, 0, 0};  // metres; world = origin + (x, y, z)
  std::vector<float> x, y, z;             // offsets from origin, metres
  std::vector<Rgba8> color;               // empty until coloured
  std::vector<float> radius;              // splat radius in metres; empty until estimated
  std::vector<float> intensity;           // the file's per-point intensity (LAS, PLY's intensity); empty if none
  bool has_file_color = false;            // colour came from the file (not a shading rule)
  Axis up = Axis::Y;                      // the file format's up axis (LAS: Z); scene/color.h turns it to y
  std::size_t dropped = 0;                // points read but dropped (NaN or infinite)

  std::size_t size() const { return x.size(); }
  void reserve(std::size_t n) { x.reserve(n); y.reserve(n); z.reserve(n); }
  void push(float px_, float py_, float pz_) { x.push_back(px_); y.push_back(py_); z.push_back(pz_); }
};

struct Bounds {
  std::array<float, 3> min{0, 0, 0}, max{0, 0, 0};
  std::array<float, 3> extent() const { return {max[0] - min[0], max[1] - min[1], max[2] - min[2]}; }
};

// Bounding box of the offsets (not of origin + offsets). Cloud must be non-empty.
Bounds bounds(const PointCloud& cloud);
// The same over points [begin, end) (begin < end <= size()).
Bounds bounds(const PointCloud& cloud, std::size_t begin, std::size_t end);

}  // namespace px
