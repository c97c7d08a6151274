// A point set as structure of arrays. Positions are float offsets in metres from a
// double-precision origin, so georeferenced scans (hundreds of km) keep millimetre detail.
//
// Besides position, colour and radius (what a view splats), a cloud carries what its file
// said about each point, each column empty when the file has none (nothing is paid for an
// absent one): intensity, and LiDAR's (LAS) classification, return number and count, scan
// angle, GPS time and 16-bit colour, and the file's quantisation. Who keeps them:
//  - the readers fill them, and copying a cloud keeps them;
//  - keep_points filters every column alike (--classes, scene/color.h);
//  - a frame source frees the LiDAR columns once its colour policy has used them (--classes,
//    --color classification or return): a frame's consumers need position, colour and radius,
//    and a large survey's columns cost 26 bytes a point;
//  - what is made of points rather than copied from them holds position, colour and radius
//    only: the level-of-detail levels (lod/lod.h, level 0 included: it is reordered for
//    splatting), the accumulated voxels (source/accumulator.h) and the network stream's
//    frames (stream/frame_codec.h);
//  - turning or placing a cloud (orient_up, apply_placement) drops the quantisation, which
//    describes the file's own coordinates.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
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

// A colour as the file stored it, 16 bits a channel (LAS RGB).
struct Rgb16 {
  std::uint16_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb16&) const = default;
};

// How the file stored coordinates: world = integer * scale + offset per axis (LAS), so a
// writer can keep the file's resolution and its integers exactly.
struct Quantization {
  std::array<double, 3> scale{1, 1, 1}, offset{0, 0, 0};
  bool operator==(const Quantization&) const = default;
};

// Per-point classification flags (LAS): bit 0 synthetic, 1 key-point, 2 withheld, 3 overlap
// (LAS 1.4 formats 6-10 only).
enum ClassFlag : std::uint8_t { kSynthetic = 1, kKeyPoint = 2, kWithheld = 4, kOverlap = 8 };

struct PointCloud {
  std::array<double, 3> origin{0, 0, 0};  // metres; world = origin + (x, y, z)
  std::vector<float> x, y, z;             // offsets from origin, metres
  std::vector<Rgba8> color;               // empty until coloured
  std::vector<float> radius;              // splat radius in metres; empty until estimated
  std::vector<float> intensity;           // the file's per-point intensity (LAS, PLY's intensity); empty if none
  // LiDAR's columns (LAS), each empty when the file has none.
  std::vector<std::uint8_t> classification;  // the ASPRS class (LAS 1.4 table 17: 2 ground, 6 building, ...)
  std::vector<std::uint8_t> class_flags;     // ClassFlag bits
  std::vector<std::uint8_t> return_number;   // 1-based pulse return (0 in files that leave it unset)
  std::vector<std::uint8_t> return_count;    // returns of its pulse
  std::vector<float> scan_angle;             // degrees off nadir, as the file gives it (legacy: whole degrees)
  std::vector<double> gps_time;              // the file's GPS time (seconds; week or adjusted standard time)
  std::vector<Rgb16> color16;                // the file's colour as stored (16-bit), where it has RGB
  std::vector<std::uint16_t> nir;            // the file's near infrared as stored (LAS formats 8 and 10)
  std::optional<Quantization> quantization;  // the file's coordinates' (LAS); empty once turned or placed
  bool has_file_color = false;            // colour came from the file (not a shading rule)
  bool categorical_color = false;         // colour is a palette of classes (scene/color.h): not to be averaged
  Axis up = Axis::Y;                      // the file format's up axis (LAS: Z); scene/color.h turns it to y
  std::size_t dropped = 0;                // points read but dropped (NaN or infinite)

  std::size_t size() const { return x.size(); }
  void reserve(std::size_t n) { x.reserve(n); y.reserve(n); z.reserve(n); }
  void push(float px_, float py_, float pz_) { x.push_back(px_); y.push_back(py_); z.push_back(pz_); }
};

// Keeps the points i with keep[i] != 0, in order, in every column that has them (keep.size()
// == size()). Returns how many remain.
std::size_t keep_points(PointCloud& cloud, std::span<const std::uint8_t> keep);
// Empties what the file said beyond position and colour (intensity, the LiDAR columns, the
// quantisation), keeping the memory: for a cloud made of other points (accumulated voxels).
void clear_file_columns(PointCloud& cloud);
// Frees the LiDAR columns (classification, its flags, returns, scan angle, GPS time, 16-bit
// colour, NIR): what a frame source does once the colour policy has used them (source/frame_source.h).
void release_lidar_columns(PointCloud& cloud);

struct Bounds {
  std::array<float, 3> min{0, 0, 0}, max{0, 0, 0};
  std::array<float, 3> extent() const { return {max[0] - min[0], max[1] - min[1], max[2] - min[2]}; }
};

// Bounding box of the offsets (not of origin + offsets). Cloud must be non-empty.
Bounds bounds(const PointCloud& cloud);
// The same over points [begin, end) (begin < end <= size()).
Bounds bounds(const PointCloud& cloud, std::size_t begin, std::size_t end);

}  // namespace px
