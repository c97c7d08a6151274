#include "io/las.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <vector>

#include <gtest/gtest.h>

#include "io/cloud_io.h"
#include "io/file_io.h"

namespace px {
namespace {

struct LasPoint {
  std::int32_t x = 0, y = 0, z = 0;
  std::uint16_t intensity = 0, r = 0, g = 0, b = 0;
  std::uint8_t cls = 0, flags = 0, ret = 1, rets = 1;  // flags: synthetic, key-point, withheld, overlap (bits 0-3)
  std::int16_t angle = 0;                              // legacy: whole degrees (int8); 6-10: units of 0.006 degrees
  double gps = 0;
};

// What a LAS file holds, written by write_las below as the ASPRS spec lays it out.
struct LasSpec {
  int minor = 2;               // LAS 1.minor
  int format = 0;              // point data format 0..10 (more to test refusals)
  int extra = 0;               // extra bytes per record
  int vlr_bytes = 0;           // bytes between the header and the points after the VLRs (not parsed)
  std::string vlrs;            // whole VLRs (vlr() below), counted in the header
  bool legacy_count = true;    // 1.4: also fill the 32-bit count
  double scale[3] = {0.001, 0.001, 0.001};
  double offset[3] = {500000.0, 4000000.0, 0.0};
  std::vector<LasPoint> points;
};

template <typename T>
void put_at(std::string& s, std::size_t at, T v) {
  std::memcpy(s.data() + at, &v, sizeof v);
}

// Each format's minimum record, GPS time's and RGB's byte (0: none), as the ASPRS spec lays
// them out (LAS 1.4 R15 tables 7-17).
constexpr int kMinRecord[11] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};
constexpr int kGpsAt[11] = {0, 20, 0, 20, 20, 20, 22, 22, 22, 22, 22};
constexpr int kRgbAt[11] = {0, 0, 20, 28, 0, 28, 0, 30, 30, 0, 30};

std::string write_las(const LasSpec& spec) {
  const std::size_t header = spec.minor >= 4 ? 375 : spec.minor == 3 ? 235 : 227;
  const int f = spec.format <= 10 ? spec.format : spec.format & 3;
  const std::size_t record = std::size_t(kMinRecord[f] + spec.extra);
  std::string s(header, '\0');
  s += spec.vlrs;
  s += std::string(std::size_t(spec.vlr_bytes), '\0');
  std::memcpy(s.data(), "LASF", 4);
  s[24] = 1;
  s[25] = char(spec.minor);
  std::memcpy(s.data() + 26, "parallax test", 13);
  put_at<std::uint16_t>(s, 94, std::uint16_t(header));
  put_at<std::uint32_t>(s, 96, std::uint32_t(s.size()));
  std::uint32_t vlr_count = 0;
  for (std::size_t at = 0; at < spec.vlrs.size(); ++vlr_count) {
    std::uint16_t length;
    std::memcpy(&length, spec.vlrs.data() + at + 20, 2);
    at += 54 + length;
  }
  put_at<std::uint32_t>(s, 100, vlr_count);
  s[104] = char(spec.format);
  put_at<std::uint16_t>(s, 105, std::uint16_t(record));
  const auto n = std::uint32_t(spec.points.size());
  if (spec.minor < 4 || spec.legacy_count) put_at<std::uint32_t>(s, 107, n);
  for (int k = 0; k < 3; ++k) {
    put_at<double>(s, 131 + 8 * std::size_t(k), spec.scale[k]);
    put_at<double>(s, 155 + 8 * std::size_t(k), spec.offset[k]);
  }
  if (spec.minor >= 4) put_at<std::uint64_t>(s, 247, n);
  for (const LasPoint& p : spec.points) {
    std::string rec(record, char(0xAB));  // extra bytes: anything
    put_at(rec, 0, p.x);
    put_at(rec, 4, p.y);
    put_at(rec, 8, p.z);
    put_at(rec, 12, p.intensity);
    if (f <= 5) {  // legacy: returns 3 + 3 bits (scan direction, edge: set, to be ignored), class 5 bits + 3 flags
      rec[14] = char(p.ret | p.rets << 3 | 0xC0);
      rec[15] = char(p.cls | (p.flags & 7) << 5);
      rec[16] = char(std::int8_t(p.angle));
    } else {  // 1.4: returns 4 + 4 bits, 4 flags then channel, direction, edge; the class a whole byte
      rec[14] = char(p.ret | p.rets << 4);
      rec[15] = char(p.flags | 0xF0);
      rec[16] = char(p.cls);
      put_at(rec, 18, p.angle);
    }
    if (kGpsAt[f]) put_at(rec, std::size_t(kGpsAt[f]), p.gps);
    if (const std::size_t rgb = std::size_t(kRgbAt[f])) {
      put_at(rec, rgb, p.r);
      put_at(rec, rgb + 2, p.g);
      put_at(rec, rgb + 4, p.b);
    }
    s += rec;
  }
  return s;
}

std::span<const char> bytes_of(const std::string& s) { return {s.data(), s.size()}; }

// A VLR as LAS 1.4 R15 table 15 lays it out: reserved, user id (16), record id, length
// after the header, description (32), then the payload.
std::string vlr(const std::string& user, std::uint16_t record, const std::string& payload, const std::string& description = "") {
  std::string v(54, '\0');
  std::memcpy(v.data() + 2, user.data(), std::min<std::size_t>(16, user.size()));
  put_at(v, 18, record);
  put_at(v, 20, std::uint16_t(payload.size()));
  std::memcpy(v.data() + 22, description.data(), std::min<std::size_t>(32, description.size()));
  return v + payload;
}

// One field of the extra bytes VLR (192 bytes: type at 2, options at 3, name at 4, description at 160).
std::string extra_field(int type, const std::string& name, const std::string& description, int options = 0) {
  std::string f(192, '\0');
  f[2] = char(type);
  f[3] = char(options);
  std::memcpy(f.data() + 4, name.data(), name.size());
  std::memcpy(f.data() + 160, description.data(), description.size());
  return f;
}

double world(const PointCloud& c, int axis, std::size_t i) {
  const std::vector<float>& v = axis == 0 ? c.x : axis == 1 ? c.y : c.z;
  return c.origin[std::size_t(axis)] + double(v[i]);
}

// A small survey patch, 40 m across, with millimetre detail.
std::vector<LasPoint> survey_points() {
  return {{1234, 5678, 101001, 100, 65535, 0, 32768, 2, 0, 1, 1, -12, 1000.25},
          {-17891, 23457, 99999, 2000, 256 * 10, 256 * 20, 256 * 30, 5, 1, 1, 3, 0, 1000.5},
          {22222, -9876, 120345, 0, 0, 65535, 0, 31, 7, 2, 3, 45, 1001.0},
          {1, 2, 3, 65535, 512, 1024, 65280, 6, 4, 3, 3, 90, 123456789.125}};
}

TEST(LasRead, AllFormatsAndVersionsWithExtraBytes) {
  for (int minor : {2, 3, 4})
    for (int format = 0; format <= 10; ++format)
      for (int extra : {0, 7}) {
        if (format > 5 && minor < 4) continue;  // formats 6-10 are LAS 1.4's
        LasSpec spec;
        spec.minor = minor;
        spec.format = format;
        spec.extra = extra;
        spec.vlr_bytes = 54;
        spec.legacy_count = minor != 4 || extra == 0;  // 1.4 files may leave the legacy count 0
        spec.points = survey_points();
        const std::string file = write_las(spec);
        const std::string what = "1." + std::to_string(minor) + " format " + std::to_string(format) + " extra " + std::to_string(extra);
        StatusOr<PointCloud> r = parse_las(bytes_of(file), "a.las");
        ASSERT_TRUE(r.ok()) << what << ": " << r.status().message();
        const PointCloud& c = r.value();
        ASSERT_EQ(c.size(), spec.points.size()) << what;
        EXPECT_EQ(c.dropped, 0u);
        for (std::size_t i = 0; i < c.size(); ++i)
          for (int k = 0; k < 3; ++k) {
            const LasPoint& p = spec.points[i];
            const std::int32_t v = k == 0 ? p.x : k == 1 ? p.y : p.z;
            EXPECT_NEAR(world(c, k, i), v * 0.001 + spec.offset[k], 4e-6) << what << " point " << i << " axis " << k;
          }
        EXPECT_EQ(c.up, Axis::Z) << what;
        // Every format's intensity is its own attribute, as stored (not grey colour).
        ASSERT_EQ(c.intensity.size(), c.size()) << what;
        for (std::size_t i = 0; i < c.size(); ++i) EXPECT_EQ(c.intensity[i], float(spec.points[i].intensity)) << what << " " << i;
        if (kRgbAt[format]) {  // 16-bit RGB kept, and to 8 bits
          ASSERT_TRUE(c.has_file_color) << what;
          ASSERT_EQ(c.color.size(), c.size());
          EXPECT_EQ(c.color[0], pack_rgba(255, 0, 128)) << what;
          EXPECT_EQ(c.color[1], pack_rgba(10, 20, 30)) << what;
          EXPECT_EQ(c.color[3], pack_rgba(2, 4, 255)) << what;
          ASSERT_EQ(c.color16.size(), c.size()) << what;
          EXPECT_EQ(c.color16[3], (Rgb16{512, 1024, 65280})) << what;
        } else {  // no RGB: no colour
          EXPECT_FALSE(c.has_file_color) << what;
          EXPECT_TRUE(c.color.empty()) << what;
          EXPECT_TRUE(c.color16.empty()) << what;
        }
        // The LiDAR columns.
        ASSERT_EQ(c.classification.size(), c.size()) << what;
        ASSERT_EQ(c.class_flags.size(), c.size()) << what;
        ASSERT_EQ(c.return_number.size(), c.size()) << what;
        ASSERT_EQ(c.return_count.size(), c.size()) << what;
        ASSERT_EQ(c.scan_angle.size(), c.size()) << what;
        const bool legacy = format <= 5;
        for (std::size_t i = 0; i < c.size(); ++i) {
          const LasPoint& p = spec.points[i];
          EXPECT_EQ(c.classification[i], p.cls) << what << " " << i;
          EXPECT_EQ(c.class_flags[i], legacy ? p.flags & 7 : p.flags) << what << " " << i;
          EXPECT_EQ(c.return_number[i], p.ret) << what << " " << i;
          EXPECT_EQ(c.return_count[i], p.rets) << what << " " << i;
          EXPECT_FLOAT_EQ(c.scan_angle[i], legacy ? float(p.angle) : float(p.angle) * 0.006f) << what << " " << i;
        }
        if (kGpsAt[format]) {
          ASSERT_EQ(c.gps_time.size(), c.size()) << what;
          for (std::size_t i = 0; i < c.size(); ++i) EXPECT_EQ(c.gps_time[i], spec.points[i].gps) << what << " " << i;
        } else {
          EXPECT_TRUE(c.gps_time.empty()) << what;
        }
        ASSERT_TRUE(c.quantization.has_value()) << what;
        EXPECT_EQ(c.quantization->scale, (std::array<double, 3>{0.001, 0.001, 0.001})) << what;
        EXPECT_EQ(c.quantization->offset, (std::array<double, 3>{500000.0, 4000000.0, 0.0})) << what;
      }
}

TEST(LasRead, GeoreferencedMillimetresSurviveTheFloatOffsets) {
  LasSpec spec;
  spec.format = 1;
  spec.offset[0] = 512345.0;
  spec.offset[1] = 4012345.0;
  spec.offset[2] = 100.0;
  // Millimetre steps across a 1 km scan.
  for (int i = 0; i < 1000; ++i)
    spec.points.push_back({i * 1001 - 300000, 500000 - i * 999, (i * 37) % 20000, std::uint16_t(i)});
  spec.points.push_back({700000, 0, 0});  // two points a millimetre apart, 1 km from the origin
  spec.points.push_back({700001, 0, 0});
  StatusOr<PointCloud> r = parse_las(bytes_of(write_las(spec)), "geo.las");
  ASSERT_TRUE(r.ok()) << r.status().message();
  const PointCloud& c = r.value();
  ASSERT_EQ(c.size(), 1002u);
  // The origin is the first point, exactly as the file gives it.
  EXPECT_DOUBLE_EQ(c.origin[0], -300000 * 0.001 + 512345.0);
  EXPECT_DOUBLE_EQ(c.origin[1], 500000 * 0.001 + 4012345.0);
  EXPECT_EQ(c.x[0], 0.0f);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const LasPoint& p = spec.points[i];
    const double want[3] = {p.x * 0.001 + 512345.0, p.y * 0.001 + 4012345.0, p.z * 0.001 + 100.0};
    for (int k = 0; k < 3; ++k) {
      // Within half a float ulp of the offset (1 km: 3e-5 m), far below the file's millimetre.
      const double off = want[k] - c.origin[std::size_t(k)];
      const double half_ulp = 0.5 * std::abs(double(std::nextafter(float(off), 1e30f)) - double(float(off))) + 1e-9;
      EXPECT_NEAR(world(c, k, i), want[k], half_ulp) << i << "," << k;
    }
  }
  EXPECT_NEAR(world(c, 0, 1001) - world(c, 0, 1000), 0.001, 1e-4);
}

TEST(LasRead, EightBitColourIsDetected) {
  LasSpec spec;
  spec.format = 3;
  spec.points = {{0, 0, 0, 0, 255, 0, 17}, {1, 1, 1, 0, 10, 200, 128}};
  StatusOr<PointCloud> r = parse_las(bytes_of(write_las(spec)), "rgb8.las");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().color[0], pack_rgba(255, 0, 17));
  EXPECT_EQ(r.value().color[1], pack_rgba(10, 200, 128));
  // One value above 255 makes the whole file 16-bit.
  spec.points.push_back({2, 2, 2, 0, 256, 0, 0});
  r = parse_las(bytes_of(write_las(spec)), "rgb16.las");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().color[0], pack_rgba(0, 0, 0));
  EXPECT_EQ(r.value().color[2], pack_rgba(1, 0, 0));
}

TEST(LasRead, ZeroIntensityIsKeptAndGivesNoColour) {
  LasSpec spec;
  spec.format = 0;
  spec.points = {{0, 0, 0}, {5, 5, 5}};
  StatusOr<PointCloud> r = parse_las(bytes_of(write_las(spec)), "dark.las");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_FALSE(r.value().has_file_color);
  EXPECT_TRUE(r.value().color.empty());
  EXPECT_EQ(r.value().intensity, (std::vector<float>{0.0f, 0.0f}));
  // RGB formats have colour even when it is black.
  spec.format = 2;
  r = parse_las(bytes_of(write_las(spec)), "black.las");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r.value().has_file_color);
  EXPECT_EQ(r.value().color[1], pack_rgba(0, 0, 0));
}

TEST(LasRead, ReadCloudDispatchesByMagic) {
  LasSpec spec;
  spec.format = 2;
  spec.points = survey_points();
  const std::string path = (std::filesystem::temp_directory_path() / "px_las_test_cloud.bin").string();  // no .las
  ASSERT_TRUE(write_file_atomic(path, [&](std::FILE* f) {
                const std::string s = write_las(spec);
                std::fwrite(s.data(), 1, s.size(), f);
                return ok_status();
              }).ok());
  StatusOr<LoadedCloud> r = read_cloud(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().format, CloudFormat::Las);
  EXPECT_EQ(r.value().cloud.size(), 4u);
  std::filesystem::remove(path);
}

std::string patched(std::string s, std::size_t at, const void* v, std::size_t n) {
  std::memcpy(s.data() + at, v, n);
  return s;
}
template <typename T>
std::string with(const std::string& s, std::size_t at, T v) { return patched(s, at, &v, sizeof v); }

TEST(LasRead, MalformedFilesGiveOneLineErrors) {
  LasSpec spec;
  spec.points = survey_points();
  const std::string good = write_las(spec);  // 1.2, format 0: 227 + 4 x 20 bytes
  spec.minor = 4;
  const std::string good14 = write_las(spec);  // 375 + 4 x 20 bytes
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case { std::string bytes, expect; };
  const Case cases[] = {
      {"", "bad.las: byte 0: empty file, not a LAS file"},
      {"LAS", "bad.las: byte 0: not a LAS file (does not start with \"LASF\")"},
      {"ply\nformat ascii 1.0\n", "bad.las: byte 0: not a LAS file (does not start with \"LASF\")"},
      {good.substr(0, 100), "bad.las: byte 100: file ends inside the LAS header (227 bytes needed, 100 present)"},
      {with<std::uint8_t>(good, 24, 2), "bad.las: byte 24: LAS version 2.2 is not supported (1.0 to 1.4)"},
      {with<std::uint8_t>(good, 25, 5), "bad.las: byte 24: LAS version 1.5 is not supported (1.0 to 1.4)"},
      {with<std::uint16_t>(good, 94, 200), "bad.las: byte 94: header size 200 is smaller than LAS 1.2's 227 bytes"},
      {with<std::uint16_t>(good14, 94, 227), "bad.las: byte 94: header size 227 is smaller than LAS 1.4's 375 bytes"},
      {with<std::uint8_t>(good, 25, 4), "bad.las: byte 94: header size 227 is smaller than LAS 1.4's 375 bytes"},
      {with<std::uint16_t>(good.substr(0, 300), 94, 400), "bad.las: byte 94: header size 400 is past the end of the file (300 bytes; truncated?)"},
      {with<std::uint32_t>(good, 96, 100000), "bad.las: byte 96: offset to point data 100000 is past the end of the file (307 bytes; truncated?)"},
      {with<std::uint32_t>(good, 96, 100), "bad.las: byte 96: offset to point data 100 lies inside the 227-byte header"},
      {with<std::uint8_t>(good, 104, 11), "bad.las: byte 104: point data format 11 is not supported (0 to 10)"},
      {with<std::uint8_t>(good, 104, 5), "bad.las: byte 105: point record length 20 is smaller than format 5's 63 bytes"},
      {with<std::uint8_t>(good14, 104, 8), "bad.las: byte 105: point record length 20 is smaller than format 8's 38 bytes"},
      // LAZ (bit 7 of the format, LASzip's mark) without the LASzip VLR (io/laz.cpp's error)
      {with<std::uint8_t>(good, 104, 0x80 | 0), "bad.las: byte 227: no LASzip VLR (user id \"laszip encoded\", record 22204) among the file's 0 VLRs: not a LAZ file LASzip wrote"},
      {with<std::uint16_t>(with<std::uint8_t>(good, 104, 0xC0 | 7), 105, 36), "bad.las: byte 227: no LASzip VLR (user id \"laszip encoded\", record 22204) among the file's 0 VLRs: not a LAZ file LASzip wrote"},
      {with<std::uint16_t>(good, 105, 19), "bad.las: byte 105: point record length 19 is smaller than format 0's 20 bytes"},
      {with<std::uint16_t>(with<std::uint8_t>(good, 104, 3), 105, 26), "bad.las: byte 105: point record length 26 is smaller than format 3's 34 bytes"},
      {with<std::uint32_t>(good, 107, 5), "bad.las: byte 107: header declares 5 points of 20 bytes but only 80 bytes follow the point data offset (file truncated?)"},
      {with<std::uint32_t>(good, 107, 0xFFFFFFFFu), "bad.las: byte 107: header declares 4294967295 points of 20 bytes but only 80 bytes follow the point data offset (file truncated?)"},
      {with<std::uint64_t>(with<std::uint32_t>(good14, 107, 0), 247, 0xFFFFFFFFFFFFFFFFull), "bad.las: byte 247: header declares 18446744073709551615 points of 20 bytes but only 80 bytes follow the point data offset (file truncated?)"},
      {with<std::uint64_t>(good14, 247, 9), "bad.las: byte 247: point count 9 disagrees with the legacy count 4 at byte 107"},
      {good.substr(0, 227 + 79), "bad.las: byte 107: header declares 4 points of 20 bytes but only 79 bytes follow the point data offset (file truncated?)"},
      {with<std::uint32_t>(good, 107, 0), "bad.las: byte 107: the file has zero points"},
      {with<std::uint64_t>(with<std::uint32_t>(good14, 107, 0), 247, 0), "bad.las: byte 247: the file has zero points"},
      {with<double>(good, 131, 0.0), "bad.las: byte 131: X scale 0 is not a nonzero finite number"},
      {with<double>(good, 147, nan), "bad.las: byte 147: Z scale nan is not a nonzero finite number"},
      {with<double>(good, 163, -std::numeric_limits<double>::infinity()), "bad.las: byte 163: Y offset -inf is not finite"},
      {with<double>(good, 139, 1e300), "bad.las: byte 139: Y scale 1e+300 and offset 4e+06 overflow double coordinates"},
  };
  for (const Case& c : cases) {
    StatusOr<PointCloud> r = parse_las(bytes_of(c.bytes), "bad.las");
    ASSERT_FALSE(r.ok()) << c.expect;
    EXPECT_EQ(r.status().message(), c.expect);
  }
  ASSERT_TRUE(parse_las(bytes_of(good), "good.las").ok());
  ASSERT_TRUE(parse_las(bytes_of(good14), "good.las").ok());
}

TEST(LasRead, HeaderVlrsExtraBytesAndCrs) {
  LasSpec spec;
  spec.minor = 4;
  spec.format = 7;
  spec.extra = 7;  // a float "height" (4), a uint16 "echo width" (2) and an untyped byte
  spec.points = survey_points();
  const std::string wkt = "PROJCS[\"NAD83(2011) / UTM zone 10N\",GEOGCS[\"NAD83(2011)\"]]";
  spec.vlrs = vlr("LASF_Projection", 2112, wkt + '\0', "OGC WKT") +
              vlr("LASF_Spec", 4, extra_field(9, "height", "above ground") + extra_field(3, "echo width", "ns") + extra_field(0, "flags", "", 1));
  std::string file = write_las(spec);
  StatusOr<LasHeaderInfo> h = read_las_header(bytes_of(file), "v.las");
  ASSERT_TRUE(h.ok()) << h.status().message();
  EXPECT_EQ(h.value().version_minor, 4);
  EXPECT_EQ(h.value().format, 7);
  EXPECT_FALSE(h.value().compressed);
  EXPECT_EQ(h.value().record_length, 43u);
  EXPECT_EQ(h.value().extra_bytes, 7u);
  EXPECT_EQ(h.value().count, 4u);
  EXPECT_EQ(h.value().software, "");
  EXPECT_EQ(h.value().system_id, "parallax test");
  ASSERT_EQ(h.value().vlrs.size(), 2u);
  EXPECT_EQ(h.value().vlrs[0].user_id, "LASF_Projection");
  EXPECT_EQ(h.value().vlrs[0].record_id, 2112);
  EXPECT_EQ(h.value().vlrs[0].description, "OGC WKT");
  EXPECT_EQ(h.value().vlrs[0].data_offset, 375u + 54u);
  EXPECT_EQ(h.value().crs, "WKT: NAD83(2011) / UTM zone 10N");
  ASSERT_EQ(h.value().extra.size(), 3u);
  EXPECT_EQ(h.value().extra[0].name, "height");
  EXPECT_EQ(h.value().extra[0].description, "above ground");
  EXPECT_EQ(h.value().extra[0].bytes, 4u);
  EXPECT_EQ(h.value().extra[1].name, "echo width");
  EXPECT_EQ(h.value().extra[1].bytes, 2u);
  EXPECT_EQ(h.value().extra[2].bytes, 1u);
  EXPECT_TRUE(parse_las(bytes_of(file), "v.las").ok());

  // GeoTIFF keys: named, their inline values shown, not looked up.
  std::string keys(8 * 4, '\0');
  const std::uint16_t dir[16] = {1, 1, 0, 3, 1024, 0, 1, 1, 3072, 0, 1, 32610, 4099, 0, 1, 9001};
  std::memcpy(keys.data(), dir, sizeof dir);
  spec.vlrs = vlr("LASF_Projection", 34735, keys);
  h = read_las_header(bytes_of(write_las(spec)), "g.las");
  ASSERT_TRUE(h.ok()) << h.status().message();
  EXPECT_EQ(h.value().crs, "GeoTIFF keys: GTModelTypeGeoKey=1, ProjectedCSTypeGeoKey=32610, VerticalUnitsGeoKey=9001");
  spec.vlrs.clear();
  h = read_las_header(bytes_of(write_las(spec)), "n.las");
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(h.value().crs, "");

  // VLRs that do not fit, an extra bytes VLR describing more than the records hold.
  spec.vlrs = vlr("LASF_Projection", 2112, wkt);
  file = write_las(spec);
  const std::string long_vlr = with<std::uint16_t>(file, 375 + 20, 5000);
  EXPECT_EQ(parse_las(bytes_of(long_vlr), "bad.las").status().message(),
            "bad.las: byte 395: VLR 1's 5000 bytes run past the point data at byte " + std::to_string(375 + 54 + wkt.size()));
  const std::string many = with<std::uint32_t>(file, 100, 2);
  EXPECT_EQ(parse_las(bytes_of(many), "bad.las").status().message(),
            "bad.las: byte " + std::to_string(375 + 54 + wkt.size()) + ": VLR 2 of 2 does not fit before the point data at byte " +
                std::to_string(375 + 54 + wkt.size()));
  spec.vlrs = vlr("LASF_Spec", 4, extra_field(10, "too wide", ""));  // a double: 8 bytes, the records have 7
  EXPECT_EQ(parse_las(bytes_of(write_las(spec)), "bad.las").status().message(),
            "bad.las: byte 429: the extra bytes VLR describes 8 bytes a record, but records have 7 beyond point data format 7's");
  spec.vlrs = vlr("LASF_Spec", 4, extra_field(31, "odd", ""));
  EXPECT_EQ(parse_las(bytes_of(write_las(spec)), "bad.las").status().message(),
            "bad.las: byte 431: extra bytes field \"odd\" has data type 31 (0 to 30 exist)");
}

TEST(LasRead, EvlrsAfterThePoints) {
  LasSpec spec;
  spec.minor = 4;
  spec.format = 6;
  spec.points = survey_points();
  std::string file = write_las(spec);
  const std::size_t evlr_at = file.size();
  const std::string wkt = "COMPD_CS[\"NAD83 + NAVD88 height\"]";
  std::string e(60, '\0');
  std::memcpy(e.data() + 2, "LASF_Projection", 15);
  put_at(e, 18, std::uint16_t(2112));
  put_at(e, 20, std::uint64_t(wkt.size()));
  file += e + wkt;
  put_at(file, 235, std::uint64_t(evlr_at));
  put_at(file, 243, std::uint32_t(1));
  StatusOr<LasHeaderInfo> h = read_las_header(bytes_of(file), "e.las");
  ASSERT_TRUE(h.ok()) << h.status().message();
  ASSERT_EQ(h.value().vlrs.size(), 1u);
  EXPECT_TRUE(h.value().vlrs[0].extended);
  EXPECT_EQ(h.value().crs, "WKT: NAD83 + NAVD88 height");
  EXPECT_EQ(parse_las(bytes_of(file.substr(0, file.size() - 1)), "e.las").status().message(),
            "e.las: byte " + std::to_string(evlr_at + 20) + ": EVLR 1's " + std::to_string(wkt.size()) +
                " bytes run past the end of the file (" + std::to_string(file.size() - 1) + " bytes; truncated?)");
  EXPECT_EQ(parse_las(bytes_of(with<std::uint64_t>(file, 235, 100)), "e.las").status().message(),
            "e.las: byte 235: the first EVLR's offset 100 is outside the point data's end and the file's (" + std::to_string(file.size()) +
                " bytes)");
}

TEST(LasRead, ClassNames) {
  EXPECT_STREQ(las_class_name(2), "ground");
  EXPECT_STREQ(las_class_name(6), "building");
  EXPECT_STREQ(las_class_name(7), "low point (noise)");
  EXPECT_STREQ(las_class_name(18), "high noise");
  EXPECT_STREQ(las_class_name(40), "reserved");
  EXPECT_STREQ(las_class_name(200), "user defined");
}

// Real files written by other tools (../shared/data/laz, its MANIFEST.tsv).
const std::string kLaz = PX_LAZ_DATA_DIR;

StatusOr<PointCloud> read_shared(const std::string& rel) {
  StatusOr<std::vector<char>> bytes = read_file(kLaz + "/" + rel);
  if (!bytes.ok()) return bytes.status();
  return parse_las(bytes.value(), rel);
}

TEST(LasRead, AutzenTrimAsPdalWroteIt) {
  // autzen_trim.las: LAS 1.2 format 3, 110,000 points, written by PDAL 1.0.0, feet.
  const std::string rel = "PDAL/test/data/las/autzen_trim.las";
  if (!std::filesystem::exists(kLaz + "/" + rel)) FAIL() << kLaz << "/" << rel << " missing (../shared/data/laz)";
  StatusOr<PointCloud> r = read_shared(rel);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const PointCloud& c = r.value();
  ASSERT_EQ(c.size(), 110000u);
  EXPECT_TRUE(c.has_file_color);
  ASSERT_EQ(c.gps_time.size(), c.size());
  ASSERT_EQ(c.color16.size(), c.size());
  StatusOr<std::vector<char>> bytes = read_file(kLaz + "/" + rel);
  ASSERT_TRUE(bytes.ok());
  StatusOr<LasHeaderInfo> h = read_las_header(bytes.value(), rel);
  ASSERT_TRUE(h.ok()) << h.status().message();
  EXPECT_EQ(h.value().software, "PDAL 1.0.0 (9e8465)");
  EXPECT_EQ(h.value().format, 3);
  ASSERT_TRUE(c.quantization.has_value());
  EXPECT_EQ(*c.quantization, h.value().quantization);
  // The points lie within the header's bounds, and reach them on every axis.
  for (int k = 0; k < 3; ++k) {
    double lo = 1e300, hi = -1e300;
    for (std::size_t i = 0; i < c.size(); ++i) {
      lo = std::min(lo, world(c, k, i));
      hi = std::max(hi, world(c, k, i));
    }
    EXPECT_NEAR(lo, h.value().min[std::size_t(k)], h.value().quantization.scale[std::size_t(k)]) << k;
    EXPECT_NEAR(hi, h.value().max[std::size_t(k)], h.value().quantization.scale[std::size_t(k)]) << k;
  }
  // The header's points by return agree with the records' return numbers.
  std::uint64_t by_return[8] = {};
  for (const std::uint8_t n : c.return_number) ++by_return[n & 7];
  for (int k = 1; k <= 5; ++k) EXPECT_EQ(by_return[k], h.value().points_by_return[std::size_t(k - 1)]) << "return " << k;
  // A classified aerial survey: ground (2) among its classes, all within the legacy 0..31.
  std::size_t ground = 0;
  for (const std::uint8_t k : c.classification) {
    EXPECT_LT(k, 32);
    ground += k == 2;
  }
  EXPECT_GT(ground, 0u);
  for (std::size_t i = 0; i < c.size(); ++i) ASSERT_LE(c.return_number[i], c.return_count[i]) << i;
}

TEST(LasRead, ExtraBytesVlrAsPdalWroteIt) {
  // extrabytes.las: LAS 1.4 format 3 with 27 extra bytes a record, described by the extra bytes VLR.
  const std::string rel = "PDAL/test/data/las/extrabytes.las";
  StatusOr<std::vector<char>> bytes = read_file(kLaz + "/" + rel);
  ASSERT_TRUE(bytes.ok()) << bytes.status().message();
  StatusOr<LasHeaderInfo> h = read_las_header(bytes.value(), rel);
  ASSERT_TRUE(h.ok()) << h.status().message();
  EXPECT_EQ(h.value().extra_bytes, 27u);
  std::size_t described = 0;
  for (const LasExtraField& f : h.value().extra) described += f.bytes;
  EXPECT_EQ(described, 27u);
  ASSERT_FALSE(h.value().extra.empty());
  StatusOr<PointCloud> r = parse_las(bytes.value(), rel);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().size(), 1065u);
}

TEST(LasRead, EverySharedFileReads) {
  // Every LAS and LAZ file there that other readers read, with the point count MANIFEST.tsv gives.
  std::ifstream manifest(kLaz + "/MANIFEST.tsv");
  ASSERT_TRUE(manifest) << kLaz << "/MANIFEST.tsv missing";
  std::string line;
  std::getline(manifest, line);
  int files = 0;
  while (std::getline(manifest, line)) {
    std::vector<std::string> col;
    std::stringstream row(line);
    for (std::string f; std::getline(row, f, '\t');) col.push_back(f);
    if (col.size() < 6 || col[17].find("FAILS") != std::string::npos || col[5] == "0") continue;  // LASzip 1.x, the garbage tile, the empty file: errors
    StatusOr<PointCloud> r = read_shared(col[0]);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r.value().size(), std::stoul(col[5])) << col[0];
    ++files;
  }
  EXPECT_GE(files, 35);
}

bool same_points(const PointCloud& a, const PointCloud& b) {
  return a.origin == b.origin && a.x == b.x && a.y == b.y && a.z == b.z && a.color == b.color && a.color16 == b.color16 &&
         a.intensity == b.intensity && a.classification == b.classification && a.class_flags == b.class_flags &&
         a.return_number == b.return_number && a.return_count == b.return_count && a.scan_angle == b.scan_angle &&
         a.gps_time == b.gps_time && a.quantization == b.quantization;
}

TEST(LasRead, LazReadsAsItsUncompressedTwin) {
  // MANIFEST.tsv's bit-identical twins: the LAZ file's records are the LAS file's, so every column agrees.
  const std::pair<const char*, const char*> twins[] = {
      {"PDAL/test/data/laz/autzen_trim.laz", "PDAL/test/data/las/autzen_trim.las"},
      {"laz-perf/cpp/test/raw-sets/1815.laz", "laz-perf/cpp/test/raw-sets/1815.las"},
      {"laz-perf/cpp/test/raw-sets/point-color.las.laz", "laz-perf/cpp/test/raw-sets/point-color.las"},
      {"laz-perf/cpp/test/raw-sets/extrabytes.laz", "PDAL/test/data/las/extrabytes.las"},
  };
  for (const auto& [laz, las] : twins) {
    StatusOr<PointCloud> a = read_shared(laz), b = read_shared(las);
    ASSERT_TRUE(a.ok()) << a.status().message();
    ASSERT_TRUE(b.ok()) << b.status().message();
    EXPECT_GT(a.value().size(), 1000u) << laz;
    EXPECT_TRUE(same_points(a.value(), b.value())) << laz << " against " << las;
  }
  StatusOr<std::vector<char>> bytes = read_file(kLaz + "/PDAL/test/data/laz/autzen_trim.laz");
  ASSERT_TRUE(bytes.ok());
  StatusOr<LasHeaderInfo> h = read_las_header(bytes.value(), "autzen_trim.laz");
  ASSERT_TRUE(h.ok()) << h.status().message();
  EXPECT_TRUE(h.value().compressed);
  EXPECT_EQ(h.value().format, 3);
  EXPECT_EQ(h.value().laz_compressor, 2);
  EXPECT_EQ(h.value().laz_chunks, 3u);  // 110,000 points in chunks of 50,000
}

TEST(LasRead, LazFormat8WithThreeExtraByteFields) {
  // A 697,721-point LAS 1.4 format 8 survey (RGB and NIR), layered items v3, 14 chunks, with
  // 3 extra bytes a record described by two extra bytes VLRs ("several blocks"): a 2-byte
  // "Deviation" and a 1-byte "confidence".
  const std::string rel = "PDAL/test/data/laz/las_with_several_extra_byte_bloc.laz";
  StatusOr<std::vector<char>> bytes = read_file(kLaz + "/" + rel);
  ASSERT_TRUE(bytes.ok()) << bytes.status().message();
  StatusOr<LasHeaderInfo> h = read_las_header(bytes.value(), rel);
  ASSERT_TRUE(h.ok()) << h.status().message();
  EXPECT_EQ(h.value().format, 8);
  EXPECT_EQ(h.value().laz_compressor, 3);
  EXPECT_EQ(h.value().laz_chunks, 14u);
  EXPECT_EQ(h.value().extra_bytes, 3u);
  ASSERT_EQ(h.value().extra.size(), 2u);
  EXPECT_EQ(h.value().extra[0].name, "Deviation");
  EXPECT_EQ(h.value().extra[0].bytes, 2u);
  EXPECT_EQ(h.value().extra[1].name, "confidence");
  EXPECT_EQ(h.value().extra[1].bytes, 1u);
  EXPECT_EQ(h.value().crs, "WKT: RGF93 / Lambert-93");
  StatusOr<PointCloud> r = parse_las(bytes.value(), rel);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const PointCloud& c = r.value();
  ASSERT_EQ(c.size(), 697721u);
  ASSERT_EQ(c.color16.size(), c.size());
  ASSERT_EQ(c.gps_time.size(), c.size());
  // The header's points by return (LAS 1.4's 15 counts) agree with the records' 4-bit return numbers.
  std::uint64_t by_return[16] = {};
  for (const std::uint8_t n : c.return_number) ++by_return[n];
  for (int k = 1; k <= 15; ++k) EXPECT_EQ(by_return[k], h.value().points_by_return[std::size_t(k - 1)]) << "return " << k;
  for (int k = 0; k < 3; ++k) {  // within the header's bounds
    const auto [lo, hi] = std::minmax_element(k == 0 ? c.x.begin() : k == 1 ? c.y.begin() : c.z.begin(),
                                              k == 0 ? c.x.end() : k == 1 ? c.y.end() : c.z.end());
    EXPECT_NEAR(c.origin[std::size_t(k)] + *lo, h.value().min[std::size_t(k)], 0.01) << k;
    EXPECT_NEAR(c.origin[std::size_t(k)] + *hi, h.value().max[std::size_t(k)], 0.01) << k;
  }
}

TEST(LasRead, EveryPrefixOfAValidFileFailsCleanly) {
  for (int minor : {2, 4}) {
    LasSpec spec;
    spec.minor = minor;
    spec.format = 3;
    spec.extra = 3;
    spec.points = survey_points();
    spec.vlrs = vlr("LASF_Projection", 2112, "PROJCS[\"x\"]") + vlr("LASF_Spec", 4, extra_field(0, "pad", "", 3));
    const std::string full = write_las(spec);
    for (std::size_t n = 0; n < full.size(); ++n) {
      std::vector<char> prefix(full.begin(), full.begin() + std::ptrdiff_t(n));  // exact-size buffer for ASan
      StatusOr<PointCloud> r = parse_las(prefix, "prefix.las");
      ASSERT_FALSE(r.ok()) << n;  // the header's count covers every record
      const std::string& m = r.status().message();
      EXPECT_EQ(m.rfind("prefix.las: byte ", 0), 0u) << m;
      EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    }
    EXPECT_TRUE(parse_las(bytes_of(full), "full.las").ok());
  }
  // A LAZ file (LAS 1.2, format 3, 1065 points, one chunk) cut anywhere before its chunk
  // table's end (the table starts at byte 18512; its version, count and arithmetic-coded entry
  // with the coder's padding end at 18526): the header's, the VLRs', the chunk's or the table's
  // error, one line each. Its last 32 bytes (18526-18557) are described by no field of a LAS
  // 1.2 header (no EVLRs, no waveform data), so a reader cannot tell a file cut there from a
  // whole one: every longer prefix reads to the whole file's points.
  StatusOr<std::vector<char>> laz = read_file(kLaz + "/laz-perf/cpp/test/raw-sets/point-color-time.las.laz");
  ASSERT_TRUE(laz.ok()) << laz.status().message();
  ASSERT_EQ(laz.value().size(), 18558u);
  constexpr std::size_t kTableEnd = 18526;
  for (std::size_t n = 0; n < kTableEnd; n += n < 2000 || n >= 18500 ? 1 : 7) {
    std::vector<char> prefix(laz.value().begin(), laz.value().begin() + std::ptrdiff_t(n));
    StatusOr<PointCloud> r = parse_las(prefix, "prefix.laz");
    ASSERT_FALSE(r.ok()) << n;
    const std::string& m = r.status().message();
    EXPECT_EQ(m.rfind("prefix.laz: byte ", 0), 0u) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
  StatusOr<PointCloud> whole = parse_las(laz.value(), "full.laz");
  ASSERT_TRUE(whole.ok()) << whole.status().message();
  for (std::size_t n = kTableEnd; n <= laz.value().size(); ++n) {
    std::vector<char> prefix(laz.value().begin(), laz.value().begin() + std::ptrdiff_t(n));
    StatusOr<PointCloud> r = parse_las(prefix, "prefix.laz");
    ASSERT_TRUE(r.ok()) << n << ": " << r.status().message();
    ASSERT_EQ(r.value().size(), whole.value().size()) << n;
    EXPECT_TRUE(r.value().x == whole.value().x && r.value().y == whole.value().y && r.value().z == whole.value().z) << n;
  }
}

}  // namespace
}  // namespace px
