#include "io/las.h"

#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "io/file_io.h"
#include "io/laz.h"

namespace px {
namespace {

static_assert(std::endian::native == std::endian::little, "the LAS reader assumes a little-endian host (LAS is)");

// Public header block: fields we read and their byte offsets (ASPRS LAS 1.4 R15, table 3).
constexpr std::size_t kSystemId = 26, kSoftware = 58, kVersionMajor = 24, kVersionMinor = 25, kHeaderSize = 94,
                      kPointOffset = 96, kVlrCount = 100, kPointFormat = 104, kRecordLength = 105, kLegacyCount = 107,
                      kLegacyByReturn = 111, kScale = 131, kOffset = 155, kMaxX = 179, kEvlrStart = 235, kEvlrCount = 243,
                      kCount64 = 247, kByReturn64 = 255;
constexpr std::size_t kMinHeader = 227;    // LAS 1.0 to 1.3 (1.3 adds a waveform field we do not read)
constexpr std::size_t kMinHeader14 = 375;  // LAS 1.4
constexpr std::size_t kVlrHeader = 54, kEvlrHeader = 60;
constexpr std::size_t kIntensityAt = 12;

// Each point data format's minimum record, where its GPS time, RGB and NIR start (0: none),
// and whether it is a legacy (0-5) or a LAS 1.4 (6-10) record. Formats 4, 5, 9 and 10 add a
// 29-byte wave packet descriptor (at 28, 34, 30 and 38), which is skipped.
struct Layout {
  std::size_t min_record, gps_at, rgb_at, nir_at;
  bool legacy;
};
constexpr int kFormats = 11;
constexpr Layout kLayouts[kFormats] = {{20, 0, 0, 0, true},     {28, 20, 0, 0, true},    {26, 0, 20, 0, true},
                                       {34, 20, 28, 0, true},    {57, 20, 0, 0, true},    {63, 20, 28, 0, true},
                                       {30, 22, 0, 0, false},    {36, 22, 30, 0, false},  {38, 22, 30, 36, false},
                                       {59, 22, 0, 0, false},    {67, 22, 30, 36, false}};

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

// A fixed-size text field: up to its first NUL, trailing blanks dropped.
std::string text(const char* p, std::size_t n) {
  std::size_t len = 0;
  while (len < n && p[len] != '\0') ++len;
  while (len > 0 && (p[len - 1] == ' ')) --len;
  return std::string(p, len);
}

struct Header {
  LasHeaderInfo info;
  std::size_t header_size = 0, data_offset = 0;
  std::uint32_t vlr_count = 0;
  const Layout* layout = nullptr;
};

Status error_at(const std::string& name, std::size_t at, const std::string& what) {
  return Status::error(name + ": byte " + std::to_string(at) + ": " + what);
}

// The VLRs between the header and the points, and LAS 1.4's EVLRs after them.
Status read_vlrs(std::span<const char> b, const std::string& name, Header& h) {
  std::size_t at = h.header_size;
  for (std::uint32_t i = 0; i < h.vlr_count; ++i) {
    if (h.data_offset - at < kVlrHeader)
      return error_at(name, at, "VLR " + std::to_string(i + 1) + " of " + std::to_string(h.vlr_count) +
                                    " does not fit before the point data at byte " + std::to_string(h.data_offset));
    const std::size_t bytes = load<std::uint16_t>(b.data() + at + 20);
    if (h.data_offset - at - kVlrHeader < bytes)
      return error_at(name, at + 20, "VLR " + std::to_string(i + 1) + "'s " + std::to_string(bytes) +
                                         " bytes run past the point data at byte " + std::to_string(h.data_offset));
    h.info.vlrs.push_back({text(b.data() + at + 2, 16), load<std::uint16_t>(b.data() + at + 18), text(b.data() + at + 22, 32),
                           at + kVlrHeader, bytes, false});
    at += kVlrHeader + bytes;
  }
  if (h.info.version_minor < 4) return ok_status();
  const std::uint64_t start = load<std::uint64_t>(b.data() + kEvlrStart);
  const std::uint32_t count = load<std::uint32_t>(b.data() + kEvlrCount);
  if (count == 0) return ok_status();
  if (start < h.data_offset || start > b.size())
    return error_at(name, kEvlrStart, "the first EVLR's offset " + std::to_string(start) + " is outside the point data's end and the file's (" +
                                          std::to_string(b.size()) + " bytes)");
  at = std::size_t(start);
  for (std::uint32_t i = 0; i < count; ++i) {
    if (b.size() - at < kEvlrHeader)
      return error_at(name, at, "EVLR " + std::to_string(i + 1) + " of " + std::to_string(count) + " runs past the end of the file (" +
                                    std::to_string(b.size()) + " bytes; truncated?)");
    const std::uint64_t bytes = load<std::uint64_t>(b.data() + at + 20);
    if (b.size() - at - kEvlrHeader < bytes)
      return error_at(name, at + 20, "EVLR " + std::to_string(i + 1) + "'s " + std::to_string(bytes) +
                                         " bytes run past the end of the file (" + std::to_string(b.size()) + " bytes; truncated?)");
    h.info.vlrs.push_back({text(b.data() + at + 2, 16), load<std::uint16_t>(b.data() + at + 18), text(b.data() + at + 28, 32),
                           at + kEvlrHeader, std::size_t(bytes), true});
    at += kEvlrHeader + std::size_t(bytes);
  }
  return ok_status();
}

// The extra bytes VLR's fields (192 bytes each: type at 2, options at 3, name at 4,
// description at 160). Type 0's size is its options byte; 11..30 are the deprecated arrays of
// two and three of types 1..10.
Status read_extra_fields(std::span<const char> b, const std::string& name, Header& h) {
  constexpr std::size_t kSize[11] = {0, 1, 1, 2, 2, 4, 4, 8, 8, 4, 8};
  for (const LasVlr& v : h.info.vlrs) {
    if (v.user_id != "LASF_Spec" || v.record_id != 4) continue;
    std::size_t total = 0;
    for (std::size_t at = v.data_offset; at + 192 <= v.data_offset + v.data_bytes; at += 192) {
      LasExtraField f;
      f.data_type = std::uint8_t(b[at + 2]);
      f.name = text(b.data() + at + 4, 32);
      f.description = text(b.data() + at + 160, 32);
      if (f.data_type == 0) f.bytes = std::uint8_t(b[at + 3]);
      else if (f.data_type <= 10) f.bytes = kSize[f.data_type];
      else if (f.data_type <= 30) f.bytes = kSize[(f.data_type - 11) % 10 + 1] * std::size_t((f.data_type - 11) / 10 + 2);
      else return error_at(name, at + 2, "extra bytes field \"" + f.name + "\" has data type " + std::to_string(f.data_type) + " (0 to 30 exist)");
      total += f.bytes;
      h.info.extra.push_back(std::move(f));
    }
    if (total > h.info.extra_bytes)
      return error_at(name, v.data_offset, "the extra bytes VLR describes " + std::to_string(total) + " bytes a record, but records have " +
                                               std::to_string(h.info.extra_bytes) + " beyond point data format " +
                                               std::to_string(h.info.format) + "'s");
  }
  return ok_status();
}

// GeoTIFF's GeoKeyDirectoryTag key ids (GeoTIFF 1.0 sec. 6.2) by name.
const char* geokey_name(std::uint16_t id) {
  switch (id) {
    case 1024: return "GTModelTypeGeoKey";
    case 1025: return "GTRasterTypeGeoKey";
    case 1026: return "GTCitationGeoKey";
    case 2048: return "GeographicTypeGeoKey";
    case 2049: return "GeogCitationGeoKey";
    case 2050: return "GeogGeodeticDatumGeoKey";
    case 2051: return "GeogPrimeMeridianGeoKey";
    case 2052: return "GeogLinearUnitsGeoKey";
    case 2053: return "GeogLinearUnitSizeGeoKey";
    case 2054: return "GeogAngularUnitsGeoKey";
    case 2055: return "GeogAngularUnitSizeGeoKey";
    case 2056: return "GeogEllipsoidGeoKey";
    case 2057: return "GeogSemiMajorAxisGeoKey";
    case 2058: return "GeogSemiMinorAxisGeoKey";
    case 2059: return "GeogInvFlatteningGeoKey";
    case 2060: return "GeogAzimuthUnitsGeoKey";
    case 2061: return "GeogPrimeMeridianLongGeoKey";
    case 3072: return "ProjectedCSTypeGeoKey";
    case 3073: return "PCSCitationGeoKey";
    case 3074: return "ProjectionGeoKey";
    case 3075: return "ProjCoordTransGeoKey";
    case 3076: return "ProjLinearUnitsGeoKey";
    case 3077: return "ProjLinearUnitSizeGeoKey";
    case 3078: return "ProjStdParallel1GeoKey";
    case 3079: return "ProjStdParallel2GeoKey";
    case 3080: return "ProjNatOriginLongGeoKey";
    case 3081: return "ProjNatOriginLatGeoKey";
    case 3082: return "ProjFalseEastingGeoKey";
    case 3083: return "ProjFalseNorthingGeoKey";
    case 3084: return "ProjFalseOriginLongGeoKey";
    case 3085: return "ProjFalseOriginLatGeoKey";
    case 3086: return "ProjFalseOriginEastingGeoKey";
    case 3087: return "ProjFalseOriginNorthingGeoKey";
    case 3088: return "ProjCenterLongGeoKey";
    case 3089: return "ProjCenterLatGeoKey";
    case 3090: return "ProjCenterEastingGeoKey";
    case 3091: return "ProjCenterNorthingGeoKey";
    case 3092: return "ProjScaleAtNatOriginGeoKey";
    case 3093: return "ProjScaleAtCenterGeoKey";
    case 3094: return "ProjAzimuthAngleGeoKey";
    case 3095: return "ProjStraightVertPoleLongGeoKey";
    case 4096: return "VerticalCSTypeGeoKey";
    case 4097: return "VerticalCitationGeoKey";
    case 4098: return "VerticalDatumGeoKey";
    case 4099: return "VerticalUnitsGeoKey";
  }
  return nullptr;
}

// The CRS VLR's description (LasHeaderInfo::crs): the WKT's first quoted name, else the
// GeoTIFF key directory's keys (four uint16 a key: id, location, count, value; location 0:
// the value is the key's, else it lies in another record and is not shown).
std::string describe_crs(std::span<const char> b, const std::vector<LasVlr>& vlrs) {
  for (const LasVlr& v : vlrs) {
    if (v.user_id != "LASF_Projection" || v.record_id != 2112) continue;
    const std::string wkt = text(b.data() + v.data_offset, v.data_bytes);
    const std::size_t open = wkt.find('"'), close = open == std::string::npos ? open : wkt.find('"', open + 1);
    if (close != std::string::npos) return "WKT: " + wkt.substr(open + 1, close - open - 1);
    return "WKT: (no name)";
  }
  for (const LasVlr& v : vlrs) {
    if (v.user_id != "LASF_Projection" || v.record_id != 34735 || v.data_bytes < 8) continue;
    const char* p = b.data() + v.data_offset;
    const std::size_t keys = std::min<std::size_t>(load<std::uint16_t>(p + 6), v.data_bytes / 8 - 1);
    std::string s = "GeoTIFF keys:";
    for (std::size_t k = 0; k < keys; ++k) {
      const char* key = p + 8 * (k + 1);
      const std::uint16_t id = load<std::uint16_t>(key), location = load<std::uint16_t>(key + 2);
      const char* n = geokey_name(id);
      s += (k ? ", " : " ") + (n ? std::string(n) : "key " + std::to_string(id));
      if (location == 0) s += "=" + std::to_string(load<std::uint16_t>(key + 6));
    }
    return s;
  }
  return "";
}

StatusOr<Header> parse_header(std::span<const char> b, const std::string& name) {
  auto fail = [&](std::size_t at, const std::string& what) { return error_at(name, at, what); };
  if (b.empty()) return fail(0, "empty file, not a LAS file");
  if (b.size() < 4 || std::memcmp(b.data(), "LASF", 4) != 0)
    return fail(0, "not a LAS file (does not start with \"LASF\")");
  if (b.size() < kMinHeader)
    return fail(b.size(), "file ends inside the LAS header (" + std::to_string(kMinHeader) + " bytes needed, " +
                              std::to_string(b.size()) + " present)");
  Header h;
  LasHeaderInfo& info = h.info;
  const int major = std::uint8_t(b[kVersionMajor]), minor = std::uint8_t(b[kVersionMinor]);
  if (major != 1 || minor > 4)
    return fail(kVersionMajor, "LAS version " + std::to_string(major) + "." + std::to_string(minor) +
                                   " is not supported (1.0 to 1.4)");
  info.version_major = major;
  info.version_minor = minor;
  const std::size_t min_header = minor >= 4 ? kMinHeader14 : kMinHeader;
  h.header_size = load<std::uint16_t>(b.data() + kHeaderSize);
  if (h.header_size < min_header)
    return fail(kHeaderSize, "header size " + std::to_string(h.header_size) + " is smaller than LAS 1." +
                                 std::to_string(minor) + "'s " + std::to_string(min_header) + " bytes");
  if (h.header_size > b.size())
    return fail(kHeaderSize, "header size " + std::to_string(h.header_size) + " is past the end of the file (" +
                                 std::to_string(b.size()) + " bytes; truncated?)");

  h.data_offset = load<std::uint32_t>(b.data() + kPointOffset);
  if (h.data_offset < h.header_size)
    return fail(kPointOffset, "offset to point data " + std::to_string(h.data_offset) + " lies inside the " +
                                  std::to_string(h.header_size) + "-byte header");
  if (h.data_offset > b.size())
    return fail(kPointOffset, "offset to point data " + std::to_string(h.data_offset) +
                                  " is past the end of the file (" + std::to_string(b.size()) + " bytes; truncated?)");
  h.vlr_count = load<std::uint32_t>(b.data() + kVlrCount);

  const int raw_format = std::uint8_t(b[kPointFormat]);
  // LASzip marks a compressed file by setting bit 7 (and bit 6) of the format; the point
  // records are then an LAZ stream, not LAS records.
  info.compressed = (raw_format & 0xC0) != 0;
  info.format = raw_format & 0x3F;
  if (info.format >= kFormats)
    return fail(kPointFormat, "point data format " + std::to_string(info.format) + " is not supported (0 to 10)");
  h.layout = &kLayouts[info.format];
  info.record_length = load<std::uint16_t>(b.data() + kRecordLength);
  if (info.record_length < h.layout->min_record)
    return fail(kRecordLength, "point record length " + std::to_string(info.record_length) + " is smaller than format " +
                                   std::to_string(info.format) + "'s " + std::to_string(h.layout->min_record) + " bytes");
  info.extra_bytes = info.record_length - h.layout->min_record;

  info.count = load<std::uint32_t>(b.data() + kLegacyCount);
  std::size_t count_at = kLegacyCount;
  for (std::size_t r = 0; r < 5; ++r) info.points_by_return[r] = load<std::uint32_t>(b.data() + kLegacyByReturn + 4 * r);
  if (minor >= 4) {
    const std::uint64_t count64 = load<std::uint64_t>(b.data() + kCount64);
    if (info.count == 0) {
      info.count = count64;
      count_at = kCount64;
    } else if (count64 != 0 && count64 != info.count) {
      return fail(kCount64, "point count " + std::to_string(count64) + " disagrees with the legacy count " +
                                std::to_string(info.count) + " at byte " + std::to_string(kLegacyCount));
    }
    if (load<std::uint64_t>(b.data() + kByReturn64) != 0 || count64 != 0)
      for (std::size_t r = 0; r < 15; ++r) info.points_by_return[r] = load<std::uint64_t>(b.data() + kByReturn64 + 8 * r);
  }
  if (info.count == 0) return fail(count_at, "the file has zero points");
  // Uncompressed records are checked against the bytes here; compressed ones by the LAZ
  // decoder against its chunk table.
  const std::size_t remain = b.size() - h.data_offset;
  if (!info.compressed && info.count > remain / info.record_length)
    return fail(count_at, "header declares " + std::to_string(info.count) + " points of " +
                              std::to_string(info.record_length) + " bytes but only " + std::to_string(remain) +
                              " bytes follow the point data offset (file truncated?)");

  static const char* axis = "XYZ";
  for (int k = 0; k < 3; ++k) {
    double& scale = info.quantization.scale[std::size_t(k)];
    double& offset = info.quantization.offset[std::size_t(k)];
    scale = load<double>(b.data() + kScale + 8 * std::size_t(k));
    offset = load<double>(b.data() + kOffset + 8 * std::size_t(k));
    if (!std::isfinite(scale) || scale == 0.0)
      return fail(kScale + 8 * std::size_t(k), std::string(1, axis[k]) + " scale " + num(scale) + " is not a nonzero finite number");
    if (!std::isfinite(offset))
      return fail(kOffset + 8 * std::size_t(k), std::string(1, axis[k]) + " offset " + num(offset) + " is not finite");
    // Then every int32 coordinate maps to a finite double: no point is ever dropped.
    if (!std::isfinite(std::abs(scale) * 2147483648.0 + std::abs(offset)))
      return fail(kScale + 8 * std::size_t(k), std::string(1, axis[k]) + " scale " + num(scale) + " and offset " +
                                                   num(offset) + " overflow double coordinates");
    info.max[std::size_t(k)] = load<double>(b.data() + kMaxX + 16 * std::size_t(k));
    info.min[std::size_t(k)] = load<double>(b.data() + kMaxX + 16 * std::size_t(k) + 8);
  }
  info.system_id = text(b.data() + kSystemId, 32);
  info.software = text(b.data() + kSoftware, 32);
  PX_RETURN_IF_ERROR(read_vlrs(b, name, h));
  PX_RETURN_IF_ERROR(read_extra_fields(b, name, h));
  info.crs = describe_crs(b, info.vlrs);
  return h;
}

// n elements, their pages mapped in huge pages up front (file_io.h: fresh memory costs its
// faults more than the conversion costs).
template <typename T>
void fresh(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
  prepare_pages(v.data(), n * sizeof(T));
  v.resize(n);
}

// The cloud's columns for n points of format info.format's (empty ones stay empty).
PointCloud make_cloud(const LasHeaderInfo& info, std::size_t n) {
  const Layout& layout = kLayouts[info.format];
  PointCloud c;
  for (auto* v : {&c.x, &c.y, &c.z, &c.intensity, &c.scan_angle}) fresh(*v, n);
  for (auto* v : {&c.classification, &c.class_flags, &c.return_number, &c.return_count}) fresh(*v, n);
  if (layout.gps_at) fresh(c.gps_time, n);
  if (layout.rgb_at) {
    fresh(c.color, n);
    fresh(c.color16, n);
    c.has_file_color = true;  // the file has RGB (even if all black: scene/color.h ignores a constant one)
  }
  if (layout.nir_at) fresh(c.nir, n);
  c.up = Axis::Z;  // LAS coordinates are easting, northing, elevation
  c.quantization = info.quantization;
  return c;
}

// Records [0, n) at rec (stride bytes apart), of point data format F, into the cloud's points
// [at, at + n): positions, intensity, the LiDAR columns and, where F has RGB, the colour as
// stored and as its high byte. Returns the bitwise OR of every colour value read, which tells
// 8-bit-stored RGB apart. Independent ranges convert concurrently.
template <int F>
std::uint32_t convert_records(const char* rec, std::size_t n, std::size_t stride, PointCloud& c, std::size_t at) {
  constexpr Layout L = kLayouts[F];
  const Quantization& q = *c.quantization;
  const double sx = q.scale[0], sy = q.scale[1], sz = q.scale[2], ox = q.offset[0] - c.origin[0], oy = q.offset[1] - c.origin[1],
               oz = q.offset[2] - c.origin[2];
  float* X = c.x.data() + at;
  float* Y = c.y.data() + at;
  float* Z = c.z.data() + at;
  float* I = c.intensity.data() + at;
  std::uint8_t* cls = c.classification.data() + at;
  std::uint8_t* flags = c.class_flags.data() + at;
  std::uint8_t* ret = c.return_number.data() + at;
  std::uint8_t* rets = c.return_count.data() + at;
  float* angle = c.scan_angle.data() + at;
  double* gps = L.gps_at ? c.gps_time.data() + at : nullptr;
  Rgba8* C = L.rgb_at ? c.color.data() + at : nullptr;
  Rgb16* C16 = L.rgb_at ? c.color16.data() + at : nullptr;
  std::uint16_t* nir = L.nir_at ? c.nir.data() + at : nullptr;
  std::uint32_t seen = 0;
  for (std::size_t i = 0; i < n; ++i, rec += stride) {
    // (the offset minus the origin taken in double first: a georeferenced offset cancels)
    X[i] = float(double(load<std::int32_t>(rec)) * sx + ox);
    Y[i] = float(double(load<std::int32_t>(rec + 4)) * sy + oy);
    Z[i] = float(double(load<std::int32_t>(rec + 8)) * sz + oz);
    I[i] = float(load<std::uint16_t>(rec + kIntensityAt));
    const std::uint8_t b14 = std::uint8_t(rec[14]), b15 = std::uint8_t(rec[15]);
    if constexpr (L.legacy) {
      ret[i] = b14 & 7;
      rets[i] = (b14 >> 3) & 7;
      cls[i] = b15 & 31;
      flags[i] = b15 >> 5;  // synthetic, key-point, withheld: ClassFlag's bits 0-2
      angle[i] = float(std::int8_t(rec[16]));
    } else {
      ret[i] = b14 & 15;
      rets[i] = b14 >> 4;
      flags[i] = b15 & 15;
      cls[i] = std::uint8_t(rec[16]);
      angle[i] = float(load<std::int16_t>(rec + 18)) * 0.006f;
    }
    if constexpr (L.gps_at != 0) gps[i] = load<double>(rec + L.gps_at);
    if constexpr (L.rgb_at != 0) {
      const Rgb16 v{load<std::uint16_t>(rec + L.rgb_at), load<std::uint16_t>(rec + L.rgb_at + 2),
                    load<std::uint16_t>(rec + L.rgb_at + 4)};
      seen |= std::uint32_t(v.r | v.g | v.b);
      C16[i] = v;
      C[i] = pack_rgba(std::uint8_t(v.r >> 8), std::uint8_t(v.g >> 8), std::uint8_t(v.b >> 8));
    }
    if constexpr (L.nir_at != 0) nir[i] = load<std::uint16_t>(rec + L.nir_at);
  }
  return seen;
}

using ConvertFn = std::uint32_t (*)(const char*, std::size_t, std::size_t, PointCloud&, std::size_t);
constexpr ConvertFn kConvert[kFormats] = {convert_records<0>, convert_records<1>, convert_records<2>, convert_records<3>,
                                          convert_records<4>, convert_records<5>, convert_records<6>, convert_records<7>,
                                          convert_records<8>, convert_records<9>, convert_records<10>};

// The origin: the first record's point, exactly (the header's scale and offset keep it finite).
void set_origin(const char* first_record, PointCloud& c) {
  for (std::size_t k = 0; k < 3; ++k)
    c.origin[k] = double(load<std::int32_t>(first_record + 4 * k)) * c.quantization->scale[k] + c.quantization->offset[k];
}

// LAS colour is 16-bit, but many writers store 8-bit values unscaled: if no value exceeds
// 255 (seen, the OR of them all), the file is 8-bit and its values are used as they are.
void finish_color(PointCloud& c, std::uint32_t seen) {
  if (c.color16.empty() || seen > 255) return;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, c.size(), 1 << 16), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      const Rgb16 v = c.color16[i];
      c.color[i] = pack_rgba(std::uint8_t(v.r), std::uint8_t(v.g), std::uint8_t(v.b));
    }
  });
}

LasFacts facts_of(const Header& h) {
  return {h.header_size, h.vlr_count, h.data_offset, h.info.count, h.info.format, h.info.record_length};
}

// The compressed path: the chunk table's chunks, in file order (decode_laz_chunks).
StatusOr<PointCloud> parse_laz(std::span<const char> bytes, const Header& h, const std::string& name) {
  PX_ASSIGN_OR_RETURN(const LazDecoder laz, LazDecoder::open(bytes, facts_of(h), name));
  const std::size_t n = std::size_t(h.info.count);
  std::uint64_t listed = 0;
  for (const LazChunk& k : laz.chunks()) {
    if (k.first_point != listed || k.points > n - listed)
      return error_at(name, h.data_offset, "the LAZ chunk table's chunks hold points " + std::to_string(k.first_point) + ".." +
                                               std::to_string(k.first_point + k.points) + " of the header's " + std::to_string(n));
    listed += k.points;
  }
  if (listed != n)
    return error_at(name, h.data_offset, "the LAZ chunk table holds " + std::to_string(listed) + " points, the header " + std::to_string(n));
  return decode_laz_chunks(h.info, laz, laz.chunks());
}

}  // namespace

StatusOr<LasFile> open_las(std::span<const char> bytes, const std::string& name) {
  PX_ASSIGN_OR_RETURN(Header h, parse_header(bytes, name));
  const LasFacts facts = facts_of(h);
  return LasFile{std::move(h.info), facts};
}

StatusOr<PointCloud> decode_laz_chunks(const LasHeaderInfo& header, const LazDecoder& laz, std::span<const LazChunk> chunks,
                                       const std::array<double, 3>* origin) {
  PX_ASSERT(header.format >= 0 && header.format < kFormats && header.record_length >= kLayouts[header.format].min_record);
  const std::size_t stride = header.record_length;
  std::size_t n = 0;
  std::vector<std::size_t> first(chunks.size());  // each chunk's first point in the cloud
  for (std::size_t i = 0; i < chunks.size(); ++i) {
    PX_RETURN_IF_ERROR(laz.check(chunks[i]));  // inside the file, its points backed by its bytes: before allocating
    first[i] = n;
    n += std::size_t(chunks[i].points);
  }
  PointCloud c = make_cloud(header, n);
  if (origin) c.origin = *origin;
  if (n == 0) return c;
  tbb::enumerable_thread_specific<std::vector<char>> scratch;
  std::atomic<std::uint32_t> seen{0};
  std::vector<Status> failed(chunks.size());
  std::size_t lead = 0;  // the first chunk with points
  while (chunks[lead].points == 0) ++lead;
  auto run = [&](std::size_t i) {
    const LazChunk& k = chunks[i];
    std::vector<char>& records = scratch.local();
    records.resize(std::size_t(k.points) * stride);
    failed[i] = laz.decode(k, records);
    if (!failed[i].ok()) return;
    if (i == lead && !origin) set_origin(records.data(), c);
    seen.fetch_or(kConvert[header.format](records.data(), std::size_t(k.points), stride, c, first[i]));
  };
  run(lead);  // alone: the origin is its first point
  if (!failed[lead].ok()) return failed[lead];
  tbb::parallel_for(std::size_t(0), chunks.size(), [&](std::size_t i) {
    if (i != lead) run(i);
  });
  for (Status& s : failed)
    if (!s.ok()) return s;
  finish_color(c, seen.load());
  return c;
}

StatusOr<LasHeaderInfo> read_las_header(std::span<const char> bytes, const std::string& name) {
  PX_ASSIGN_OR_RETURN(Header h, parse_header(bytes, name));
  if (h.info.compressed) {
    PX_ASSIGN_OR_RETURN(const LazDecoder laz, LazDecoder::open(bytes, facts_of(h), name));
    h.info.laz_compressor = laz.compressor();
    h.info.laz_chunks = laz.chunks().size();
  }
  return std::move(h.info);
}

StatusOr<PointCloud> parse_las(std::span<const char> bytes, const std::string& name) {
  PX_ASSIGN_OR_RETURN(Header h, parse_header(bytes, name));
  if (h.info.compressed) return parse_laz(bytes, h, name);
  const char* rec = bytes.data() + h.data_offset;
  const std::size_t n = std::size_t(h.info.count), stride = h.info.record_length;  // backed by the file: checked in parse_header
  PointCloud c = make_cloud(h.info, n);
  set_origin(rec, c);
  // Blocks of records converted in parallel (each writes its own range of every column).
  constexpr std::size_t kBlock = 1 << 16;
  std::atomic<std::uint32_t> seen{0};
  const ConvertFn convert = kConvert[h.info.format];
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kBlock), [&](const tbb::blocked_range<std::size_t>& r) {
    seen.fetch_or(convert(rec + r.begin() * stride, r.size(), stride, c, r.begin()), std::memory_order_relaxed);
  });
  finish_color(c, seen.load());
  return c;
}

const char* las_class_name(int c) {
  static const char* const kNames[19] = {"never classified", "unclassified", "ground", "low vegetation", "medium vegetation",
                                         "high vegetation", "building", "low point (noise)", "reserved", "water", "rail",
                                         "road surface", "reserved", "wire guard (shield)", "wire conductor (phase)",
                                         "transmission tower", "wire-structure connector", "bridge deck", "high noise"};
  if (c >= 0 && c < 19) return kNames[c];
  return c < 64 ? "reserved" : "user defined";
}

}  // namespace px
