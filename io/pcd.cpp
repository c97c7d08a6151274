#include "io/pcd.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <istream>
#include <limits>
#include <optional>
#include <streambuf>
#include <string_view>
#include <vector>

// The only translation unit that sees PCL's headers.
#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>

namespace px {
namespace {

enum class Data { Ascii, Binary, Compressed };

struct Field {
  std::string name;
  int size = 4;    // PCL's default for headers without SIZE/TYPE (old PCD files)
  char type = 'F';
  std::uint64_t count = 1;
  std::size_t offset = 0;
};

struct Header {
  std::vector<Field> fields;
  std::uint64_t width = 0, height = 1, points = 0;
  Data data = Data::Ascii;
  std::size_t point_step = 0;
  std::size_t body = 0;  // first byte after the DATA line
  int body_line = 0;     // its line number
  int points_line = 0, fields_line = 0, type_line = 0;
};

constexpr std::uint64_t kPclMax = std::numeric_limits<std::uint32_t>::max();  // PCL sizes and indexes in 32 bits
constexpr std::uint64_t kLzfMaxRatio = 88;  // an LZF back reference of 3 bytes makes at most 264

// PCL tokenises header and ASCII lines on space, tab and CR after trimming the line.
constexpr std::string_view kSeparators = " \t\r";

std::vector<std::string_view> split_words(std::string_view line) {
  while (!line.empty() && std::isspace(static_cast<unsigned char>(line.front()))) line.remove_prefix(1);
  while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.remove_suffix(1);
  std::vector<std::string_view> w;
  std::size_t i = 0;
  while (i < line.size()) {
    const std::size_t j = std::min(line.find_first_of(kSeparators, i), line.size());
    if (j > i) w.push_back(line.substr(i, j - i));
    i = j + 1;
  }
  return w;
}

template <typename T>
bool parse_int(std::string_view s, T& v) {
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size();
}

// A number as PCL reads one: decimal or nan/inf, an optional sign; out of range is accepted
// (it becomes infinite and the point is dropped).
bool is_number(std::string_view s) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);  // from_chars takes no '+'; PCL's stream does
  double v;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return (ec == std::errc() || ec == std::errc::result_out_of_range) && p == s.data() + s.size();
}

std::string join(const std::vector<std::string_view>& w) {
  std::string s;
  for (std::size_t i = 0; i < w.size(); ++i) s += (i ? " " : "") + std::string(w[i]);
  return s;
}

StatusOr<Header> parse_header(std::span<const char> bytes, const std::string& name) {
  Header h;
  std::size_t pos = 0;
  int line_no = 0;
  bool saw_size = false, saw_type = false, saw_count = false, saw_width = false, saw_height = false;
  auto fail = [&](const std::string& what) { return Status::error(name + ": line " + std::to_string(line_no) + ": " + what); };
  auto once = [&](bool& seen, std::string_view key) -> Status {
    if (seen) return fail("second " + std::string(key) + " line");
    seen = true;
    return ok_status();
  };
  if (bytes.empty()) return Status::error(name + ": line 1: empty file, not a PCD file");
  for (;;) {
    if (pos >= bytes.size()) return Status::error(name + ": line " + std::to_string(line_no) + ": header has no DATA line (file truncated?)");
    const char* begin = bytes.data() + pos;
    const void* nl = std::memchr(begin, '\n', bytes.size() - pos);
    const std::size_t len = nl ? std::size_t(static_cast<const char*>(nl) - begin) : bytes.size() - pos;
    const std::string_view line(begin, len);
    pos += len + (nl ? 1 : 0);
    ++line_no;
    if (line.empty()) continue;  // PCL skips empty lines
    const auto w = split_words(line);
    // PCL ends its header at a blank line that is not empty: the points would then be read from the wrong place.
    if (w.empty()) return fail("blank line with spaces in the header");
    const std::string_view key = w[0];
    if (key[0] == '#' || key == "VERSION") continue;
    if (h.points_line && (key == "FIELDS" || key == "COLUMNS" || key == "SIZE" || key == "TYPE" || key == "COUNT"))
      return fail(std::string(key) + " after POINTS (PCL sizes the points when it reads POINTS)");
    const std::size_t n = w.size() - 1;
    if (key == "FIELDS" || key == "COLUMNS") {
      if (h.fields_line) return fail("second FIELDS line");
      if (n == 0) return fail("FIELDS names no fields");
      h.fields_line = line_no;
      for (std::size_t i = 0; i < n; ++i) h.fields.push_back(Field{std::string(w[i + 1])});
    } else if (key == "SIZE" || key == "TYPE" || key == "COUNT") {
      if (!h.fields_line) return fail(std::string(key) + " before FIELDS");
      if (key == "TYPE" && !saw_size) return fail("TYPE before SIZE");
      if (key == "COUNT" && !saw_type) return fail("COUNT before TYPE");
      PX_RETURN_IF_ERROR(once(key == "SIZE" ? saw_size : key == "TYPE" ? saw_type : saw_count, key));
      if (n != h.fields.size())
        return fail(std::string(key) + " has " + std::to_string(n) + " values for " + std::to_string(h.fields.size()) + " fields");
      for (std::size_t i = 0; i < n; ++i) {
        Field& f = h.fields[i];
        const std::string_view v = w[i + 1];
        if (key == "SIZE") {
          if (!parse_int(v, f.size) || (f.size != 1 && f.size != 2 && f.size != 4 && f.size != 8))
            return fail("SIZE \"" + std::string(v) + "\" of field " + f.name + " is not 1, 2, 4 or 8");
        } else if (key == "TYPE") {
          if (v.size() != 1 || (v[0] != 'F' && v[0] != 'I' && v[0] != 'U'))
            return fail("TYPE \"" + std::string(v) + "\" of field " + f.name + " is not F, I or U");
          f.type = v[0];
          if (f.type == 'F' && f.size != 4 && f.size != 8)
            return fail("field " + f.name + " is a float of " + std::to_string(f.size) + " bytes (4 or 8)");
        } else if (!parse_int(v, f.count) || f.count < 1 || f.count > kPclMax / 8) {
          return fail("COUNT \"" + std::string(v) + "\" of field " + f.name + " is not a positive number");
        }
      }
      if (key == "TYPE") h.type_line = line_no;
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      std::uint64_t& v = key == "WIDTH" ? h.width : key == "HEIGHT" ? h.height : h.points;
      if (key == "POINTS") {
        if (h.points_line) return fail("second POINTS line");
        if (!h.fields_line) return fail("POINTS before FIELDS");
        h.points_line = line_no;
      } else {
        PX_RETURN_IF_ERROR(once(key == "WIDTH" ? saw_width : saw_height, key));
      }
      if (n != 1 || !parse_int(w[1], v) || v > kPclMax)
        return fail(std::string(key) + " \"" + join({w.begin() + 1, w.end()}) + "\" is not a count");
    } else if (key == "VIEWPOINT") {
      if (n != 7) return fail("VIEWPOINT needs 7 numbers (tx ty tz qw qx qy qz)");
      for (std::size_t i = 1; i <= n; ++i) if (!is_number(w[i])) return fail("VIEWPOINT value \"" + std::string(w[i]) + "\" is not a number");
    } else if (key == "DATA") {
      if (n != 1) return fail("DATA needs one word (ascii, binary or binary_compressed)");
      if (w[1] == "ascii") h.data = Data::Ascii;
      else if (w[1] == "binary") h.data = Data::Binary;
      else if (w[1] == "binary_compressed") h.data = Data::Compressed;
      else return fail("unknown DATA kind \"" + std::string(w[1]) + "\" (ascii, binary or binary_compressed)");
      h.body = pos;
      h.body_line = line_no + 1;
      break;
    } else {
      return fail("unknown header keyword \"" + std::string(key) + "\"");
    }
  }
  // Whole-header checks, reported at the DATA line that ends it (or the line at fault).
  if (!h.fields_line) return fail("header has no FIELDS line");
  if (!saw_width) return fail("header has no WIDTH line");
  if (!h.points_line) return fail("header has no POINTS line");
  line_no = h.points_line;
  if (h.width * h.height != h.points)
    return fail("POINTS " + std::to_string(h.points) + " is not WIDTH " + std::to_string(h.width) + " x HEIGHT " + std::to_string(h.height));
  if (h.points == 0) return fail("the file has zero points");
  std::uint64_t step = 0;
  for (Field& f : h.fields) {
    f.offset = std::size_t(step);
    step += f.count * std::uint64_t(f.size);
  }
  if (step * h.points > kPclMax)
    return fail(std::to_string(h.points) + " points of " + std::to_string(step) + " bytes exceed the 4 GiB that PCL's reader can index");
  h.point_step = std::size_t(step);
  if (h.body > kPclMax) return fail("header longer than 4 GiB");
  return h;
}

// Checks that the body holds what the header promises, so that PCL (which copies and
// decompresses what the sizes say) never reads or allocates past what the file backs.
Status check_body(std::span<const char> bytes, const Header& h, const std::string& name) {
  const std::size_t remain = bytes.size() - h.body;
  const std::uint64_t need = h.points * h.point_step;
  auto fail = [&](std::size_t at, const std::string& what) { return Status::error(name + ": byte " + std::to_string(at) + ": " + what); };
  if (h.data == Data::Binary) {
    if (need > remain)
      return fail(h.body, std::to_string(h.points) + " points of " + std::to_string(h.point_step) + " bytes need " +
                              std::to_string(need) + " bytes but only " + std::to_string(remain) + " remain (file truncated?)");
    return ok_status();
  }
  if (h.data == Data::Compressed) {
    if (remain < 8) return fail(h.body, "binary_compressed data lacks its 8 bytes of sizes (file truncated?)");
    std::uint32_t compressed, uncompressed;
    std::memcpy(&compressed, bytes.data() + h.body, 4);
    std::memcpy(&uncompressed, bytes.data() + h.body + 4, 4);
    if (uncompressed != need)
      return fail(h.body + 4, "binary_compressed uncompressed size " + std::to_string(uncompressed) + " is not POINTS x point size (" +
                                  std::to_string(h.points) + " x " + std::to_string(h.point_step) + " = " + std::to_string(need) + ")");
    if (compressed == 0 || compressed > remain - 8)
      return fail(h.body, "binary_compressed size " + std::to_string(compressed) + " does not fit the " + std::to_string(remain - 8) +
                              " bytes that follow (file truncated?)");
    if (need > kLzfMaxRatio * compressed)
      return fail(h.body, "binary_compressed claims " + std::to_string(need) + " bytes from " + std::to_string(compressed) +
                              " compressed (LZF expands at most " + std::to_string(kLzfMaxRatio) + "-fold)");
    return ok_status();
  }
  // ASCII: POINTS lines of one number per value, as PCL will read them (it would zero a
  // malformed point and go on, and read unparsable values as 0).
  std::uint64_t values = 0;
  for (const Field& f : h.fields) values += f.count;
  std::size_t pos = h.body;
  int line_no = h.body_line;
  for (std::uint64_t got = 0; got < h.points; ++line_no) {
    if (pos >= bytes.size())
      return Status::error(name + ": line " + std::to_string(line_no) + ": file ends after " + std::to_string(got) + " of " +
                           std::to_string(h.points) + " points (truncated?)");
    const char* begin = bytes.data() + pos;
    const void* nl = std::memchr(begin, '\n', bytes.size() - pos);
    const std::size_t len = nl ? std::size_t(static_cast<const char*>(nl) - begin) : bytes.size() - pos;
    pos += len + 1;
    if (len == 0) continue;  // PCL skips empty lines
    const auto w = split_words({begin, len});
    auto lfail = [&](const std::string& what) { return Status::error(name + ": line " + std::to_string(line_no) + ": " + what); };
    if (w.size() != values)
      return lfail("point " + std::to_string(got + 1) + " has " + std::to_string(w.size()) + " values, expected " + std::to_string(values));
    for (std::string_view v : w)
      if (!is_number(v)) return lfail("\"" + std::string(v.substr(0, 20)) + "\" is not a number (point " + std::to_string(got + 1) + ")");
    ++got;
  }
  return ok_status();
}

// A read-only istream over bytes in memory, so PCL parses the buffer the caller holds.
class MemoryBuf : public std::streambuf {
 public:
  MemoryBuf(const char* begin, const char* end) {
    char* b = const_cast<char*>(begin);  // get area only: never written through
    setg(b, b, const_cast<char*>(end));
  }

 protected:
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode which) override {
    if (!(which & std::ios_base::in)) return pos_type(off_type(-1));
    off_type base = dir == std::ios_base::beg ? 0 : dir == std::ios_base::cur ? gptr() - eback() : egptr() - eback();
    const off_type to = base + off;
    if (to < 0 || to > egptr() - eback()) return pos_type(off_type(-1));
    setg(eback(), eback() + to, egptr());
    return pos_type(to);
  }
  pos_type seekpos(pos_type p, std::ios_base::openmode which) override { return seekoff(off_type(p), std::ios_base::beg, which); }
};

// PCL must have understood the header as we did; it is what sizes its buffers.
bool same_header(const pcl::PCLPointCloud2& c, const Header& h, int data_type, unsigned data_idx) {
  if (c.width != h.width || c.height != h.height || c.point_step != h.point_step || c.fields.size() != h.fields.size() ||
      data_type != int(h.data) || data_idx != h.body || c.data.size() != h.points * h.point_step)
    return false;
  for (std::size_t i = 0; i < h.fields.size(); ++i) {
    const auto& f = c.fields[i];
    if (f.name != h.fields[i].name || f.offset != h.fields[i].offset || f.count != h.fields[i].count ||
        f.datatype != pcl::getFieldType(h.fields[i].size, h.fields[i].type))
      return false;
  }
  return true;
}

const Field* find_field(const Header& h, std::string_view n) {
  for (const Field& f : h.fields) if (f.name == n) return &f;
  return nullptr;
}

double load_coord(const std::uint8_t* p, int size) {
  if (size == 8) { double d; std::memcpy(&d, p, 8); return d; }
  float f;
  std::memcpy(&f, p, 4);
  return double(f);
}

}  // namespace

StatusOr<PointCloud> parse_pcd(std::span<const char> bytes, const std::string& name) {
  PX_ASSIGN_OR_RETURN(Header h, parse_header(bytes, name));
  const Field* axis[3] = {find_field(h, "x"), find_field(h, "y"), find_field(h, "z")};
  for (int k = 0; k < 3; ++k) {
    const char* n = k == 0 ? "x" : k == 1 ? "y" : "z";
    if (!axis[k]) return Status::error(name + ": line " + std::to_string(h.fields_line) + ": no \"" + n + "\" field (x, y and z are required)");
    if (axis[k]->type != 'F' || axis[k]->count != 1)
      return Status::error(name + ": line " + std::to_string(h.type_line ? h.type_line : h.fields_line) + ": field " + n +
                           " must be one float or double (TYPE F, COUNT 1)");
  }
  const Field* rgb = find_field(h, "rgb");
  if (!rgb) rgb = find_field(h, "rgba");
  if (rgb && (rgb->size != 4 || rgb->count != 1))
    return Status::error(name + ": line " + std::to_string(h.fields_line) + ": field " + rgb->name +
                         " must be one packed 4-byte colour (SIZE 4, COUNT 1)");
  PX_RETURN_IF_ERROR(check_body(bytes, h, name));

  // PCL reads from memory: its header parser sees only the header's bytes (it would read on
  // into the points looking for more keywords), its body reader the buffer itself.
  static const bool quiet = [] { pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS); return true; }();
  (void)quiet;
  pcl::PCLPointCloud2 cloud;
  try {
    pcl::PCDReader reader;
    MemoryBuf head_buf(bytes.data(), bytes.data() + h.body);
    std::istream head(&head_buf);
    Eigen::Vector4f origin;
    Eigen::Quaternionf orientation;
    int version = 0, data_type = 0;
    unsigned data_idx = 0;
    if (reader.readHeader(head, cloud, origin, orientation, version, data_type, data_idx) != 0 ||
        !same_header(cloud, h, data_type, data_idx))
      return Status::error(name + ": line 1: PCL does not read this header as it is written (unusual PCD header)");
    if (h.data == Data::Ascii) {
      MemoryBuf body_buf(bytes.data() + h.body, bytes.data() + bytes.size());
      std::istream body(&body_buf);
      if (reader.readBodyASCII(body, cloud, version) != 0)
        return Status::error(name + ": line " + std::to_string(h.body_line) + ": PCL could not read the ASCII points");
    } else if (reader.readBodyBinary(reinterpret_cast<const unsigned char*>(bytes.data()), cloud, version,
                                     h.data == Data::Compressed, data_idx) != 0) {
      return Status::error(name + ": byte " + std::to_string(h.body) + ": binary_compressed data is corrupt (LZF decompression failed)");
    }
  } catch (const std::exception& e) {
    return Status::error(name + ": PCL failed to read the file: " + e.what());
  } catch (...) {
    return Status::error(name + ": PCL failed to read the file");
  }
  if (cloud.data.size() != h.points * h.point_step)
    return Status::error(name + ": PCL returned " + std::to_string(cloud.data.size()) + " bytes of points, expected " +
                         std::to_string(h.points * h.point_step));

  PointCloud out;
  out.reserve(std::size_t(h.points));
  if (rgb) out.color.reserve(std::size_t(h.points));
  bool have_origin = false;
  const std::uint8_t* p = cloud.data.data();
  for (std::uint64_t i = 0; i < h.points; ++i, p += h.point_step) {
    double v[3];
    for (int k = 0; k < 3; ++k) v[k] = load_coord(p + axis[k]->offset, axis[k]->size);
    if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) { ++out.dropped; continue; }
    if (!have_origin) { out.origin = {v[0], v[1], v[2]}; have_origin = true; }
    out.push(float(v[0] - out.origin[0]), float(v[1] - out.origin[1]), float(v[2] - out.origin[2]));
    if (rgb) {
      std::uint32_t c;  // PCL's packing, whether the field is typed float or uint32: 0xAARRGGBB
      std::memcpy(&c, p + rgb->offset, 4);
      out.color.push_back(pack_rgba(std::uint8_t(c >> 16), std::uint8_t(c >> 8), std::uint8_t(c)));
    }
  }
  if (out.size() == 0)
    return Status::error(name + ": all " + std::to_string(out.dropped) + " points have NaN or infinite coordinates");
  out.has_file_color = rgb != nullptr;
  return out;
}

}  // namespace px
