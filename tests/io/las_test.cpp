#include "io/las.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "io/cloud_io.h"
#include "io/file_io.h"

namespace px {
namespace {

struct LasPoint {
  std::int32_t x = 0, y = 0, z = 0;
  std::uint16_t intensity = 0, r = 0, g = 0, b = 0;
};

// What a LAS file holds, written by write_las below as the ASPRS spec lays it out.
struct LasSpec {
  int minor = 2;               // LAS 1.minor
  int format = 0;              // point data format 0..3 (more to test refusals)
  int extra = 0;               // extra bytes per record
  int vlr_bytes = 0;           // bytes between the header and the points (VLRs; not parsed)
  bool legacy_count = true;    // 1.4: also fill the 32-bit count
  double scale[3] = {0.001, 0.001, 0.001};
  double offset[3] = {500000.0, 4000000.0, 0.0};
  std::vector<LasPoint> points;
};

template <typename T>
void put_at(std::string& s, std::size_t at, T v) {
  std::memcpy(s.data() + at, &v, sizeof v);
}

constexpr int kMinRecord[4] = {20, 28, 26, 34};

std::string write_las(const LasSpec& spec) {
  const std::size_t header = spec.minor >= 4 ? 375 : spec.minor == 3 ? 235 : 227;
  const std::size_t record = std::size_t(kMinRecord[spec.format & 3] + spec.extra);
  std::string s(header + std::size_t(spec.vlr_bytes), '\0');
  std::memcpy(s.data(), "LASF", 4);
  s[24] = 1;
  s[25] = char(spec.minor);
  std::memcpy(s.data() + 26, "parallax test", 13);
  put_at<std::uint16_t>(s, 94, std::uint16_t(header));
  put_at<std::uint32_t>(s, 96, std::uint32_t(s.size()));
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
    if (spec.format == 1 || spec.format == 3) put_at(rec, 20, 12345.678);  // GPS time
    const std::size_t rgb = spec.format == 2 ? 20 : 28;
    if (spec.format == 2 || spec.format == 3) {
      put_at(rec, rgb, p.r);
      put_at(rec, rgb + 2, p.g);
      put_at(rec, rgb + 4, p.b);
    }
    s += rec;
  }
  return s;
}

std::span<const char> bytes_of(const std::string& s) { return {s.data(), s.size()}; }

double world(const PointCloud& c, int axis, std::size_t i) {
  const std::vector<float>& v = axis == 0 ? c.x : axis == 1 ? c.y : c.z;
  return c.origin[std::size_t(axis)] + double(v[i]);
}

// A small survey patch, 40 m across, with millimetre detail.
std::vector<LasPoint> survey_points() {
  return {{1234, 5678, 101001, 100, 65535, 0, 32768},
          {-17891, 23457, 99999, 2000, 256 * 10, 256 * 20, 256 * 30},
          {22222, -9876, 120345, 0, 0, 65535, 0},
          {1, 2, 3, 65535, 512, 1024, 65280}};
}

TEST(LasRead, AllLegacyFormatsAndVersionsWithExtraBytes) {
  for (int minor : {2, 3, 4})
    for (int format : {0, 1, 2, 3})
      for (int extra : {0, 7}) {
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
        if (format >= 2) {  // 16-bit RGB to 8 bits
          ASSERT_TRUE(c.has_file_color) << what;
          ASSERT_EQ(c.color.size(), c.size());
          EXPECT_EQ(c.color[0], pack_rgba(255, 0, 128)) << what;
          EXPECT_EQ(c.color[1], pack_rgba(10, 20, 30)) << what;
          EXPECT_EQ(c.color[3], pack_rgba(2, 4, 255)) << what;
        } else {  // no RGB: no colour
          EXPECT_FALSE(c.has_file_color) << what;
          EXPECT_TRUE(c.color.empty()) << what;
        }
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
      {with<std::uint8_t>(good, 104, 5), "bad.las: byte 104: point data format 5 is not supported (only 0, 1, 2 and 3)"},
      {with<std::uint8_t>(good, 104, 0x80 | 3), "bad.las: byte 104: LAZ (compressed) is not supported; decompress it to LAS first (laszip)"},
      {with<std::uint8_t>(good, 104, 0xC0 | 7), "bad.las: byte 104: LAZ (compressed) is not supported; decompress it to LAS first (laszip)"},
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

TEST(LasRead, EveryPrefixOfAValidFileFailsCleanly) {
  for (int minor : {2, 4}) {
    LasSpec spec;
    spec.minor = minor;
    spec.format = 3;
    spec.extra = 3;
    spec.points = survey_points();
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
}

}  // namespace
}  // namespace px
