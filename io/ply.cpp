#include "io/ply.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <string_view>
#include <vector>

#include "io/file_io.h"

namespace px {
namespace {

enum class Type { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

std::optional<Type> parse_type(std::string_view s) {
  if (s == "char" || s == "int8") return Type::Int8;
  if (s == "uchar" || s == "uint8") return Type::UInt8;
  if (s == "short" || s == "int16") return Type::Int16;
  if (s == "ushort" || s == "uint16") return Type::UInt16;
  if (s == "int" || s == "int32") return Type::Int32;
  if (s == "uint" || s == "uint32") return Type::UInt32;
  if (s == "float" || s == "float32") return Type::Float32;
  if (s == "double" || s == "float64") return Type::Float64;
  return std::nullopt;
}

int type_size(Type t) {
  switch (t) {
    case Type::Int8: case Type::UInt8: return 1;
    case Type::Int16: case Type::UInt16: return 2;
    case Type::Int32: case Type::UInt32: case Type::Float32: return 4;
    case Type::Float64: return 8;
  }
  return 0;
}

struct Property {
  std::string name;
  Type type = Type::Float32;
  bool is_list = false;
  Type count_type = Type::UInt8;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> props;
  int header_line = 0;
};

enum class Format { Ascii, BinaryLE, BinaryBE };

struct Header {
  Format format = Format::Ascii;
  std::vector<Element> elements;
  std::size_t body_offset = 0;  // first byte after end_header's line
  int body_line = 0;            // line number of the first body line (ASCII)
};

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> w;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
    if (j > i) w.push_back(line.substr(i, j - i));
    i = j;
  }
  return w;
}

StatusOr<Header> parse_header(std::span<const char> bytes, const std::string& name) {
  Header h;
  std::size_t pos = 0;
  int line_no = 0;
  bool saw_format = false;
  auto fail = [&](const std::string& what) { return Status::error(name + ": line " + std::to_string(line_no) + ": " + what); };
  for (;;) {
    if (pos >= bytes.size())
      return line_no == 0 ? Status::error(name + ": empty file, not a PLY file")
                          : Status::error(name + ": header has no end_header (file truncated?)");
    const char* begin = bytes.data() + pos;
    const void* nl = std::memchr(begin, '\n', bytes.size() - pos);
    if (!nl) return Status::error(name + ": header has no end_header (file truncated?)");
    std::string_view line(begin, std::size_t(static_cast<const char*>(nl) - begin));
    pos += line.size() + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line_no == 1) {
      if (line != "ply") return Status::error(name + ": not a PLY file (does not start with \"ply\")");
      continue;
    }
    const auto w = split_words(line);
    if (w.empty()) continue;
    if (w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "format") {
      if (w.size() != 3) return fail("malformed format line");
      if (w[1] == "ascii") h.format = Format::Ascii;
      else if (w[1] == "binary_little_endian") h.format = Format::BinaryLE;
      else if (w[1] == "binary_big_endian") h.format = Format::BinaryBE;
      else return fail("unknown format \"" + std::string(w[1]) + "\"");
      saw_format = true;
    } else if (w[0] == "element") {
      if (w.size() != 3) return fail("malformed element line");
      Element e;
      e.name = std::string(w[1]);
      e.header_line = line_no;
      auto [p, ec] = std::from_chars(w[2].data(), w[2].data() + w[2].size(), e.count);
      if (ec != std::errc() || p != w[2].data() + w[2].size()) return fail("element count \"" + std::string(w[2]) + "\" is not a number");
      h.elements.push_back(std::move(e));
    } else if (w[0] == "property") {
      if (h.elements.empty()) return fail("property before any element");
      Property p;
      if (w.size() == 5 && w[1] == "list") {
        auto ct = parse_type(w[2]), it = parse_type(w[3]);
        if (!ct || !it) return fail("unknown property type in \"" + std::string(line) + "\"");
        if (*ct == Type::Float32 || *ct == Type::Float64) return fail("list count type must be an integer");
        p.is_list = true;
        p.count_type = *ct;
        p.type = *it;
        p.name = std::string(w[4]);
      } else if (w.size() == 3) {
        auto t = parse_type(w[1]);
        if (!t) return fail("unknown property type \"" + std::string(w[1]) + "\"");
        p.type = *t;
        p.name = std::string(w[2]);
      } else {
        return fail("malformed property line");
      }
      h.elements.back().props.push_back(std::move(p));
    } else if (w[0] == "end_header") {
      if (!saw_format) return fail("end_header before any format line");
      h.body_offset = pos;
      h.body_line = line_no + 1;
      return h;
    } else {
      return fail("unexpected header keyword \"" + std::string(w[0]) + "\"");
    }
  }
}

template <typename T>
T load(const char* p, bool swap) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  if (swap) {
    if constexpr (sizeof(T) == 2) { auto u = std::bit_cast<std::uint16_t>(v); u = std::uint16_t((u >> 8) | (u << 8)); v = std::bit_cast<T>(u); }
    if constexpr (sizeof(T) == 4) v = std::bit_cast<T>(__builtin_bswap32(std::bit_cast<std::uint32_t>(v)));
    if constexpr (sizeof(T) == 8) v = std::bit_cast<T>(__builtin_bswap64(std::bit_cast<std::uint64_t>(v)));
  }
  return v;
}

double load_value(const char* p, Type t, bool swap) {
  switch (t) {
    case Type::Int8: return double(load<std::int8_t>(p, false));
    case Type::UInt8: return double(load<std::uint8_t>(p, false));
    case Type::Int16: return double(load<std::int16_t>(p, swap));
    case Type::UInt16: return double(load<std::uint16_t>(p, swap));
    case Type::Int32: return double(load<std::int32_t>(p, swap));
    case Type::UInt32: return double(load<std::uint32_t>(p, swap));
    case Type::Float32: return double(load<float>(p, swap));
    case Type::Float64: return load<double>(p, swap);
  }
  return 0.0;
}

// Colour channel to 8 bits: uchar as is, ushort scaled, float/double in [0, 1].
std::uint8_t to_channel(double v, Type t) {
  double c;
  switch (t) {
    case Type::Float32: case Type::Float64: c = v * 255.0; break;
    case Type::UInt16: case Type::Int16: c = v / 257.0; break;
    case Type::Int32: case Type::UInt32: c = v > 255.0 ? v / 257.0 : v; break;
    default: c = v; break;
  }
  if (!(c > 0.0)) return 0;
  return c >= 255.0 ? 255 : std::uint8_t(std::lround(c));
}

// Where the vertex element keeps what we need.
struct VertexLayout {
  int x = -1, y = -1, z = -1, r = -1, g = -1, b = -1;  // property indices
  int intensity = -1;                                   // "intensity" or "scalar_intensity", any case
};

bool is_intensity(std::string_view n) {
  auto iequal = [](std::string_view a, std::string_view b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char p, char q) {
             return (p >= 'A' && p <= 'Z' ? char(p - 'A' + 'a') : p) == q;
           });
  };
  return iequal(n, "intensity") || iequal(n, "scalar_intensity");
}

std::optional<VertexLayout> find_layout(const Element& e) {
  VertexLayout l;
  for (int i = 0; i < int(e.props.size()); ++i) {
    const std::string& n = e.props[i].name;
    if (e.props[i].is_list) continue;
    if (n == "x") l.x = i;
    else if (n == "y") l.y = i;
    else if (n == "z") l.z = i;
    else if (n == "red" || n == "r" || n == "diffuse_red") l.r = i;
    else if (n == "green" || n == "g" || n == "diffuse_green") l.g = i;
    else if (n == "blue" || n == "b" || n == "diffuse_blue") l.b = i;
    else if (l.intensity < 0 && is_intensity(n)) l.intensity = i;
  }
  if (l.x < 0 || l.y < 0 || l.z < 0) return std::nullopt;
  if (l.r < 0 || l.g < 0 || l.b < 0) l.r = l.g = l.b = -1;
  return l;
}

// Told now and then how far the parse has got (ConsumedFn and points_read in ply.h); cheap when empty.
class ParseProgress {
 public:
  ParseProgress(const char* base, const ConsumedFn& fn, const Progress* points = nullptr)
      : base_(base), fn_(fn), points_(points) {}
  void at(const char* p) const { if (fn_) fn_(std::size_t(p - base_)); }
  void vertices(std::size_t done, std::size_t total) const { if (points_ && *points_) (*points_)(done, total); }
 private:
  const char* base_;
  const ConsumedFn& fn_;
  const Progress* points_;
};

constexpr std::size_t kChunkRows = 1 << 16;  // rows between ParseProgress reports

// Collects points, keeping offsets from the first finite point in float; drops (and counts)
// those whose offsets are not finite floats.
class PointSink {
 public:
  PointSink(PointCloud& c, bool color, bool intensity) : cloud_(c), color_(color), intensity_(intensity) {}
  void add(double x, double y, double z, Rgba8 col, double intensity) {
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) { ++cloud_.dropped; return; }
    if (!have_origin_) { cloud_.origin = {x, y, z}; have_origin_ = true; }
    const float fx = float(x - cloud_.origin[0]), fy = float(y - cloud_.origin[1]), fz = float(z - cloud_.origin[2]);
    // Finite, but beyond float range from the origin (3e38 m): stored it would be an infinity.
    if (!std::isfinite(fx) || !std::isfinite(fy) || !std::isfinite(fz)) { ++cloud_.dropped; return; }
    cloud_.push(fx, fy, fz);
    if (color_) cloud_.color.push_back(col);
    if (intensity_) cloud_.intensity.push_back(float(intensity));
  }
 private:
  PointCloud& cloud_;
  bool color_, intensity_;
  bool have_origin_ = false;
};

float load_f32(const char* p) {
  float v;
  std::memcpy(&v, p, sizeof v);  // one unaligned load
  return v;
}

// The layout nearly every writer uses: float x, y, z (and uchar red, green, blue) at any
// offsets in the row, in the host's byte order. The same results as PointSink (double
// subtraction of the origin, one rounding, non-finite offsets dropped), with no per-value
// type dispatch or per-point capacity checks. count rows of stride bytes are known to exist.
template <bool kColor>
void read_float_rows(const char* row, std::size_t count, std::size_t stride, const std::size_t (&off)[6], PointCloud& c,
                     const ParseProgress& progress) {
  reserve_points(c, count, kColor);  // the caller checked count against the bytes
  c.x.resize(count);                 // shrunk to what is kept below
  c.y.resize(count);
  c.z.resize(count);
  if constexpr (kColor) c.color.resize(count);
  float* X = c.x.data();
  float* Y = c.y.data();
  float* Z = c.z.data();
  Rgba8* C = kColor ? c.color.data() : nullptr;
  std::size_t i = 0;
  for (const char* r = row; i < count; ++i, r += stride) {  // the origin: the first finite point
    const double x = load_f32(r + off[0]), y = load_f32(r + off[1]), z = load_f32(r + off[2]);
    if (std::isfinite(x) && std::isfinite(y) && std::isfinite(z)) { c.origin = {x, y, z}; break; }
  }
  const double ox = c.origin[0], oy = c.origin[1], oz = c.origin[2];
  std::size_t kept = 0;
  row += i * stride;
  while (i < count) {
    const std::size_t end = std::min(count, i + kChunkRows);
    for (; i < end; ++i, row += stride) {
      const float x = load_f32(row + off[0]), y = load_f32(row + off[1]), z = load_f32(row + off[2]);
      // Written whatever it is, kept (kept advances) only when finite: no branch to mispredict.
      // A NaN or infinite input gives a non-finite offset, as does one beyond float range.
      const float fx = float(double(x) - ox), fy = float(double(y) - oy), fz = float(double(z) - oz);
      X[kept] = fx;
      Y[kept] = fy;
      Z[kept] = fz;
      if constexpr (kColor)
        C[kept] = pack_rgba(std::uint8_t(row[off[3]]), std::uint8_t(row[off[4]]), std::uint8_t(row[off[5]]));
      kept += std::size_t(int(std::isfinite(fx)) & int(std::isfinite(fy)) & int(std::isfinite(fz)));
    }
    progress.at(row);
    progress.vertices(i, count);
  }
  c.dropped = count - kept;
  c.x.resize(kept);
  c.y.resize(kept);
  c.z.resize(kept);
  if constexpr (kColor) c.color.resize(kept);
}

class BinaryReader {
 public:
  BinaryReader(std::span<const char> b, std::size_t pos, bool swap, const std::string& name, const ParseProgress& progress)
      : b_(b), pos_(pos), swap_(swap), name_(name), progress_(progress) {}

  // Skips one whole element's data (lists make its size data-dependent).
  Status skip(const Element& e) {
    std::size_t fixed = 0;
    bool lists = false;
    for (const auto& p : e.props) { if (p.is_list) lists = true; else fixed += std::size_t(type_size(p.type)); }
    if (!lists) {
      PX_RETURN_IF_ERROR(check_rows(e, fixed));
      pos_ += std::size_t(e.count) * fixed;
      return ok_status();
    }
    PX_RETURN_IF_ERROR(check_rows(e, 1));
    for (std::uint64_t i = 0; i < e.count; ++i) {
      for (const auto& p : e.props) {
        if (!p.is_list) { PX_RETURN_IF_ERROR(need(std::size_t(type_size(p.type)), e, i)); pos_ += std::size_t(type_size(p.type)); continue; }
        PX_RETURN_IF_ERROR(need(std::size_t(type_size(p.count_type)), e, i));
        const double n = load_value(b_.data() + pos_, p.count_type, swap_);
        pos_ += std::size_t(type_size(p.count_type));
        if (n < 0) return Status::error(name_ + ": byte " + std::to_string(pos_) + ": negative list length in " + e.name + " " + std::to_string(i));
        const std::size_t bytes = std::size_t(n) * std::size_t(type_size(p.type));
        PX_RETURN_IF_ERROR(need(bytes, e, i));
        pos_ += bytes;
      }
      if (i % kChunkRows == 0) progress_.at(b_.data() + pos_);
    }
    return ok_status();
  }

  std::size_t position() const { return pos_; }

  Status read_vertices(const Element& e, const VertexLayout& l, PointCloud& cloud) {
    std::vector<std::size_t> offset(e.props.size());
    std::size_t stride = 0;
    for (std::size_t i = 0; i < e.props.size(); ++i) {
      if (e.props[i].is_list) return Status::error(name_ + ": vertex property \"" + e.props[i].name + "\" is a list; not supported in binary vertices");
      offset[i] = stride;
      stride += std::size_t(type_size(e.props[i].type));
    }
    PX_RETURN_IF_ERROR(check_rows(e, stride));  // from here count rows of stride bytes exist
    const std::size_t count = std::size_t(e.count);
    const auto& P = e.props;
    const bool color = l.r >= 0, intensity = l.intensity >= 0;
    auto is = [&](int k, Type t) { return P[std::size_t(k)].type == t; };
    if (!swap_ && !intensity && is(l.x, Type::Float32) && is(l.y, Type::Float32) && is(l.z, Type::Float32) &&
        (!color || (is(l.r, Type::UInt8) && is(l.g, Type::UInt8) && is(l.b, Type::UInt8)))) {
      const std::size_t off[6] = {offset[std::size_t(l.x)], offset[std::size_t(l.y)], offset[std::size_t(l.z)],
                                  color ? offset[std::size_t(l.r)] : 0, color ? offset[std::size_t(l.g)] : 0,
                                  color ? offset[std::size_t(l.b)] : 0};
      if (color) read_float_rows<true>(b_.data() + pos_, count, stride, off, cloud, progress_);
      else read_float_rows<false>(b_.data() + pos_, count, stride, off, cloud, progress_);
      pos_ += count * stride;
      return ok_status();
    }
    reserve_points(cloud, count, color);
    if (intensity) cloud.intensity.reserve(count);
    PointSink sink(cloud, color, intensity);
    for (std::uint64_t i = 0; i < count; ++i, pos_ += stride) {
      const char* row = b_.data() + pos_;
      Rgba8 c = 0;
      if (color)
        c = pack_rgba(to_channel(load_value(row + offset[l.r], P[l.r].type, swap_), P[l.r].type),
                      to_channel(load_value(row + offset[l.g], P[l.g].type, swap_), P[l.g].type),
                      to_channel(load_value(row + offset[l.b], P[l.b].type, swap_), P[l.b].type));
      sink.add(load_value(row + offset[l.x], P[l.x].type, swap_), load_value(row + offset[l.y], P[l.y].type, swap_),
               load_value(row + offset[l.z], P[l.z].type, swap_), c,
               intensity ? load_value(row + offset[l.intensity], P[l.intensity].type, swap_) : 0.0);
      if (i % kChunkRows == 0) {
        progress_.at(row);
        progress_.vertices(i, count);
      }
    }
    progress_.vertices(count, count);
    return ok_status();
  }

 private:
  // count rows of at least row_bytes each must fit in what remains.
  Status check_rows(const Element& e, std::size_t row_bytes) {
    const std::size_t remain = b_.size() - pos_;
    if (row_bytes > 0 && e.count > remain / row_bytes)
      return Status::error(name_ + ": byte " + std::to_string(pos_) + ": element \"" + e.name + "\" declares " +
                           std::to_string(e.count) + " entries of " + std::to_string(row_bytes) + " bytes but only " +
                           std::to_string(remain) + " bytes remain (file truncated?)");
    return ok_status();
  }
  Status need(std::size_t n, const Element& e, std::uint64_t i) {
    if (n > b_.size() - pos_)
      return Status::error(name_ + ": byte " + std::to_string(pos_) + ": file ends inside " + e.name + " " + std::to_string(i) + " (truncated)");
    return ok_status();
  }

  std::span<const char> b_;
  std::size_t pos_;
  bool swap_;
  const std::string& name_;
  const ParseProgress& progress_;
};

// isspace() of the "C" locale, inline.
bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }

// Decimal numbers as most writers print them ("-0.0503644", "12", "1.5e-3"), converted exactly
// as std::from_chars would: at most 19 digits (an exact integer m <= 2^53) and a power of ten
// within 1e22 (exact in a double), so m * 10^e or m / 10^-e is one correctly rounded IEEE
// operation (Clinger's fast path). Anything else (more digits, big exponents, nan, inf, a
// leading '+', malformed text) returns nullptr and goes to std::from_chars.
const char* scan_simple_number(const char* p, const char* end, double& v) {
  static constexpr double kPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                      1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  const bool negative = p < end && *p == '-';
  p += negative;
  std::uint64_t m = 0;
  int digits = 0, fraction = 0;
  for (; p < end && unsigned(*p - '0') < 10; ++p, ++digits) m = m * 10 + unsigned(*p - '0');
  if (p < end && *p == '.') {
    for (++p; p < end && unsigned(*p - '0') < 10; ++p, ++digits, ++fraction) m = m * 10 + unsigned(*p - '0');
  }
  if (digits == 0 || digits > 19) return nullptr;  // no digits; or m may have overflowed
  int exponent = 0;
  if (p < end && (*p == 'e' || *p == 'E')) {
    const char* q = p + 1;
    const bool negative_exp = q < end && *q == '-';
    if (q < end && (*q == '-' || *q == '+')) ++q;
    if (q == end || unsigned(*q - '0') >= 10) return nullptr;  // "1e": let from_chars decide
    for (; q < end && unsigned(*q - '0') < 10; ++q)
      if (exponent < 1000) exponent = exponent * 10 + (*q - '0');
    if (negative_exp) exponent = -exponent;
    p = q;
  }
  const int e10 = exponent - fraction;
  double d;
  if (m == 0) d = 0.0;
  else if (m > (std::uint64_t(1) << 53) || e10 < -22 || e10 > 22) return nullptr;
  else d = e10 < 0 ? double(m) / kPow10[-e10] : double(m) * kPow10[e10];
  v = negative ? -d : d;
  return p;
}

class AsciiReader {
 public:
  AsciiReader(std::span<const char> b, std::size_t pos, int line, const std::string& name, const ParseProgress& progress)
      : p_(b.data() + pos), end_(b.data() + b.size()), line_(line), name_(name), progress_(progress) {}

  // cloud, when given, is reserved for the element's entries once the bytes can back them.
  Status read_element(const Element& e, const VertexLayout* l, PointSink* sink, PointCloud* cloud = nullptr) {
    // Every value takes at least two bytes (a digit and a separator); an entry with no
    // properties at least one (its line end).
    const std::size_t min_bytes = std::max<std::size_t>(1, 2 * e.props.size());
    const std::size_t remain = std::size_t(end_ - p_);
    if (e.count > (remain + 1) / min_bytes)
      return Status::error(name_ + ": line " + std::to_string(line_) + ": element \"" + e.name + "\" declares " +
                           std::to_string(e.count) + " entries but only " + std::to_string(remain) +
                           " bytes remain (file truncated?)");
    if (cloud) {
      reserve_points(*cloud, std::size_t(e.count), l->r >= 0);
      if (l->intensity >= 0) cloud->intensity.reserve(std::size_t(e.count));
    }
    std::vector<double> row(e.props.size());
    for (std::uint64_t i = 0; i < e.count; ++i) {
      for (std::size_t k = 0; k < e.props.size(); ++k) {
        double v;
        if (!number(v)) return not_a_number(v, e, i);
        if (!e.props[k].is_list) { row[k] = v; continue; }
        // Each listed value takes two bytes or more; checking before the cast keeps inf and 1e300 out of it.
        if (!(v >= 0) || v != std::floor(v)) return fail("list length is not a non-negative integer in " + e.name + " " + std::to_string(i));
        if (v > double(end_ - p_) / 2) return fail("list length in " + e.name + " " + std::to_string(i) + " exceeds the bytes that remain (file truncated?)");
        for (std::uint64_t t = 0; t < std::uint64_t(v); ++t) {
          double ignored;
          if (!number(ignored)) return not_a_number(ignored, e, i);
        }
      }
      if (sink) {
        Rgba8 c = 0;
        if (l->r >= 0)
          c = pack_rgba(to_channel(row[l->r], e.props[l->r].type), to_channel(row[l->g], e.props[l->g].type),
                        to_channel(row[l->b], e.props[l->b].type));
        sink->add(row[l->x], row[l->y], row[l->z], c, l->intensity >= 0 ? row[l->intensity] : 0.0);
        if (i % kChunkRows == 0) progress_.vertices(std::size_t(i), std::size_t(e.count));
      }
      if (i % kChunkRows == 0) progress_.at(p_);
    }
    return ok_status();
  }

  // After an element's last entry: the rest of its line is blank and ends with a line end
  // (without one, the last number may have been cut short).
  Status line_end(const Element& e) {
    while (p_ < end_ && (*p_ == ' ' || *p_ == '\t' || *p_ == '\r')) ++p_;
    if (p_ < end_ && *p_ == '\n') return ok_status();
    if (p_ >= end_)
      return fail("file ends inside " + e.name + " " + std::to_string(e.count - 1) + " of " + std::to_string(e.count) +
                  " (no line end: truncated)");
    return fail("garbage after " + e.name + " " + std::to_string(e.count - 1));
  }

  // An element that is not read: its e.count entries, one a line, must all be there.
  Status count_lines(const Element& e) {
    if (p_ < end_ && *p_ == '\n') { ++p_; ++line_; }  // the end of the line before
    for (std::uint64_t i = 0; i < e.count; ++i) {
      const void* nl = std::memchr(p_, '\n', std::size_t(end_ - p_));
      if (!nl)
        return fail("file ends inside " + e.name + " " + std::to_string(i) + " of " + std::to_string(e.count) + " (truncated)");
      p_ = static_cast<const char*>(nl) + 1;
      ++line_;
      if (i % kChunkRows == 0) progress_.at(p_);
    }
    return ok_status();
  }

 private:
  Status fail(const std::string& what) { return Status::error(name_ + ": line " + std::to_string(line_) + ": " + what); }

  // The next number, by the fast scanner when it can, else std::from_chars. False when the
  // text there is not a number: not_a_number() then says why.
  bool number(double& v) {
    while (p_ < end_ && (*p_ == ' ' || *p_ == '\t' || *p_ == '\r' || *p_ == '\n')) {
      line_ += *p_ == '\n';
      ++p_;
    }
    if (p_ >= end_) return false;
    if (const char* q = scan_simple_number(p_, end_, v); q && (q == end_ || is_space(*q))) {
      p_ = q;
      return true;
    }
    const char* s = p_ + (*p_ == '+');  // from_chars takes no leading '+'
    auto [q, ec] = std::from_chars(s, end_, v);
    if (ec == std::errc::result_out_of_range) v = std::numeric_limits<double>::infinity();  // dropped by the sink
    else if (ec != std::errc() || q == s) return false;
    if (q < end_ && !is_space(*q)) return false;
    p_ = q;
    return true;
  }

  // Why number() failed at p_ (which it left at the start of the text).
  Status not_a_number(double& v, const Element& e, std::uint64_t i) {
    if (p_ >= end_) return fail("file ends inside " + e.name + " " + std::to_string(i) + " of " + std::to_string(e.count) + " (truncated)");
    const char* s = p_ + (*p_ == '+');
    auto [q, ec] = std::from_chars(s, end_, v);
    if (ec != std::errc() && ec != std::errc::result_out_of_range) {
      const char* t = p_;
      while (t < end_ && t - p_ < 20 && !is_space(*t)) ++t;
      return fail("\"" + std::string(p_, t) + "\" is not a number (in " + e.name + " " + std::to_string(i) + ")");
    }
    return fail("garbage after a number in " + e.name + " " + std::to_string(i));
  }

  const char* p_;
  const char* end_;
  int line_;
  const std::string& name_;
  const ParseProgress& progress_;
};

// The header's vertex element and where its x, y, z (and colour, intensity) are; errors: none,
// no coordinates, no points.
struct VertexElement {
  const Element* element = nullptr;
  VertexLayout layout;
};
StatusOr<VertexElement> vertex_element(const Header& h, const std::string& name) {
  const Element* vertex = nullptr;
  for (const auto& e : h.elements) if (e.name == "vertex") { vertex = &e; break; }
  if (!vertex) return Status::error(name + ": no \"vertex\" element in the header");
  const std::optional<VertexLayout> layout = find_layout(*vertex);
  if (!layout) return Status::error(name + ": line " + std::to_string(vertex->header_line) + ": vertex element lacks an x, y or z property");
  if (vertex->count == 0) return Status::error(name + ": the file has zero points");
  return VertexElement{vertex, *layout};
}

}  // namespace

StatusOr<PointCloud> parse_ply(std::span<const char> bytes, const std::string& name, const ConsumedFn& consumed,
                               const Progress& points_read) {
  PX_ASSIGN_OR_RETURN(Header h, parse_header(bytes, name));
  PX_ASSIGN_OR_RETURN(const VertexElement v, vertex_element(h, name));
  const Element* vertex = v.element;
  const VertexLayout* layout = &v.layout;

  PointCloud cloud;
  const ParseProgress progress(bytes.data(), consumed, &points_read);
  if (h.format == Format::Ascii) {
    PointSink sink(cloud, layout->r >= 0, layout->intensity >= 0);
    AsciiReader r(bytes, h.body_offset, h.body_line, name, progress);
    // A truncated body is an error: the vertex element is parsed, its last entry must end its
    // line, and each later element (faces, ...), not needed, must still be there: one line an
    // entry, counted (not parsed).
    bool vertex_done = false;
    for (const auto& e : h.elements) {
      const bool is_vertex = &e == vertex;
      if (vertex_done) { PX_RETURN_IF_ERROR(r.count_lines(e)); continue; }
      PX_RETURN_IF_ERROR(r.read_element(e, is_vertex ? &*layout : nullptr, is_vertex ? &sink : nullptr,
                                        is_vertex ? &cloud : nullptr));
      if (is_vertex) {
        PX_RETURN_IF_ERROR(r.line_end(e));
        vertex_done = true;
      }
    }
  } else {
    const bool swap = (h.format == Format::BinaryBE) == (std::endian::native == std::endian::little);
    BinaryReader r(bytes, h.body_offset, swap, name, progress);
    // A truncated body is an error: elements after the vertices (faces, ...), not needed,
    // are skipped over, and must be there whole too.
    for (const auto& e : h.elements) {
      if (&e != vertex) { PX_RETURN_IF_ERROR(r.skip(e)); continue; }
      // read_vertices checks count * stride against the remaining bytes before reserving.
      PX_RETURN_IF_ERROR(r.read_vertices(e, *layout, cloud));
    }
  }
  if (cloud.size() == 0)
    return Status::error(name + ": all " + std::to_string(cloud.dropped) + " points have NaN or infinite coordinates");
  cloud.has_file_color = layout->r >= 0;
  return cloud;
}

StatusOr<PointCloud> read_ply(const std::string& path) {
  PX_ASSIGN_OR_RETURN(MappedFile file, MappedFile::open(path));
  StatusOr<PointCloud> cloud = parse_ply(file.bytes(), path, [&](std::size_t offset) { file.release_before(offset); });
  PX_RETURN_IF_ERROR(file.intact());
  return cloud;
}

Status read_ply_blocks(const std::string& path, std::size_t block_points, const PlyBlockFn& block,
                       std::size_t* total_points) {
  PX_ASSERT(block_points > 0);
  PX_ASSIGN_OR_RETURN(MappedFile file, MappedFile::open(path));
  const std::span<const char> bytes = file.bytes();
  PX_ASSIGN_OR_RETURN(Header h, parse_header(bytes, path));
  if (h.format == Format::Ascii) return Status::error(path + ": an ASCII PLY; reading in blocks takes binary PLY (parallax convert makes one)");
  PX_ASSIGN_OR_RETURN(const VertexElement v, vertex_element(h, path));
  const Element* vertex = v.element;
  const VertexLayout* layout = &v.layout;
  if (total_points) *total_points = std::size_t(vertex->count);
  const bool swap = (h.format == Format::BinaryBE) == (std::endian::native == std::endian::little);
  const ConsumedFn release = [&](std::size_t offset) { file.release_before(offset); };
  const ParseProgress progress(bytes.data(), release);
  BinaryReader skipper(bytes, h.body_offset, swap, path, progress);
  for (const auto& e : h.elements) {  // the elements before the vertices, skipped
    if (&e == vertex) break;
    PX_RETURN_IF_ERROR(skipper.skip(e));
  }
  std::size_t pos = skipper.position();
  for (std::uint64_t done = 0; done < vertex->count;) {
    Element part = *vertex;
    part.count = std::min<std::uint64_t>(block_points, vertex->count - done);
    BinaryReader r(bytes, pos, swap, path, progress);
    PointCloud cloud;
    const Status read = r.read_vertices(part, *layout, cloud);
    PX_RETURN_IF_ERROR(file.intact());  // a block is handed on only when the file was whole as it was read
    PX_RETURN_IF_ERROR(read);
    cloud.has_file_color = layout->r >= 0;
    PX_RETURN_IF_ERROR(block(cloud));
    done += part.count;
    pos = r.position();
    file.release_before(pos);
  }
  return file.intact();
}

PositionPrecision position_precision(const PointCloud& cloud, double resolution) {
  PositionPrecision p;
  float largest = 0.0f;  // |offset|
  const std::vector<float>* axes[3] = {&cloud.x, &cloud.y, &cloud.z};
  for (int k = 0; k < 3; ++k)
    for (float v : *axes[k]) {
      largest = std::max(largest, std::abs(v));
      const double w = cloud.origin[k] + double(v);
      p.float32_error = std::max(p.float32_error, std::abs(double(float(w)) - w));
    }
  p.resolution = resolution > 0 ? resolution : double(std::nextafter(largest, std::numeric_limits<float>::infinity()) - largest);
  return p;
}

Status write_ply(const std::string& path, const PointCloud& cloud, double resolution) {
  const bool color = cloud.color.size() == cloud.size();
  const bool intensity = cloud.intensity.size() == cloud.size() && cloud.size() > 0;
  const bool as_float = position_precision(cloud, resolution).float32_holds();
  const std::size_t xyz_bytes = as_float ? 12 : 24;
  return write_file_atomic(path, [&](std::FILE* f) -> Status {
    const std::string type = as_float ? "float" : "double";
    std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by parallax\nelement vertex " +
                         std::to_string(cloud.size()) + "\nproperty " + type + " x\nproperty " + type + " y\nproperty " + type + " z\n";
    if (color) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    if (intensity) header += "property float intensity\n";
    header += "end_header\n";
    std::fwrite(header.data(), 1, header.size(), f);
    std::vector<char> row(xyz_bytes + (color ? 3 : 0) + (intensity ? 4 : 0));
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const double w[3] = {cloud.origin[0] + cloud.x[i], cloud.origin[1] + cloud.y[i], cloud.origin[2] + cloud.z[i]};
      if (as_float) {
        const float p[3] = {float(w[0]), float(w[1]), float(w[2])};
        std::memcpy(row.data(), p, 12);  // x86/ARM are little-endian; asserted below
      } else {
        std::memcpy(row.data(), w, 24);
      }
      char* rest = row.data() + xyz_bytes;
      if (color) { rest[0] = char(red(cloud.color[i])); rest[1] = char(green(cloud.color[i])); rest[2] = char(blue(cloud.color[i])); rest += 3; }
      if (intensity) std::memcpy(rest, &cloud.intensity[i], 4);
      std::fwrite(row.data(), 1, row.size(), f);
    }
    static_assert(std::endian::native == std::endian::little, "write_ply assumes a little-endian host");
    return ok_status();
  });
}

}  // namespace px
