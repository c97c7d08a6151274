#include "io/las.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>

namespace px {
namespace {

static_assert(std::endian::native == std::endian::little, "the LAS reader assumes a little-endian host (LAS is)");

// Public header block: fields we read and their byte offsets (ASPRS LAS 1.4 R15, table 3).
constexpr std::size_t kVersionMajor = 24, kVersionMinor = 25, kHeaderSize = 94, kPointOffset = 96,
                      kPointFormat = 104, kRecordLength = 105, kLegacyCount = 107, kScale = 131, kOffset = 155,
                      kCount64 = 247;
constexpr std::size_t kMinHeader = 227;    // LAS 1.0 to 1.3 (1.3 adds a waveform field we do not read)
constexpr std::size_t kMinHeader14 = 375;  // LAS 1.4
// Legacy point data formats 0 to 3: minimum record length and where RGB starts (0 = none).
constexpr std::size_t kMinRecord[4] = {20, 28, 26, 34};
constexpr std::size_t kRgbAt[4] = {0, 0, 20, 28};
constexpr std::size_t kIntensityAt = 12;

template <typename T>
T load(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

struct Header {
  int format = 0;
  std::size_t record_length = 0, data_offset = 0;
  std::uint64_t count = 0;
  double scale[3] = {1, 1, 1}, offset[3] = {0, 0, 0};
};

StatusOr<Header> parse_header(std::span<const char> b, const std::string& name) {
  auto fail = [&](std::size_t at, const std::string& what) {
    return Status::error(name + ": byte " + std::to_string(at) + ": " + what);
  };
  if (b.empty()) return fail(0, "empty file, not a LAS file");
  if (b.size() < 4 || std::memcmp(b.data(), "LASF", 4) != 0)
    return fail(0, "not a LAS file (does not start with \"LASF\")");
  if (b.size() < kMinHeader)
    return fail(b.size(), "file ends inside the LAS header (" + std::to_string(kMinHeader) + " bytes needed, " +
                              std::to_string(b.size()) + " present)");
  const int major = std::uint8_t(b[kVersionMajor]), minor = std::uint8_t(b[kVersionMinor]);
  if (major != 1 || minor > 4)
    return fail(kVersionMajor, "LAS version " + std::to_string(major) + "." + std::to_string(minor) +
                                   " is not supported (1.0 to 1.4)");
  const std::size_t min_header = minor >= 4 ? kMinHeader14 : kMinHeader;
  const std::size_t header_size = load<std::uint16_t>(b.data() + kHeaderSize);
  if (header_size < min_header)
    return fail(kHeaderSize, "header size " + std::to_string(header_size) + " is smaller than LAS 1." +
                                 std::to_string(minor) + "'s " + std::to_string(min_header) + " bytes");
  if (header_size > b.size())
    return fail(kHeaderSize, "header size " + std::to_string(header_size) + " is past the end of the file (" +
                                 std::to_string(b.size()) + " bytes; truncated?)");

  Header h;
  h.data_offset = load<std::uint32_t>(b.data() + kPointOffset);
  if (h.data_offset < header_size)
    return fail(kPointOffset, "offset to point data " + std::to_string(h.data_offset) + " lies inside the " +
                                  std::to_string(header_size) + "-byte header");
  if (h.data_offset > b.size())
    return fail(kPointOffset, "offset to point data " + std::to_string(h.data_offset) +
                                  " is past the end of the file (" + std::to_string(b.size()) + " bytes; truncated?)");

  const int raw_format = std::uint8_t(b[kPointFormat]);
  // LASzip marks a compressed file by setting bit 7 (and bit 6) of the format; the point
  // records are then an LAZ stream, not LAS records.
  if (raw_format & 0xC0) return fail(kPointFormat, "LAZ (compressed) is not supported; decompress it to LAS first (laszip)");
  h.format = raw_format;
  if (h.format > 3)
    return fail(kPointFormat, "point data format " + std::to_string(h.format) + " is not supported (only 0, 1, 2 and 3)");
  h.record_length = load<std::uint16_t>(b.data() + kRecordLength);
  if (h.record_length < kMinRecord[h.format])
    return fail(kRecordLength, "point record length " + std::to_string(h.record_length) + " is smaller than format " +
                                   std::to_string(h.format) + "'s " + std::to_string(kMinRecord[h.format]) + " bytes");

  h.count = load<std::uint32_t>(b.data() + kLegacyCount);
  std::size_t count_at = kLegacyCount;
  if (minor >= 4) {
    const std::uint64_t count64 = load<std::uint64_t>(b.data() + kCount64);
    if (h.count == 0) {
      h.count = count64;
      count_at = kCount64;
    } else if (count64 != 0 && count64 != h.count) {
      return fail(kCount64, "point count " + std::to_string(count64) + " disagrees with the legacy count " +
                                std::to_string(h.count) + " at byte " + std::to_string(kLegacyCount));
    }
  }
  if (h.count == 0) return fail(count_at, "the file has zero points");
  const std::size_t remain = b.size() - h.data_offset;
  if (h.count > remain / h.record_length)
    return fail(count_at, "header declares " + std::to_string(h.count) + " points of " +
                              std::to_string(h.record_length) + " bytes but only " + std::to_string(remain) +
                              " bytes follow the point data offset (file truncated?)");

  static const char* axis = "XYZ";
  for (int k = 0; k < 3; ++k) {
    h.scale[k] = load<double>(b.data() + kScale + 8 * std::size_t(k));
    h.offset[k] = load<double>(b.data() + kOffset + 8 * std::size_t(k));
    if (!std::isfinite(h.scale[k]) || h.scale[k] == 0.0)
      return fail(kScale + 8 * std::size_t(k), std::string(1, axis[k]) + " scale " + num(h.scale[k]) + " is not a nonzero finite number");
    if (!std::isfinite(h.offset[k]))
      return fail(kOffset + 8 * std::size_t(k), std::string(1, axis[k]) + " offset " + num(h.offset[k]) + " is not finite");
    // Then every int32 coordinate maps to a finite double: no point is ever dropped.
    if (!std::isfinite(std::abs(h.scale[k]) * 2147483648.0 + std::abs(h.offset[k])))
      return fail(kScale + 8 * std::size_t(k), std::string(1, axis[k]) + " scale " + num(h.scale[k]) + " and offset " +
                                                   num(h.offset[k]) + " overflow double coordinates");
  }
  return h;
}

// One pass over the records: positions, the intensity (every format has it) and, when
// kRgb, colour as 16-bit RGB scaled to 8 bits. Returns the bitwise OR of every colour value
// read, which tells 8-bit-stored RGB apart.
template <bool kRgb>
std::uint32_t read_points(const char* rec, const Header& h, PointCloud& c) {
  const std::size_t n = std::size_t(h.count), stride = h.record_length, rgb_at = kRgbAt[h.format];
  const double sx = h.scale[0], sy = h.scale[1], sz = h.scale[2], ox = h.offset[0], oy = h.offset[1], oz = h.offset[2];
  const double x0 = c.origin[0], y0 = c.origin[1], z0 = c.origin[2];
  float* X = c.x.data();
  float* Y = c.y.data();
  float* Z = c.z.data();
  float* I = c.intensity.data();
  Rgba8* C = c.color.data();
  std::uint32_t seen = 0;
  for (std::size_t i = 0; i < n; ++i, rec += stride) {
    X[i] = float(double(load<std::int32_t>(rec)) * sx + ox - x0);
    Y[i] = float(double(load<std::int32_t>(rec + 4)) * sy + oy - y0);
    Z[i] = float(double(load<std::int32_t>(rec + 8)) * sz + oz - z0);
    I[i] = float(load<std::uint16_t>(rec + kIntensityAt));
    if constexpr (kRgb) {
      const std::uint16_t r = load<std::uint16_t>(rec + rgb_at), g = load<std::uint16_t>(rec + rgb_at + 2),
                          b = load<std::uint16_t>(rec + rgb_at + 4);
      seen |= std::uint32_t(r | g | b);
      C[i] = pack_rgba(std::uint8_t(r >> 8), std::uint8_t(g >> 8), std::uint8_t(b >> 8));
    }
  }
  return seen;
}

}  // namespace

StatusOr<PointCloud> parse_las(std::span<const char> bytes, const std::string& name) {
  PX_ASSIGN_OR_RETURN(Header h, parse_header(bytes, name));
  const char* rec = bytes.data() + h.data_offset;
  const std::size_t n = std::size_t(h.count);  // backed by the file: checked in parse_header

  PointCloud c;
  // The origin is the first point; the header's scale and offset keep every coordinate finite.
  for (int k = 0; k < 3; ++k) c.origin[k] = double(load<std::int32_t>(rec + 4 * k)) * h.scale[k] + h.offset[k];
  c.x.resize(n);
  c.y.resize(n);
  c.z.resize(n);
  c.intensity.resize(n);
  c.up = Axis::Z;  // LAS coordinates are easting, northing, elevation
  if (kRgbAt[h.format] != 0) {
    c.color.resize(n);
    const std::uint32_t seen = read_points<true>(rec, h, c);
    // LAS colour is 16-bit, but many writers store 8-bit values unscaled: if no value
    // exceeds 255, the file is 8-bit and its values are used as they are.
    if (seen <= 255) {
      const std::size_t at = kRgbAt[h.format];
      for (std::size_t i = 0; i < n; ++i) {
        const char* p = rec + i * h.record_length + at;
        c.color[i] = pack_rgba(std::uint8_t(load<std::uint16_t>(p)), std::uint8_t(load<std::uint16_t>(p + 2)),
                               std::uint8_t(load<std::uint16_t>(p + 4)));
      }
    }
    c.has_file_color = true;  // the file has RGB (even if all black: scene/color.h ignores a constant one)
  } else {
    read_points<false>(rec, h, c);  // formats 0 and 1: no RGB; the intensity stays its own attribute
  }
  return c;
}

}  // namespace px
