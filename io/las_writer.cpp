// The LAS writer: one pass over the cloud to choose the format and check that every value
// fits it (io/las_writer.h), then the records in blocks, in parallel, straight into the file
// (LAS) or into one buffer that io/laz_writer.h compresses (LAZ).
#include "io/las_writer.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "io/file_io.h"
#include "io/laz_writer.h"
#include "io/ply.h"

namespace px {
namespace {

static_assert(std::endian::native == std::endian::little, "the LAS writer assumes a little-endian host (LAS is)");

constexpr std::size_t kHeader12 = 227, kHeader14 = 375, kVlrHeader = 54;
constexpr std::size_t kBlock = 1 << 16;  // points a block of records
constexpr float kAngleStep = 0.006f;     // formats 6-10: scan angle units, degrees (io/las.cpp reads int16 * 0.006f)

template <typename T>
void store(char* p, T v) {
  std::memcpy(p, &v, sizeof v);
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

// The int16 of formats 6-10 whose angle io/las.cpp reads back as a, if there is one.
bool angle14(float a, std::int16_t& out) {
  const float k = std::nearbyint(a / kAngleStep);
  if (!(std::abs(k) <= 32767.0f)) return false;
  out = std::int16_t(k);
  return float(out) * kAngleStep == a;
}

// What one pass over the points found (merged over blocks).
struct Scan {
  std::array<std::int64_t, 3> lo{std::numeric_limits<std::int64_t>::max(), std::numeric_limits<std::int64_t>::max(),
                                  std::numeric_limits<std::int64_t>::max()};
  std::array<std::int64_t, 3> hi{std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::min(),
                                  std::numeric_limits<std::int64_t>::min()};
  std::size_t outside = std::numeric_limits<std::size_t>::max();  // first point whose integer leaves int32
  int outside_axis = 0;
  std::array<std::uint64_t, 15> by_return{};
  bool needs_14 = false;        // a value only formats 6-10 hold
  bool angle_not_14 = false;    // an angle formats 6-10 do not hold exactly
  bool intensity_16 = true;     // every intensity a 16-bit integer
  float intensity_lo = std::numeric_limits<float>::max(), intensity_hi = std::numeric_limits<float>::lowest();

  void merge(const Scan& o) {
    for (std::size_t k = 0; k < 3; ++k) lo[k] = std::min(lo[k], o.lo[k]), hi[k] = std::max(hi[k], o.hi[k]);
    if (o.outside < outside) outside = o.outside, outside_axis = o.outside_axis;
    for (std::size_t r = 0; r < 15; ++r) by_return[r] += o.by_return[r];
    needs_14 |= o.needs_14;
    angle_not_14 |= o.angle_not_14;
    intensity_16 &= o.intensity_16;
    intensity_lo = std::min(intensity_lo, o.intensity_lo);
    intensity_hi = std::max(intensity_hi, o.intensity_hi);
  }
};

// The columns a record is made of, with the quantisation as written (each column present
// for every point or absent).
struct Columns {
  const PointCloud& c;
  Quantization q;
  std::array<double, 3> shift{};  // origin - the file's offset, per axis
  bool intensity = false, cls = false, flags = false, ret = false, rets = false, angle = false, gps = false, rgb16 = false,
       rgb8 = false, nir = false;

  Columns(const PointCloud& cloud, const Quantization& quant) : c(cloud), q(quant) {
    const std::size_t n = c.size();
    for (std::size_t k = 0; k < 3; ++k) shift[k] = c.origin[k] - q.offset[k];
    intensity = c.intensity.size() == n;
    cls = c.classification.size() == n;
    flags = c.class_flags.size() == n;
    ret = c.return_number.size() == n;
    rets = c.return_count.size() == n;
    angle = c.scan_angle.size() == n;
    gps = c.gps_time.size() == n;
    rgb16 = c.color16.size() == n;
    rgb8 = !rgb16 && c.has_file_color && c.color.size() == n;
    nir = c.nir.size() == n && n > 0;
  }
  bool rgb() const { return rgb16 || rgb8; }
  std::int64_t integer(std::size_t k, std::size_t i) const {
    const float* axis[3] = {c.x.data(), c.y.data(), c.z.data()};
    // (origin - offset first, in double: a georeferenced offset cancels, as io/las.cpp reads it)
    return std::llround((double(axis[k][i]) + shift[k]) / q.scale[k]);
  }
};

Scan scan(const Columns& col, std::size_t begin, std::size_t end) {
  Scan s;
  const PointCloud& c = col.c;
  for (std::size_t i = begin; i < end; ++i) {
    for (std::size_t k = 0; k < 3; ++k) {
      const std::int64_t v = col.integer(k, i);
      s.lo[k] = std::min(s.lo[k], v);
      s.hi[k] = std::max(s.hi[k], v);
      if ((v < std::numeric_limits<std::int32_t>::min() || v > std::numeric_limits<std::int32_t>::max()) && i < s.outside)
        s.outside = i, s.outside_axis = int(k);
    }
    const int r = col.ret ? c.return_number[i] : 0;
    if (r >= 1 && r <= 15) ++s.by_return[std::size_t(r - 1)];
    if (r > 7 || (col.rets && c.return_count[i] > 7) || (col.cls && c.classification[i] > 31) ||
        (col.flags && (c.class_flags[i] & ~7u)))
      s.needs_14 = true;
    if (col.angle) {
      const float a = c.scan_angle[i];
      std::int16_t k;
      if (!(a == std::nearbyint(a) && a >= -128.0f && a <= 127.0f)) s.needs_14 = true;
      if (!angle14(a, k)) s.angle_not_14 = true;
    }
    if (col.intensity) {
      const float v = c.intensity[i];
      if (!(v >= 0.0f && v <= 65535.0f && v == std::nearbyint(v))) s.intensity_16 = false;
      s.intensity_lo = std::min(s.intensity_lo, v);
      s.intensity_hi = std::max(s.intensity_hi, v);
    }
  }
  return s;
}

// Record layout of the formats written: GPS time, RGB and NIR's byte offsets (0: none).
struct Format {
  int id = 0;
  std::size_t length = 0, gps_at = 0, rgb_at = 0;
  bool legacy = true;
  std::size_t nir_at = 0;
};
Format format_of(bool legacy, bool gps, bool rgb, bool nir) {
  if (nir) return Format{8, 38, 22, 30, false, 36};  // (RGB and NIR: formats 6-10 only)
  if (!legacy) return rgb ? Format{7, 36, 22, 30, false} : Format{6, 30, 22, 0, false};
  if (gps) return rgb ? Format{3, 34, 20, 28, true} : Format{1, 28, 20, 0, true};
  return rgb ? Format{2, 26, 0, 20, true} : Format{0, 20, 0, 0, true};
}

// How intensity becomes 16 bits: as it is, or round((v - lo) * gain).
struct IntensityMap {
  bool as_is = true;
  float lo = 0;
  double gain = 0;
};

// Points [begin, end) as records of format f at out.
void fill(const Columns& col, const Format& f, const IntensityMap& im, std::size_t begin, std::size_t end, char* out) {
  const PointCloud& c = col.c;
  std::memset(out, 0, (end - begin) * f.length);
  for (std::size_t i = begin; i < end; ++i, out += f.length) {
    for (std::size_t k = 0; k < 3; ++k) store(out + 4 * k, std::int32_t(col.integer(k, i)));
    if (col.intensity) {
      const float v = c.intensity[i];
      const std::uint16_t w = im.as_is ? std::uint16_t(v) : std::uint16_t(std::lround(double(v - im.lo) * im.gain));
      store(out + 12, w);
    }
    const std::uint8_t r = col.ret ? c.return_number[i] : 0, n = col.rets ? c.return_count[i] : 0;
    const std::uint8_t cls = col.cls ? c.classification[i] : 0, flags = col.flags ? c.class_flags[i] : 0;
    const float a = col.angle ? c.scan_angle[i] : 0.0f;
    if (f.legacy) {
      out[14] = char((r & 7) | ((n & 7) << 3));
      out[15] = char((cls & 31) | ((flags & 7) << 5));
      out[16] = char(std::int8_t(a));
    } else {
      out[14] = char((r & 15) | ((n & 15) << 4));
      out[15] = char(flags & 15);
      out[16] = char(cls);
      std::int16_t k = 0;
      if (!angle14(a, k)) k = std::int16_t(std::clamp(std::nearbyint(a / kAngleStep), -32767.0f, 32767.0f));
      store(out + 18, k);
    }
    if (f.gps_at && col.gps) store(out + f.gps_at, c.gps_time[i]);
    if (f.nir_at) store(out + f.nir_at, c.nir[i]);
    if (f.rgb_at && col.rgb()) {  // (format 8 for NIR without colour: RGB 0)
      Rgb16 v;
      if (col.rgb16) {
        v = c.color16[i];
      } else {
        const Rgba8 p = c.color[i];
        v = {std::uint16_t(red(p) * 257), std::uint16_t(green(p) * 257), std::uint16_t(blue(p) * 257)};
      }
      store(out + f.rgb_at, v.r);
      store(out + f.rgb_at + 2, v.g);
      store(out + f.rgb_at + 4, v.b);
    }
  }
}

// A scale that holds what the cloud resolves (the float step at its largest offset): the
// largest power of ten not above it.
void choose_quantization(const PointCloud& c, LasWritePlan& plan) {
  const PositionPrecision p = position_precision(c);
  plan.resolution = p.resolution;
  double scale = 0.001;  // all offsets zero: any scale holds them
  if (p.resolution >= 1e-12) scale = std::pow(10.0, std::floor(std::log10(p.resolution) + 1e-9));
  for (std::size_t k = 0; k < 3; ++k) {
    plan.quantization.scale[k] = scale;
    plan.quantization.offset[k] = c.origin[k];
  }
  plan.chose_quantization = true;
}

void put_text(char* at, const std::string& s, std::size_t n) { std::memcpy(at, s.data(), std::min(s.size(), n)); }

std::vector<char> vlr_bytes(const LasVlrBytes& v) {
  std::vector<char> b(kVlrHeader + v.data.size(), 0);
  put_text(b.data() + 2, v.user_id, 16);
  store(b.data() + 18, v.record_id);
  store(b.data() + 20, std::uint16_t(v.data.size()));
  put_text(b.data() + 22, v.description, 32);
  std::copy(v.data.begin(), v.data.end(), b.begin() + kVlrHeader);
  return b;
}

// Everything before the point data: the public header, then the VLRs (the LASzip VLR last).
std::vector<char> header(const LasWritePlan& plan, const Scan& s, std::uint64_t count, const LasWriteOptions& options,
                         std::span<const char> laszip_vlr) {
  const bool v14 = plan.version_minor == 4;
  const std::size_t header_size = v14 ? kHeader14 : kHeader12;
  std::vector<char> h(header_size, 0);
  std::memcpy(h.data(), "LASF", 4);
  std::uint16_t encoding = options.global_encoding & 1;  // GPS time kind (the other bits describe another file)
  for (const LasVlrBytes& v : options.vlrs)
    if (v14 && v.user_id == "LASF_Projection" && v.record_id == 2112) encoding |= 16;  // the CRS is WKT
  store(h.data() + 6, encoding);
  h[24] = 1;
  h[25] = char(plan.version_minor);
  put_text(h.data() + 26, "Parallax", 32);
  put_text(h.data() + 58, "Parallax convert", 32);
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  store(h.data() + 90, std::uint16_t(utc.tm_yday + 1));
  store(h.data() + 92, std::uint16_t(utc.tm_year + 1900));
  store(h.data() + 94, std::uint16_t(header_size));
  std::size_t vlrs = 0;
  for (const LasVlrBytes& v : options.vlrs) vlrs += kVlrHeader + v.data.size();
  store(h.data() + 96, std::uint32_t(header_size + vlrs + laszip_vlr.size()));
  store(h.data() + 100, std::uint32_t(options.vlrs.size() + (laszip_vlr.empty() ? 0 : 1)));
  h[104] = char(plan.format | (laszip_vlr.empty() ? 0 : 0x80));
  store(h.data() + 105, std::uint16_t(plan.record_length));
  const bool legacy_counts = plan.format < 6 && count <= 0xFFFFFFFFu;
  if (legacy_counts) {
    store(h.data() + 107, std::uint32_t(count));
    for (std::size_t r = 0; r < 5; ++r) store(h.data() + 111 + 4 * r, std::uint32_t(s.by_return[r]));
  }
  for (std::size_t k = 0; k < 3; ++k) {
    const Quantization& q = plan.quantization;
    store(h.data() + 131 + 8 * k, q.scale[k]);
    store(h.data() + 155 + 8 * k, q.offset[k]);
    store(h.data() + 179 + 16 * k, double(s.hi[k]) * q.scale[k] + q.offset[k]);
    store(h.data() + 187 + 16 * k, double(s.lo[k]) * q.scale[k] + q.offset[k]);
  }
  if (v14) {
    store(h.data() + 247, count);
    for (std::size_t r = 0; r < 15; ++r) store(h.data() + 255 + 8 * r, s.by_return[r]);
  }
  for (const LasVlrBytes& v : options.vlrs) {
    const std::vector<char> b = vlr_bytes(v);
    h.insert(h.end(), b.begin(), b.end());
  }
  h.insert(h.end(), laszip_vlr.begin(), laszip_vlr.end());
  return h;
}

// Chooses the format and quantisation, checks every point against them; the plan and the
// scan for the header.
StatusOr<Scan> prepare(const PointCloud& cloud, const LasWriteOptions& options, const std::string& name, LasWritePlan& plan) {
  const std::size_t n = cloud.size();
  if (n == 0) return Status::error(name + ": the cloud has no points (LAS readers refuse a file of zero points)");
  for (const LasVlrBytes& v : options.vlrs)
    if (v.data.size() > 0xFFFF || v.user_id.size() > 16 || v.description.size() > 32)
      return Status::error(name + ": VLR \"" + v.user_id + "\" " + std::to_string(v.record_id) + " does not fit a VLR header (" +
                           std::to_string(v.data.size()) + " bytes)");
  if (options.compress && (options.chunk_size == 0 || options.chunk_size == 0xFFFFFFFFu))
    return Status::error(name + ": LAZ chunk size " + std::to_string(options.chunk_size) + " (1 to 2^32 - 2 points)");
  if (cloud.quantization) {
    plan.quantization = *cloud.quantization;
    for (std::size_t k = 0; k < 3; ++k)
      if (!(std::isfinite(plan.quantization.scale[k]) && plan.quantization.scale[k] > 0 && std::isfinite(plan.quantization.offset[k])))
        return Status::error(name + ": the cloud's scale " + num(plan.quantization.scale[k]) + " and offset " +
                             num(plan.quantization.offset[k]) + " are not a LAS quantisation");
  } else {
    choose_quantization(cloud, plan);
  }
  const Columns col(cloud, plan.quantization);
  Scan s = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, n, kBlock), Scan{},
      [&](const tbb::blocked_range<std::size_t>& r, Scan acc) {
        acc.merge(scan(col, r.begin(), r.end()));
        return acc;
      },
      [](Scan a, const Scan& b) {
        a.merge(b);
        return a;
      });
  if (s.outside != std::numeric_limits<std::size_t>::max()) {
    const std::size_t k = std::size_t(s.outside_axis), i = s.outside;
    const float* axis[3] = {cloud.x.data(), cloud.y.data(), cloud.z.data()};
    return Status::error(name + ": point " + std::to_string(i) + "'s " + "xyz"[k] + " " + num(cloud.origin[k] + double(axis[k][i])) +
                         " does not fit LAS's 32-bit integers at scale " + num(plan.quantization.scale[k]) + " and offset " +
                         num(plan.quantization.offset[k]));
  }
  const Format f = format_of(!s.needs_14 && !options.las14 && n <= 0xFFFFFFFFu, col.gps, col.rgb(), col.nir && options.nir);
  plan.format = f.id;
  plan.record_length = f.length;
  plan.version_minor = f.legacy ? 2 : 4;
  if (col.intensity && !s.intensity_16)
    plan.notes.push_back("intensity " + num(s.intensity_lo) + ".." + num(s.intensity_hi) +
                         " is not 16-bit integers: written mapped linearly onto 0..65535");
  if (col.angle && !f.legacy && s.angle_not_14)
    plan.notes.push_back("scan angles rounded to format " + std::to_string(f.id) + "'s steps of 0.006 degrees");
  // The reader rounded each offset from the origin to float once: where the float step at the
  // largest offset is coarser than the scale, the integers written are the nearest to those floats.
  if (cloud.quantization)
    for (std::size_t k = 0; k < 3; ++k) {
      const Quantization& q = plan.quantization;
      const double far = std::max(std::abs(double(s.lo[k]) * q.scale[k] - col.shift[k]), std::abs(double(s.hi[k]) * q.scale[k] - col.shift[k]));
      const float f32 = float(far);
      const double step = double(std::nextafter(f32, std::numeric_limits<float>::infinity()) - f32);
      if (step > q.scale[k])
        plan.notes.push_back(std::string(1, "xyz"[k]) + ": the cloud holds it to " + num(step) +
                             " (float offsets from its first point), coarser than the scale " + num(q.scale[k]) +
                             ": the integers written are the nearest to those");
    }
  if (!col.rgb() && !cloud.color.empty() && !cloud.has_file_color)
    plan.notes.push_back("the colour is a shading rule's, not the file's: not written");
  return s;
}


// The records and the scan's figures the header needs.
StatusOr<LasRecords> records_of(const PointCloud& cloud, const LasWriteOptions& options, const std::string& name) {
  LasRecords r;
  PX_ASSIGN_OR_RETURN(const Scan s, prepare(cloud, options, name, r.plan));
  const Columns col(cloud, r.plan.quantization);
  const Format f = format_of(r.plan.format < 6, col.gps, col.rgb(), r.plan.format == 8);
  IntensityMap im;
  if (col.intensity && !s.intensity_16) {
    im.as_is = false;
    im.lo = s.intensity_lo;
    if (s.intensity_hi > s.intensity_lo) im.gain = 65535.0 / (double(s.intensity_hi) - double(s.intensity_lo));
  }
  const std::size_t n = cloud.size();
  r.records.resize(n * f.length);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kBlock), [&](const tbb::blocked_range<std::size_t>& b) {
    fill(col, f, im, b.begin(), b.end(), r.records.data() + b.begin() * f.length);
  });
  r.count = n;
  r.lo = s.lo, r.hi = s.hi, r.by_return = s.by_return;
  return r;
}

std::vector<char> head_of(const LasRecords& r, const LasWriteOptions& options, std::span<const char> laszip_vlr) {
  Scan s;
  s.lo = r.lo, s.hi = r.hi, s.by_return = r.by_return;
  return header(r.plan, s, r.count, options, laszip_vlr);
}

// A file's bytes in two parts: all before the point data, and the point data (records, or
// LAZ's compressed stream).
struct Encoded {
  std::vector<char> head, points;
};

StatusOr<Encoded> encode(const PointCloud& cloud, const LasWriteOptions& options, const std::string& name, LasWritePlan& plan) {
  PX_ASSIGN_OR_RETURN(LasRecords r, records_of(cloud, options, name));
  plan = r.plan;
  Encoded e;
  if (!options.compress) {
    e.head = head_of(r, options, {});
    e.points = std::move(r.records);
    return e;
  }
  // The LASzip VLR's size is known before its bytes: the point data's offset, which the chunk table holds.
  const std::size_t offset = head_of(r, options, {}).size() + laszip_vlr_bytes(plan.format, plan.record_length);
  StatusOr<LazOutput> laz = encode_laz(r.records, plan.format, plan.record_length, offset, options.chunk_size);
  if (!laz.ok()) return Status::error(name + ": " + laz.status().message());
  e.head = head_of(r, options, laz.value().vlr);
  e.points = std::move(laz.value().points);
  return e;
}

}  // namespace

StatusOr<std::vector<char>> encode_las(const PointCloud& cloud, const LasWriteOptions& options, const std::string& name,
                                       LasWritePlan* plan_out) {
  LasWritePlan plan;
  PX_ASSIGN_OR_RETURN(Encoded e, encode(cloud, options, name, plan));
  if (plan_out) *plan_out = std::move(plan);
  e.head.insert(e.head.end(), e.points.begin(), e.points.end());
  return std::move(e.head);
}

Status write_las(const std::string& path, const PointCloud& cloud, const LasWriteOptions& options, LasWritePlan* plan_out) {
  LasWritePlan plan;
  PX_ASSIGN_OR_RETURN(const Encoded e, encode(cloud, options, path, plan));
  if (plan_out) *plan_out = std::move(plan);
  return write_file_atomic(path, [&](std::FILE* f) -> Status {
    std::fwrite(e.head.data(), 1, e.head.size(), f);
    std::fwrite(e.points.data(), 1, e.points.size(), f);
    return ok_status();
  });
}

StatusOr<LasRecords> las_records(const PointCloud& cloud, const LasWriteOptions& options, const std::string& name) {
  LasWriteOptions o = options;
  o.compress = false;  // (prepare checks a LAZ chunk size)
  return records_of(cloud, o, name);
}

std::vector<char> las_head(const LasRecords& r, const LasWriteOptions& options, std::span<const char> laszip_vlr) {
  return head_of(r, options, laszip_vlr);
}

LasKept las_kept_vlrs(std::span<const char> file, const LasHeaderInfo& info) {
  LasKept kept;
  if (file.size() >= 8) std::memcpy(&kept.global_encoding, file.data() + 6, 2);
  for (const LasVlr& v : info.vlrs) {
    const bool crs = v.user_id == "LASF_Projection" &&
                     (v.record_id == 2111 || v.record_id == 2112 || (v.record_id >= 34735 && v.record_id <= 34737));
    if (!crs || v.data_bytes > 0xFFFF || v.data_offset + v.data_bytes > file.size()) continue;
    kept.vlrs.push_back({v.user_id, v.record_id, v.description,
                         std::vector<char>(file.begin() + std::ptrdiff_t(v.data_offset),
                                           file.begin() + std::ptrdiff_t(v.data_offset + v.data_bytes))});
  }
  return kept;
}

}  // namespace px
