#include "io/ply.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "io/las.h"

namespace px {
namespace {

std::span<const char> bytes_of(const std::string& s) { return {s.data(), s.size()}; }

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("px_ply_test_" + name)).string();
}

void world(const PointCloud& c, std::size_t i, double out[3]) {
  out[0] = c.origin[0] + c.x[i];
  out[1] = c.origin[1] + c.y[i];
  out[2] = c.origin[2] + c.z[i];
}

TEST(PlyRead, AsciiWithColourCommentsAndFaces) {
  const std::string ply =
      "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nelement vertex 3\r\n"
      "property uchar red\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\n"
      "property uchar green\r\nproperty uchar blue\r\nproperty float confidence\r\n"
      "element face 1\r\nproperty list uchar int vertex_indices\r\nend_header\r\n"
      "255 1 2 3 0 0 0.5\r\n0 -1.5 +2.5 1e-3 255 0 1\r\n10 0 0 0 20 30 1\r\n3 0 1 2\r\n";
  StatusOr<PointCloud> r = parse_ply(bytes_of(ply), "a.ply");
  ASSERT_TRUE(r.ok()) << r.status().message();
  const PointCloud& c = r.value();
  ASSERT_EQ(c.size(), 3u);
  EXPECT_TRUE(c.has_file_color);
  double p[3];
  world(c, 1, p);
  EXPECT_NEAR(p[0], -1.5, 1e-6);
  EXPECT_NEAR(p[1], 2.5, 1e-6);
  EXPECT_NEAR(p[2], 1e-3, 1e-6);
  EXPECT_EQ(c.color[0], pack_rgba(255, 0, 0));
  EXPECT_EQ(c.color[1], pack_rgba(0, 255, 0));
  EXPECT_EQ(c.color[2], pack_rgba(10, 20, 30));
}

// A binary vertex record: double x, ushort green, float y, uchar pad, float z, ushort red, ushort blue.
template <typename T>
void put(std::string& s, T v, bool big) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big) std::reverse(b, b + sizeof(T));
  s.append(b, sizeof(T));
}

std::string binary_ply(bool big, bool face_first) {
  std::string s = std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") + " 1.0\n";
  const std::string face = "element face 2\nproperty list uchar int vertex_indices\n";
  if (face_first) s += face;
  s += "element vertex 2\nproperty double x\nproperty ushort green\nproperty float32 y\nproperty int8 pad\n"
       "property float z\nproperty uint16 red\nproperty ushort blue\n";
  if (!face_first) s += face;
  s += "end_header\n";
  auto faces = [&] {
    for (int f = 0; f < 2; ++f) { put<std::uint8_t>(s, 3, big); for (int k = 0; k < 3; ++k) put<std::int32_t>(s, k, big); }
  };
  if (face_first) faces();
  put<double>(s, 500000.125, big); put<std::uint16_t>(s, 65535, big); put<float>(s, -2.0f, big); put<std::int8_t>(s, -1, big);
  put<float>(s, 3.5f, big); put<std::uint16_t>(s, 0, big); put<std::uint16_t>(s, 32896, big);
  put<double>(s, 500001.5, big); put<std::uint16_t>(s, 0, big); put<float>(s, 4.0f, big); put<std::int8_t>(s, 0, big);
  put<float>(s, -1.0f, big); put<std::uint16_t>(s, 65535, big); put<std::uint16_t>(s, 0, big);
  if (!face_first) faces();
  return s;
}

TEST(PlyRead, BinaryBothEndiansAnyOrderAnyTypes) {
  for (bool big : {false, true})
    for (bool face_first : {false, true}) {
      const std::string s = binary_ply(big, face_first);
      StatusOr<PointCloud> r = parse_ply(bytes_of(s), "b.ply");
      ASSERT_TRUE(r.ok()) << r.status().message();
      const PointCloud& c = r.value();
      ASSERT_EQ(c.size(), 2u);
      double p[3];
      world(c, 0, p);
      EXPECT_DOUBLE_EQ(p[0], 500000.125) << big << face_first;  // exact: offsets from a double origin
      EXPECT_DOUBLE_EQ(p[1], -2.0);
      EXPECT_DOUBLE_EQ(p[2], 3.5);
      world(c, 1, p);
      EXPECT_DOUBLE_EQ(p[0], 500001.5);
      EXPECT_EQ(c.color[0], pack_rgba(0, 255, 128));  // ushort colour scaled to 8 bits
      EXPECT_EQ(c.color[1], pack_rgba(255, 0, 0));
    }
}

TEST(PlyRead, GeoreferencedCoordinatesKeepMillimetres) {
  std::string ply = "ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\nend_header\n";
  const double pts[4][3] = {{500000.001, 4000000.002, 120.003}, {500010.004, 4000020.005, 121.006},
                            {499990.007, 3999980.008, 119.009}, {500000.0, 4000000.0, 120.0}};
  char line[128];
  for (const auto& p : pts) { std::snprintf(line, sizeof line, "%.3f %.3f %.3f\n", p[0], p[1], p[2]); ply += line; }
  StatusOr<PointCloud> r = parse_ply(bytes_of(ply), "geo.ply");
  ASSERT_TRUE(r.ok()) << r.status().message();
  const PointCloud& c = r.value();
  EXPECT_DOUBLE_EQ(c.origin[0], 500000.001);  // the first point
  EXPECT_DOUBLE_EQ(c.origin[1], 4000000.002);
  for (std::size_t i = 0; i < 4; ++i) {
    double w[3];
    world(c, i, w);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(w[k], pts[i][k], 2e-6) << i << "," << k;  // float ulp at 20 m
    EXPECT_LT(std::abs(c.y[i]), 21.0f);  // offsets from the first point
  }
}

TEST(PlyRead, NonFinitePointsAreDroppedAndCounted) {
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
      "0 0 0\nnan 1 1\n1 inf 1\n2 2 1e999\n";
  StatusOr<PointCloud> r = parse_ply(bytes_of(ply), "nan.ply");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().size(), 1u);
  EXPECT_EQ(r.value().dropped, 3u);
}

TEST(PlyWrite, RoundTripsThroughRead) {
  PointCloud c;
  for (int i = 0; i < 100; ++i) {
    c.push(float(i) * 0.25f, float(-i) * 0.5f, 1.0f + float(i % 7));
    c.color.push_back(pack_rgba(std::uint8_t(i), std::uint8_t(2 * i), std::uint8_t(3 * i)));
  }
  const std::string path = temp_path("roundtrip.ply");
  ASSERT_TRUE(write_ply(path, c).ok());
  StatusOr<PointCloud> r = read_ply(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r.value().size(), 100u);
  for (std::size_t i = 0; i < 100; ++i) {
    double w[3];
    world(r.value(), i, w);
    // Exact: every coordinate is a float (quarters, halves, integers), written as a float
    // and read back as the same float.
    EXPECT_EQ(w[0], double(c.x[i])) << i;
    EXPECT_EQ(w[1], double(c.y[i])) << i;
    EXPECT_EQ(w[2], double(c.z[i])) << i;
    EXPECT_EQ(r.value().color[i], c.color[i]);
  }
  std::filesystem::remove(path);
}

struct BadCase {
  std::string name, bytes, expect;
};

TEST(PlyRead, IntensityIsItsOwnAttribute) {
  // ASCII, "intensity" (float) beside colour.
  const std::string ascii =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "property float intensity\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n"
      "0 0 0 0.25 1 2 3\n1 0 0 7 4 5 6\nnan 0 0 9 0 0 0\n";
  StatusOr<PointCloud> r = parse_ply(bytes_of(ascii), "i.ply");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().intensity, (std::vector<float>{0.25f, 7.0f}));  // the NaN point's is dropped with it
  EXPECT_EQ(r.value().color[1], pack_rgba(4, 5, 6));
  EXPECT_EQ(r.value().up, Axis::Y);
  // Binary float x y z with CloudCompare's "scalar_Intensity" (ushort): the general path, not
  // the float-rows one, which has no intensity.
  std::string bin =
      "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
      "property ushort scalar_Intensity\nend_header\n";
  for (int i = 0; i < 2; ++i) {
    const float p[3] = {float(i), 2.0f, 3.0f};
    const std::uint16_t v = std::uint16_t(1000 * (i + 1));
    bin.append(reinterpret_cast<const char*>(p), 12);
    bin.append(reinterpret_cast<const char*>(&v), 2);
  }
  r = parse_ply(bytes_of(bin), "b.ply");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().intensity, (std::vector<float>{1000.0f, 2000.0f}));
  EXPECT_EQ(r.value().x, (std::vector<float>{0.0f, 1.0f}));
  EXPECT_FALSE(r.value().has_file_color);
  // Without the property: none.
  r = parse_ply(bytes_of(std::string("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                                     "property float z\nend_header\n1 2 3\n")),
                "n.ply");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r.value().intensity.empty());
  // write_ply keeps it.
  PointCloud c = r.value();
  c.intensity = {42.5f};
  const std::string path = temp_path("intensity.ply");
  ASSERT_TRUE(write_ply(path, c).ok());
  StatusOr<PointCloud> back = read_ply(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back.value().intensity, (std::vector<float>{42.5f}));
}

// A georeferenced cloud (eastings near 637,000, as autzen's, in feet): float32 would move its
// points by up to 1/32 (its step there is 1/16), far beyond the 0.01 its coordinates resolve,
// so the writer writes doubles; the same points near the origin stay float.
TEST(PlyWrite, GeoreferencedCoordinatesAreWrittenAsDoubles) {
  PointCloud geo;
  geo.origin = {637012.34, 851987.65, 412.5};
  for (int i = 0; i < 1000; ++i) geo.push(0.01f * float(i % 97), 0.01f * float(i / 97), 0.01f * float(i % 13));
  const PositionPrecision p = position_precision(geo);
  EXPECT_GT(p.float32_error, 0.01);   // float32 at 637,000: steps of 1/16
  EXPECT_LT(p.resolution, 1e-6);      // the offsets' own step, at 0.96
  EXPECT_FALSE(p.float32_holds());
  EXPECT_FALSE(position_precision(geo, 0.01).float32_holds());  // a LAS scale of 0.01: still too coarse
  EXPECT_TRUE(position_precision(geo, 0.1).float32_holds());    // 0.1: float32's 1/32 is within half of it

  const std::string path = temp_path("geo.ply");
  ASSERT_TRUE(write_ply(path, geo).ok());
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(bytes.find("property double x\nproperty double y\nproperty double z\n"), std::string::npos);
  StatusOr<PointCloud> r = read_ply(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r.value().size(), geo.size());
  double worst = 0;
  for (std::size_t i = 0; i < geo.size(); ++i) {
    double a[3], b[3];
    world(geo, i, a);
    world(r.value(), i, b);
    for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(a[k] - b[k]));
  }
  EXPECT_LT(worst, 1e-6);  // the reader's float offsets from the first point: about 1e-7 at 0.96

  PointCloud local = geo;
  local.origin = {0, 0, 0};
  EXPECT_TRUE(position_precision(local).float32_holds());
  ASSERT_TRUE(write_ply(path, local).ok());
  std::ifstream in_local(path, std::ios::binary);
  const std::string local_bytes((std::istreambuf_iterator<char>(in_local)), std::istreambuf_iterator<char>());
  std::filesystem::remove(path);
  EXPECT_NE(local_bytes.find("property float x\nproperty float y\nproperty float z\n"), std::string::npos);
  EXPECT_EQ(local_bytes.size(), local_bytes.find("end_header\n") + 11 + 12 * local.size());
}

// PDAL's autzen_trim.las (110,000 points, feet, eastings near 637,000, scale 0.01) through
// PLY and back: every point within half the LAS scale of the LAS reader's (float32 would move
// them by up to 0.03 ft).
TEST(PlyWrite, AutzenThroughPlyKeepsHalfTheLasScale) {
  const std::string las = PX_SHARED_DATA_DIR "/laz/PDAL/test/data/las/autzen_trim.las";
  if (!std::filesystem::exists(las)) GTEST_SKIP() << las << " is absent (the shared LiDAR data beside the checkout)";
  std::ifstream in(las, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 179u);
  double scale[3];
  std::memcpy(scale, bytes.data() + 131, 24);  // the LAS header's x, y, z scale factors
  StatusOr<PointCloud> original = parse_las(bytes_of(bytes), las);
  ASSERT_TRUE(original.ok()) << original.status().message();
  ASSERT_EQ(original.value().size(), 110000u);
  const std::string path = temp_path("autzen.ply");
  ASSERT_TRUE(write_ply(path, original.value()).ok());
  StatusOr<PointCloud> back = read_ply(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_EQ(back.value().size(), original.value().size());
  double worst[3] = {0, 0, 0};
  for (std::size_t i = 0; i < back.value().size(); ++i) {
    double a[3], b[3];
    world(original.value(), i, a);
    world(back.value(), i, b);
    for (int k = 0; k < 3; ++k) worst[k] = std::max(worst[k], std::abs(a[k] - b[k]));
  }
  for (int k = 0; k < 3; ++k) EXPECT_LE(worst[k], 0.5 * scale[k]) << "axis " << k;
}

TEST(PlyRead, BadInputGivesOneLineErrorsNamingFileAndPlace) {
  const std::string head = "ply\nformat binary_little_endian 1.0\nelement vertex 1000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  const std::string ahead = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  const BadCase cases[] = {
      {"empty.ply", "", "empty file"},
      {"text.ply", "hello world\n", "not a PLY file"},
      {"noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\n", "no end_header"},
      {"truncbin.ply", head + std::string(40, '\0'), "byte 121: element \"vertex\" declares 1000000 entries"},
      {"huge.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 18446744073709551615\nproperty float x\nproperty float y\nproperty float z\nend_header\n", "declares 18446744073709551615"},
      {"truncascii.ply", ahead + "0 0 0\n1 1 1\n22.5 2", "line 10: file ends inside vertex 2 of 3"},
      {"garbage.ply", ahead + "0 0 0\n1 x 1\n2 2 2\n", "line 9: \"x\" is not a number"},
      {"zero.ply", "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n", "zero points"},
      {"type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n", "line 4: unknown property type \"quad\""},
      {"noxyz.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n", "lacks an x, y or z"},
      {"format.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n", "unknown format"},
      {"novertex.ply", "ply\nformat ascii 1.0\nelement face 0\nend_header\n", "no \"vertex\" element"},
      {"count.ply", "ply\nformat ascii 1.0\nelement vertex many\nend_header\n", "element count \"many\" is not a number"},
      {"list.ply", "ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list uchar int v\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n\x03", "file ends inside face 0"},
  };
  for (const BadCase& c : cases) {
    StatusOr<PointCloud> r = parse_ply(bytes_of(c.bytes), c.name);
    ASSERT_FALSE(r.ok()) << c.name;
    const std::string& m = r.status().message();
    EXPECT_EQ(m.rfind(c.name + ": ", 0), 0u) << m;
    EXPECT_NE(m.find(c.expect), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
  StatusOr<PointCloud> missing = read_ply("/nonexistent/cloud.ply");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("/nonexistent/cloud.ply: cannot open"), std::string::npos);
}

// Inputs tools/fuzz.sh found, reduced by hand; each once was undefined behaviour.
TEST(PlyRead, FuzzFindingsStayFixed) {
  const std::string face_first = "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int v\nelement vertex 1\n"
                                 "property float x\nproperty float y\nproperty float z\nend_header\n";
  const BadCase cases[] = {
      // An ASCII list length of inf (1e999 overflows) or 1e300 was cast to an integer (UBSan: out of range).
      {"listinf.ply", face_first + "1e999 0\n0 0 0\n", "line 10: list length in face 0 exceeds the bytes that remain (file truncated?)"},
      {"listbig.ply", face_first + "1e300 0\n0 0 0\n", "line 10: list length in face 0 exceeds the bytes that remain (file truncated?)"},
      {"listnan.ply", face_first + "nan 0\n0 0 0\n", "line 10: list length is not a non-negative integer in face 0"},
      // The ASCII vertex count was reserved before it was checked: std::length_error escaped, or
      // a smaller huge count allocated gigabytes for a 100-byte file.
      {"asciihuge.ply", "ply\nformat ascii 1.0\nelement vertex 3210379013456155987\nproperty float x\nproperty float y\n"
                        "property float z\nend_header\n0 0 0\n",
       "line 8: element \"vertex\" declares 3210379013456155987 entries but only 6 bytes remain (file truncated?)"},
  };
  for (const BadCase& c : cases) {
    StatusOr<PointCloud> r = parse_ply(bytes_of(c.bytes), c.name);
    ASSERT_FALSE(r.ok()) << c.name;
    EXPECT_EQ(r.status().message(), c.name + ": " + c.expect);
  }
  // A list that does fit is skipped as before.
  EXPECT_TRUE(parse_ply(bytes_of(face_first + "2 7 8\n0 0 0\n"), "listok.ply").ok());
}

// The fast binary path (float xyz, uchar rgb, host order) must give what the general path
// gives: the same rows big-endian take the general one.
TEST(PlyRead, FastBinaryPathMatchesGeneralPath) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const float rows[7][3] = {{nan, 1, 2}, {1000.25f, -3.5f, 7}, {1001, -3, 7.125f}, {4, inf, 5}, {6, 6, -inf}, {-2e5f, 1e-7f, 0}, {9, 8, 7}};
  for (bool color : {false, true}) {
    std::string le, be;
    for (bool big : {false, true}) {
      std::string& s = big ? be : le;
      s = std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
          " 1.0\nelement vertex 7\nproperty float nx\n" + (color ? "property uchar blue\n" : "") +
          "property float z\nproperty float x\nproperty float y\n" +
          (color ? "property uchar red\nproperty uchar green\n" : "") + "end_header\n";
      for (int i = 0; i < 7; ++i) {
        put<float>(s, 0.5f, big);
        if (color) put<std::uint8_t>(s, std::uint8_t(30 * i + 3), big);
        put<float>(s, rows[i][2], big); put<float>(s, rows[i][0], big); put<float>(s, rows[i][1], big);
        if (color) { put<std::uint8_t>(s, std::uint8_t(30 * i + 1), big); put<std::uint8_t>(s, std::uint8_t(255 - i), big); }
      }
    }
    StatusOr<PointCloud> fast = parse_ply(bytes_of(le), "le.ply"), general = parse_ply(bytes_of(be), "be.ply");
    ASSERT_TRUE(fast.ok()) << fast.status().message();
    ASSERT_TRUE(general.ok()) << general.status().message();
    const PointCloud &f = fast.value(), &g = general.value();
    ASSERT_EQ(f.size(), 4u);
    EXPECT_EQ(f.dropped, 3u);  // a NaN or infinity in x, in y, in z
    EXPECT_EQ(f.origin, g.origin);
    EXPECT_EQ(f.origin[0], 1000.25);  // the first finite point
    EXPECT_EQ(f.x, g.x);
    EXPECT_EQ(f.y, g.y);
    EXPECT_EQ(f.z, g.z);
    EXPECT_EQ(f.color, g.color);
    EXPECT_EQ(f.has_file_color, color);
    if (color) {
      EXPECT_EQ(f.color[3], pack_rgba(181, 249, 183));  // row 6
    }
  }
}

// Finite coordinates 6e38 apart have no float offset: that point is dropped, not stored as inf.
TEST(PlyRead, OffsetsBeyondFloatRangeAreDropped) {
  for (bool big : {false, true}) {  // the fast path, the general path
    std::string s = std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
                    " 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    for (float x : {3e38f, -3e38f, 1.0f}) { put<float>(s, x, big); put<float>(s, 0, big); put<float>(s, 0, big); }
    StatusOr<PointCloud> r = parse_ply(bytes_of(s), "far.ply");
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_EQ(r.value().size(), 2u) << big;
    EXPECT_EQ(r.value().dropped, 1u);
    EXPECT_TRUE(std::isfinite(r.value().x[1]));
  }
}

// A one-point ASCII file's origin is its x exactly as parsed (none when x is not finite:
// the only point is dropped and the parse fails).
std::optional<double> ascii_x(const std::string& text) {
  const std::string ply = "ply\nformat ascii 1.0\nelement vertex 1\nproperty double x\nproperty float y\nproperty float z\nend_header\n" +
                          text + " 0 0\n";
  StatusOr<PointCloud> r = parse_ply(bytes_of(ply), "n.ply");
  if (!r.ok()) return std::nullopt;
  return r.value().origin[0];
}

// The ASCII number scanner's fast path must round exactly as std::from_chars does.
TEST(PlyRead, AsciiNumbersParseExactlyAsFromChars) {
  std::vector<std::string> texts = {"0", "-0", "1", "-1", "0.5", ".5", "-.5", "5.", "007", "0.0503644", "-0.0503644",
                                    "1e22", "1e23", "1.5e-3", "1.5E+3", "9007199254740993", "9007199254740992",
                                    "1234567890123456789", "12345678901234567890", "0.1", "0.2", "0.3", "4.35",
                                    "1e-22", "1e-23", "123456.789e-5", "2.2250738585072014e-308", "1.7976931348623157e308",
                                    "+2.5", "inf", "-infinity", "0e999", "3.14159265358979323846264338327950288"};
  std::uint64_t state = 0x9E3779B97F4A7C15ull;
  auto next = [&] { state ^= state << 13; state ^= state >> 7; state ^= state << 17; return state; };
  char buf[64];
  for (int i = 0; i < 3000; ++i) {
    const double v = std::ldexp(double(next() >> 11) / double(1ull << 53), int(next() % 80) - 40) * ((next() & 1) ? -1 : 1);
    const char* fmt[] = {"%.17g", "%.9g", "%.6f", "%.3f", "%g", "%.12e", "%.0f"};
    std::snprintf(buf, sizeof buf, fmt[i % 7], v);
    texts.push_back(buf);
  }
  for (const std::string& t : texts) {
    double expect;
    const char* b = t.data() + (t[0] == '+');
    std::from_chars(b, t.data() + t.size(), expect);
    const std::optional<double> got = ascii_x(t);
    if (!std::isfinite(expect)) { EXPECT_FALSE(got) << t; continue; }
    ASSERT_TRUE(got) << t;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(*got), std::bit_cast<std::uint64_t>(expect)) << t;
  }
}

// read_ply maps the file and hands pages back as it goes; it sees what parse_ply sees, and
// it is told how far the parse got, in order, past the first chunk of rows.
TEST(PlyRead, ReadPlyMapsAndReportsProgress) {
  PointCloud c;
  for (int i = 0; i < 200000; ++i) { c.push(float(i % 1000), float(i / 1000), 0.5f); c.color.push_back(pack_rgba(1, 2, 3)); }
  const std::string path = temp_path("mapped.ply");
  ASSERT_TRUE(write_ply(path, c).ok());
  StatusOr<PointCloud> mapped = read_ply(path);
  ASSERT_TRUE(mapped.ok()) << mapped.status().message();
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::size_t> offsets;
  StatusOr<PointCloud> parsed = parse_ply(bytes_of(bytes), path, [&](std::size_t o) { offsets.push_back(o); });
  ASSERT_TRUE(parsed.ok());
  EXPECT_EQ(mapped.value().x, parsed.value().x);
  EXPECT_EQ(mapped.value().color, parsed.value().color);
  ASSERT_GE(offsets.size(), 3u);  // 200,000 rows: a report every 65,536
  EXPECT_TRUE(std::is_sorted(offsets.begin(), offsets.end()));
  EXPECT_EQ(offsets.back(), bytes.size());
  std::filesystem::remove(path);

  const std::string empty = temp_path("empty.ply");
  std::ofstream(empty).close();
  StatusOr<PointCloud> e = read_ply(empty);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.status().message(), empty + ": empty file, not a PLY file");
  std::filesystem::remove(empty);
  StatusOr<PointCloud> dir = read_ply(std::filesystem::temp_directory_path().string());
  ASSERT_FALSE(dir.ok());
  EXPECT_NE(dir.status().message().find("is a directory"), std::string::npos);
}

TEST(PlyRead, EveryPrefixOfAValidFileIsAnError) {
  // Untrusted bytes are safe on every prefix (meshoptimizer's decodeIndexMemorySafe idea),
  // and a truncated body is an error, as in LAS, Draco and PCD: every element the header
  // declares must be there whole (faces after the vertices too, though they are not read),
  // and an ASCII body's last entry must end its line (else its last number may be cut short:
  // "12" read as "1").
  for (const std::string& full : {binary_ply(false, true), binary_ply(true, false),
                                  std::string("ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n1 2 3 4 5 6\n7 8 9 10 11 12\n")}) {
    for (std::size_t n = 0; n < full.size(); ++n) {
      std::vector<char> prefix(full.begin(), full.begin() + std::ptrdiff_t(n));  // exact-size buffer for ASan
      StatusOr<PointCloud> r = parse_ply(prefix, "prefix.ply");
      ASSERT_FALSE(r.ok()) << "a prefix of " << n << " of " << full.size() << " bytes parsed";
      const std::string& m = r.status().message();
      EXPECT_EQ(m.rfind("prefix.ply: ", 0), 0u) << m;
      EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    }
    EXPECT_TRUE(parse_ply(bytes_of(full), "full.ply").ok());
  }
}

}  // namespace
}  // namespace px
