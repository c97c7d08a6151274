#include "ply.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <string_view>
#include <vector>

#include "file_io.h"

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
};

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
  }
  if (l.x < 0 || l.y < 0 || l.z < 0) return std::nullopt;
  if (l.r < 0 || l.g < 0 || l.b < 0) l.r = l.g = l.b = -1;
  return l;
}

// Collects points, keeping offsets from the first finite point in float.
class PointSink {
 public:
  PointSink(PointCloud& c, bool color) : cloud_(c), color_(color) {}
  void add(double x, double y, double z, Rgba8 col) {
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) { ++cloud_.dropped; return; }
    if (!have_origin_) { cloud_.origin = {x, y, z}; have_origin_ = true; }
    cloud_.push(float(x - cloud_.origin[0]), float(y - cloud_.origin[1]), float(z - cloud_.origin[2]));
    if (color_) cloud_.color.push_back(col);
  }
 private:
  PointCloud& cloud_;
  bool color_;
  bool have_origin_ = false;
};

class BinaryReader {
 public:
  BinaryReader(std::span<const char> b, std::size_t pos, bool swap, const std::string& name)
      : b_(b), pos_(pos), swap_(swap), name_(name) {}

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
    }
    return ok_status();
  }

  Status read_vertices(const Element& e, const VertexLayout& l, PointSink& sink) {
    std::vector<std::size_t> offset(e.props.size());
    std::size_t stride = 0;
    for (std::size_t i = 0; i < e.props.size(); ++i) {
      if (e.props[i].is_list) return Status::error(name_ + ": vertex property \"" + e.props[i].name + "\" is a list; not supported in binary vertices");
      offset[i] = stride;
      stride += std::size_t(type_size(e.props[i].type));
    }
    PX_RETURN_IF_ERROR(check_rows(e, stride));
    const auto& P = e.props;
    for (std::uint64_t i = 0; i < e.count; ++i, pos_ += stride) {
      const char* row = b_.data() + pos_;
      Rgba8 c = 0;
      if (l.r >= 0)
        c = pack_rgba(to_channel(load_value(row + offset[l.r], P[l.r].type, swap_), P[l.r].type),
                      to_channel(load_value(row + offset[l.g], P[l.g].type, swap_), P[l.g].type),
                      to_channel(load_value(row + offset[l.b], P[l.b].type, swap_), P[l.b].type));
      sink.add(load_value(row + offset[l.x], P[l.x].type, swap_), load_value(row + offset[l.y], P[l.y].type, swap_),
               load_value(row + offset[l.z], P[l.z].type, swap_), c);
    }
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
};

class AsciiReader {
 public:
  AsciiReader(std::span<const char> b, std::size_t pos, int line, const std::string& name)
      : p_(b.data() + pos), end_(b.data() + b.size()), line_(line), name_(name) {}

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
      cloud->reserve(std::size_t(e.count));
      if (l->r >= 0) cloud->color.reserve(std::size_t(e.count));
    }
    std::vector<double> row(e.props.size());
    for (std::uint64_t i = 0; i < e.count; ++i) {
      for (std::size_t k = 0; k < e.props.size(); ++k) {
        double v;
        PX_RETURN_IF_ERROR(number(v, e, i));
        if (!e.props[k].is_list) { row[k] = v; continue; }
        // Each listed value takes two bytes or more; checking before the cast keeps inf and 1e300 out of it.
        if (!(v >= 0) || v != std::floor(v)) return fail("list length is not a non-negative integer in " + e.name + " " + std::to_string(i));
        if (v > double(end_ - p_) / 2) return fail("list length in " + e.name + " " + std::to_string(i) + " exceeds the bytes that remain (file truncated?)");
        for (std::uint64_t t = 0; t < std::uint64_t(v); ++t) { double ignored; PX_RETURN_IF_ERROR(number(ignored, e, i)); }
      }
      if (sink) {
        Rgba8 c = 0;
        if (l->r >= 0)
          c = pack_rgba(to_channel(row[l->r], e.props[l->r].type), to_channel(row[l->g], e.props[l->g].type),
                        to_channel(row[l->b], e.props[l->b].type));
        sink->add(row[l->x], row[l->y], row[l->z], c);
      }
    }
    return ok_status();
  }

 private:
  Status fail(const std::string& what) { return Status::error(name_ + ": line " + std::to_string(line_) + ": " + what); }

  Status number(double& v, const Element& e, std::uint64_t i) {
    while (p_ < end_ && (*p_ == ' ' || *p_ == '\t' || *p_ == '\r' || *p_ == '\n')) {
      if (*p_ == '\n') ++line_;
      ++p_;
    }
    if (p_ >= end_) return fail("file ends inside " + e.name + " " + std::to_string(i) + " of " + std::to_string(e.count) + " (truncated)");
    const char* start = p_;
    if (*p_ == '+') ++p_;  // from_chars takes no leading '+'
    auto [q, ec] = std::from_chars(p_, end_, v);
    if (ec == std::errc::result_out_of_range) {
      v = std::numeric_limits<double>::infinity();  // counted as dropped by the sink
    } else if (ec != std::errc()) {
      const char* t = start;
      while (t < end_ && t - start < 20 && !std::isspace(static_cast<unsigned char>(*t))) ++t;
      return fail("\"" + std::string(start, t) + "\" is not a number (in " + e.name + " " + std::to_string(i) + ")");
    }
    if (start[0] == '+' && ec == std::errc() && q == p_) return fail("lone '+' is not a number");
    p_ = q;
    if (p_ < end_ && !std::isspace(static_cast<unsigned char>(*p_)))
      return fail("garbage after a number in " + e.name + " " + std::to_string(i));
    return ok_status();
  }

  const char* p_;
  const char* end_;
  int line_;
  const std::string& name_;
};

}  // namespace

StatusOr<PointCloud> parse_ply(std::span<const char> bytes, const std::string& name) {
  PX_ASSIGN_OR_RETURN(Header h, parse_header(bytes, name));
  const Element* vertex = nullptr;
  for (const auto& e : h.elements) if (e.name == "vertex") { vertex = &e; break; }
  if (!vertex) return Status::error(name + ": no \"vertex\" element in the header");
  auto layout = find_layout(*vertex);
  if (!layout) return Status::error(name + ": line " + std::to_string(vertex->header_line) + ": vertex element lacks an x, y or z property");
  if (vertex->count == 0) return Status::error(name + ": the file has zero points");

  PointCloud cloud;
  PointSink sink(cloud, layout->r >= 0);
  if (h.format == Format::Ascii) {
    AsciiReader r(bytes, h.body_offset, h.body_line, name);
    for (const auto& e : h.elements) {
      const bool is_vertex = &e == vertex;
      PX_RETURN_IF_ERROR(r.read_element(e, is_vertex ? &*layout : nullptr, is_vertex ? &sink : nullptr,
                                        is_vertex ? &cloud : nullptr));
      if (is_vertex) break;  // later elements (faces, ...) are not needed
    }
  } else {
    const bool swap = (h.format == Format::BinaryBE) == (std::endian::native == std::endian::little);
    BinaryReader r(bytes, h.body_offset, swap, name);
    for (const auto& e : h.elements) {
      if (&e != vertex) { PX_RETURN_IF_ERROR(r.skip(e)); continue; }
      // read_vertices checks count * stride against the remaining bytes before reserving.
      PX_RETURN_IF_ERROR(r.read_vertices(e, *layout, sink));
      break;
    }
  }
  if (cloud.size() == 0)
    return Status::error(name + ": all " + std::to_string(cloud.dropped) + " points have NaN or infinite coordinates");
  cloud.has_file_color = layout->r >= 0;
  return cloud;
}

StatusOr<PointCloud> read_ply(const std::string& path) {
  PX_ASSIGN_OR_RETURN(std::vector<char> bytes, read_file(path));
  return parse_ply(bytes, path);
}

Status write_ply(const std::string& path, const PointCloud& cloud) {
  const bool color = cloud.color.size() == cloud.size();
  return write_file_atomic(path, [&](std::FILE* f) -> Status {
    std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by parallax\nelement vertex " +
                         std::to_string(cloud.size()) + "\nproperty float x\nproperty float y\nproperty float z\n";
    if (color) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    header += "end_header\n";
    std::fwrite(header.data(), 1, header.size(), f);
    std::vector<char> row(color ? 15 : 12);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const float p[3] = {float(cloud.origin[0] + cloud.x[i]), float(cloud.origin[1] + cloud.y[i]), float(cloud.origin[2] + cloud.z[i])};
      std::memcpy(row.data(), p, 12);  // x86/ARM are little-endian; asserted below
      if (color) { row[12] = char(red(cloud.color[i])); row[13] = char(green(cloud.color[i])); row[14] = char(blue(cloud.color[i])); }
      std::fwrite(row.data(), 1, row.size(), f);
    }
    static_assert(std::endian::native == std::endian::little, "write_ply assumes a little-endian host");
    return ok_status();
  });
}

}  // namespace px
