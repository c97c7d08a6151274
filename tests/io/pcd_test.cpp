#include "io/pcd.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <vector>

#include <gtest/gtest.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include "io/cloud_io.h"
#include "io/file_io.h"

namespace px {
namespace {

namespace fs = std::filesystem;

std::span<const char> bytes_of(const std::string& s) { return {s.data(), s.size()}; }

// Files written by PCL's own writer, in a directory removed at the end of each test.
class PcdFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("px_pcd_test_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  static std::string slurp(const std::string& p) {
    StatusOr<std::vector<char>> b = read_file(p);
    EXPECT_TRUE(b.ok()) << b.status().message();
    return b.ok() ? std::string(b.value().begin(), b.value().end()) : std::string();
  }
  fs::path dir_;
};

enum class Kind { Ascii, Binary, Compressed };
const Kind kKinds[] = {Kind::Ascii, Kind::Binary, Kind::Compressed};
const char* kind_name(Kind k) { return k == Kind::Ascii ? "ascii" : k == Kind::Binary ? "binary" : "binary_compressed"; }

template <typename P>
void save(const std::string& p, const pcl::PointCloud<P>& c, Kind k) {
  const int rc = k == Kind::Ascii ? pcl::io::savePCDFileASCII(p, c) : k == Kind::Binary ? pcl::io::savePCDFileBinary(p, c)
                                                                                        : pcl::io::savePCDFileBinaryCompressed(p, c);
  ASSERT_EQ(rc, 0) << p;
}

TEST_F(PcdFiles, PclXyzRgbInEveryDataKindWithNaNPointsDropped) {
  pcl::PointCloud<pcl::PointXYZRGB> cloud;
  auto add = [&](float x, float y, float z, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
    pcl::PointXYZRGB p(r, g, b);
    p.x = x; p.y = y; p.z = z;
    cloud.push_back(p);
  };
  add(1.5f, -2.25f, 3.0f, 255, 0, 0);
  add(std::numeric_limits<float>::quiet_NaN(), 0, 0, 1, 2, 3);  // PCL's invalid point
  add(-0.125f, 4.0f, 0.5f, 0, 255, 128);
  add(2.0f, 2.0f, std::numeric_limits<float>::quiet_NaN(), 9, 9, 9);
  add(10.0f, 20.0f, 30.0f, 7, 77, 177);
  cloud.is_dense = false;
  for (Kind k : kKinds) {
    const std::string p = path(std::string("rgb_") + kind_name(k) + ".pcd");
    save(p, cloud, k);
    StatusOr<PointCloud> r = parse_pcd(bytes_of(slurp(p)), p);
    ASSERT_TRUE(r.ok()) << kind_name(k) << ": " << r.status().message();
    const PointCloud& c = r.value();
    ASSERT_EQ(c.size(), 3u) << kind_name(k);
    EXPECT_EQ(c.dropped, 2u);
    ASSERT_TRUE(c.has_file_color);
    EXPECT_DOUBLE_EQ(c.origin[0], 1.5);
    EXPECT_DOUBLE_EQ(c.origin[1] + c.y[1], 4.0);
    EXPECT_DOUBLE_EQ(c.origin[0] + c.x[1], -0.125);
    EXPECT_DOUBLE_EQ(c.origin[2] + c.z[2], 30.0);
    EXPECT_EQ(c.color[0], pack_rgba(255, 0, 0)) << kind_name(k);
    EXPECT_EQ(c.color[1], pack_rgba(0, 255, 128));
    EXPECT_EQ(c.color[2], pack_rgba(7, 77, 177));
  }
}

TEST_F(PcdFiles, PclXyzRgbaAndPlainXyz) {
  pcl::PointCloud<pcl::PointXYZRGBA> rgba;
  pcl::PointXYZRGBA q;
  q.x = 1; q.y = 2; q.z = 3; q.r = 10; q.g = 20; q.b = 30; q.a = 40;
  rgba.push_back(q);
  pcl::PointCloud<pcl::PointXYZ> plain;
  plain.push_back(pcl::PointXYZ(4, 5, 6));
  plain.push_back(pcl::PointXYZ(7, 8, 9));
  for (Kind k : kKinds) {
    save(path("rgba.pcd"), rgba, k);
    StatusOr<PointCloud> r = parse_pcd(bytes_of(slurp(path("rgba.pcd"))), "rgba.pcd");
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r.value().color.at(0), pack_rgba(10, 20, 30));
    save(path("plain.pcd"), plain, k);
    r = parse_pcd(bytes_of(slurp(path("plain.pcd"))), "plain.pcd");
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_FALSE(r.value().has_file_color);
    EXPECT_TRUE(r.value().color.empty());
    ASSERT_EQ(r.value().size(), 2u);
    EXPECT_DOUBLE_EQ(r.value().origin[2] + r.value().z[1], 9.0);
  }
}

// x y z as doubles, a 3-count normal and a uint32 rgb, as PCLPointCloud2 allows.
pcl::PCLPointCloud2 double_cloud(const std::vector<std::array<double, 3>>& pts) {
  pcl::PCLPointCloud2 c;
  auto field = [&](const char* n, std::uint32_t off, std::uint8_t type, std::uint32_t count) {
    pcl::PCLPointField f;
    f.name = n; f.offset = off; f.datatype = type; f.count = count;
    c.fields.push_back(f);
  };
  field("normal", 0, pcl::PCLPointField::FLOAT32, 3);
  field("x", 12, pcl::PCLPointField::FLOAT64, 1);
  field("y", 20, pcl::PCLPointField::FLOAT64, 1);
  field("z", 28, pcl::PCLPointField::FLOAT64, 1);
  field("rgb", 36, pcl::PCLPointField::UINT32, 1);
  c.point_step = 40;
  c.width = std::uint32_t(pts.size());
  c.height = 1;
  c.row_step = c.point_step * c.width;
  c.data.resize(c.row_step);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    std::uint8_t* p = c.data.data() + i * c.point_step;
    const float n[3] = {0, 0, 1};
    std::memcpy(p, n, 12);
    std::memcpy(p + 12, pts[i].data(), 24);
    const std::uint32_t rgb = 0x00102030u + std::uint32_t(i);
    std::memcpy(p + 36, &rgb, 4);
  }
  return c;
}

TEST_F(PcdFiles, GeoreferencedDoublesKeepMillimetres) {
  const std::vector<std::array<double, 3>> pts = {
      {500000.123, 4000000.456, 100.789}, {500400.001, 4000300.002, 99.003}, {499600.999, 3999700.998, 101.5}};
  const pcl::PCLPointCloud2 cloud = double_cloud(pts);
  pcl::PCDWriter w;
  for (Kind k : kKinds) {
    const std::string p = path("geo.pcd");
    const int rc = k == Kind::Ascii ? w.writeASCII(p, cloud, Eigen::Vector4f::Zero(), Eigen::Quaternionf::Identity(), 15)
                   : k == Kind::Binary ? w.writeBinary(p, cloud)
                                       : w.writeBinaryCompressed(p, cloud);
    ASSERT_EQ(rc, 0);
    StatusOr<PointCloud> r = parse_pcd(bytes_of(slurp(p)), p);
    ASSERT_TRUE(r.ok()) << kind_name(k) << ": " << r.status().message();
    const PointCloud& c = r.value();
    ASSERT_EQ(c.size(), 3u);
    EXPECT_DOUBLE_EQ(c.origin[0], 500000.123);  // the first point
    EXPECT_DOUBLE_EQ(c.origin[1], 4000000.456);
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_NEAR(c.origin[0] + c.x[i], pts[i][0], 2e-5) << kind_name(k) << " " << i;  // float ulp at 400 m / 2
      EXPECT_NEAR(c.origin[1] + c.y[i], pts[i][1], 2e-5);
      EXPECT_NEAR(c.origin[2] + c.z[i], pts[i][2], 1e-6);
      EXPECT_EQ(c.color[i], pack_rgba(0x10, 0x20, std::uint8_t(0x30 + i)));
    }
  }
}

TEST(PcdRead, HandWrittenHeadersCommentsViewpointCrlfAndFloatRgb) {
  // rgb as a float whose bits are the packed colour, as older PCL wrote it.
  char rgb[32];
  std::snprintf(rgb, sizeof rgb, "%.9g", double(std::bit_cast<float>(0x00FF8000u)));
  const std::string pcd = std::string("# .PCD v0.7 - Point Cloud Data file format\r\nVERSION 0.7\r\n") +
                          "FIELDS intensity x y z rgb\r\nSIZE 2 4 4 8 4\r\nTYPE U F F F F\r\nCOUNT 1 1 1 1 1\r\n" +
                          "WIDTH 2\r\nHEIGHT 1\r\nVIEWPOINT 0 0 0 1 0 0 0\r\nPOINTS 2\r\nDATA ascii\r\n" +
                          "7 1.5 +2.5 -3e2 " + rgb + "\r\n\n8\t-1 nan 0 " + rgb + "\r\n";
  StatusOr<PointCloud> r = parse_pcd(bytes_of(pcd), "hand.pcd");
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r.value().size(), 1u);
  EXPECT_EQ(r.value().dropped, 1u);
  EXPECT_DOUBLE_EQ(r.value().origin[2], -300.0);
  EXPECT_EQ(r.value().color[0], pack_rgba(255, 128, 0));
}

TEST(PcdRead, HandWrittenBinaryWithPaddingFieldOrganised) {
  std::string pcd = "FIELDS x y z _ rgb\nSIZE 4 4 4 1 4\nTYPE F F F U U\nCOUNT 1 1 1 4 1\nWIDTH 1\nHEIGHT 2\nPOINTS 2\nDATA binary\n";
  for (int i = 0; i < 2; ++i) {
    const float xyz[3] = {100.0f + float(i), -5.0f, 0.25f * float(i)};
    const std::uint32_t rgb = i ? 0x00010203u : 0xFFFFFFFFu;
    pcd.append(reinterpret_cast<const char*>(xyz), 12);
    pcd.append("padd");
    pcd.append(reinterpret_cast<const char*>(&rgb), 4);
  }
  StatusOr<PointCloud> r = parse_pcd(bytes_of(pcd), "pad.pcd");
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r.value().size(), 2u);
  EXPECT_DOUBLE_EQ(r.value().origin[0] + r.value().x[1], 101.0);
  EXPECT_DOUBLE_EQ(r.value().origin[2] + r.value().z[1], 0.25);
  EXPECT_EQ(r.value().color[0], pack_rgba(255, 255, 255));
  EXPECT_EQ(r.value().color[1], pack_rgba(1, 2, 3));
}

TEST_F(PcdFiles, ReadCloudDispatchesByExtension) {
  pcl::PointCloud<pcl::PointXYZ> plain;
  plain.push_back(pcl::PointXYZ(4, 5, 6));
  save(path("a.pcd"), plain, Kind::Binary);
  StatusOr<LoadedCloud> r = read_cloud(path("a.pcd"));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().format, CloudFormat::Pcd);
  EXPECT_EQ(r.value().cloud.size(), 1u);
}

std::string header(const std::string& data, const std::string& fields = "x y z", const std::string& size = "4 4 4",
                   const std::string& type = "F F F", const std::string& width = "2", const std::string& points = "2") {
  return "VERSION 0.7\nFIELDS " + fields + "\nSIZE " + size + "\nTYPE " + type + "\nCOUNT 1 1 1\nWIDTH " + width +
         "\nHEIGHT 1\nPOINTS " + points + "\nDATA " + data + "\n";
}

std::string u32(std::uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); }

TEST(PcdRead, MalformedFilesGiveOneLineErrors) {
  const std::string ascii = header("ascii");
  const std::string bin = header("binary");          // 97 bytes; the points start there
  const std::string comp = header("binary_compressed");  // 108 bytes
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::string nan_points;
  for (int i = 0; i < 6; ++i) nan_points.append(reinterpret_cast<const char*>(&nan), 4);
  struct Case { std::string bytes, expect; };
  const Case cases[] = {
      {"", "bad.pcd: line 1: empty file, not a PCD file"},
      {"hello world\n", "bad.pcd: line 1: unknown header keyword \"hello\""},
      {"VERSION 0.7\nFIELDS x y z\n", "bad.pcd: line 2: header has no DATA line (file truncated?)"},
      {header("ascii", "x y z", "4 4 4", "F F F", "3"), "bad.pcd: line 8: POINTS 2 is not WIDTH 3 x HEIGHT 1"},
      {header("ascii", "x y z", "4 4 4", "F F F", "4294967295", "1"), "bad.pcd: line 8: POINTS 1 is not WIDTH 4294967295 x HEIGHT 1"},
      {header("binary_lzma"), "bad.pcd: line 9: unknown DATA kind \"binary_lzma\" (ascii, binary or binary_compressed)"},
      {ascii.substr(0, ascii.find("DATA")) + "DATA\n", "bad.pcd: line 9: DATA needs one word (ascii, binary or binary_compressed)"},
      {header("ascii", "a y z") + "1 2 3\n4 5 6\n", "bad.pcd: line 2: no \"x\" field (x, y and z are required)"},
      {header("ascii", "x y q") + "1 2 3\n4 5 6\n", "bad.pcd: line 2: no \"z\" field (x, y and z are required)"},
      {header("ascii", "x y z", "4 4 4", "I F F") + "1 2 3\n4 5 6\n", "bad.pcd: line 4: field x must be one float or double (TYPE F, COUNT 1)"},
      {header("ascii", "x y z", "4 4"), "bad.pcd: line 3: SIZE has 2 values for 3 fields"},
      {header("ascii", "x y z", "4 4 3"), "bad.pcd: line 3: SIZE \"3\" of field z is not 1, 2, 4 or 8"},
      {header("ascii", "x y z", "4 4 4", "F F Q"), "bad.pcd: line 4: TYPE \"Q\" of field z is not F, I or U"},
      {header("ascii", "x y z", "4 2 4"), "bad.pcd: line 4: field y is a float of 2 bytes (4 or 8)"},
      {"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 0 1\n", "bad.pcd: line 4: COUNT \"0\" of field y is not a positive number"},
      {"FIELDS x y z\nPOINTS 1\nSIZE 8 8 8\n", "bad.pcd: line 3: SIZE after POINTS (PCL sizes the points when it reads POINTS)"},
      {"FIELDS x y z\nTYPE F F F\n", "bad.pcd: line 2: TYPE before SIZE"},
      {"FIELDS x y z\nWIDTH -1\n", "bad.pcd: line 2: WIDTH \"-1\" is not a count"},
      {"FIELDS x y z\nWIDTH 1\nWIDTH 1\n", "bad.pcd: line 3: second WIDTH line"},
      {"FIELDS x y z\n \nWIDTH 1\n", "bad.pcd: line 2: blank line with spaces in the header"},
      {"FIELDS x y z rgb\nSIZE 4 4 4 1\nTYPE F F F U\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3 4\n", "bad.pcd: line 1: field rgb must be one packed 4-byte colour (SIZE 4, COUNT 1)"},
      {"FIELDS x y z\nPOINTS 1\nDATA ascii\n", "bad.pcd: line 3: header has no WIDTH line"},
      {header("ascii", "x y z", "4 4 4", "F F F", "0", "0"), "bad.pcd: line 8: the file has zero points"},
      {header("binary", "x y z", "4 4 4", "F F F", "1000000000", "1000000000"), "bad.pcd: line 8: 1000000000 points of 12 bytes exceed the 4 GiB that PCL's reader can index"},
      {ascii + "1 2 3\n", "bad.pcd: line 11: file ends after 1 of 2 points (truncated?)"},
      {header("ascii", "x y z", "4 4 4", "F F F", "1000000", "1000000") + "1 2 3\n", "bad.pcd: line 11: file ends after 1 of 1000000 points (truncated?)"},
      {ascii + "1 2 x\n4 5 6\n", "bad.pcd: line 10: \"x\" is not a number (point 1)"},
      {ascii + "1 2 3\n4 5\n", "bad.pcd: line 11: point 2 has 2 values, expected 3"},
      {ascii + "1 2 3\n\r\n4 5 6\n", "bad.pcd: line 11: point 2 has 0 values, expected 3"},
      {ascii + "nan 0 0\n0 inf 0\n", "bad.pcd: all 2 points have NaN or infinite coordinates"},
      {bin + std::string(10, '\0'), "bad.pcd: byte 97: 2 points of 12 bytes need 24 bytes but only 10 remain (file truncated?)"},
      {bin + nan_points, "bad.pcd: all 2 points have NaN or infinite coordinates"},
      {comp + "abc", "bad.pcd: byte 108: binary_compressed data lacks its 8 bytes of sizes (file truncated?)"},
      {comp + u32(5) + u32(99) + "12345", "bad.pcd: byte 112: binary_compressed uncompressed size 99 is not POINTS x point size (2 x 12 = 24)"},
      {comp + u32(1000) + u32(24) + "12345", "bad.pcd: byte 108: binary_compressed size 1000 does not fit the 5 bytes that follow (file truncated?)"},
      {comp + u32(0) + u32(24), "bad.pcd: byte 108: binary_compressed size 0 does not fit the 0 bytes that follow (file truncated?)"},
      {header("binary_compressed", "x y z", "4 4 4", "F F F", "1000000", "1000000") + u32(10) + u32(12000000) + std::string(10, 'z'),
       "bad.pcd: byte 120: binary_compressed claims 12000000 bytes from 10 compressed (LZF expands at most 88-fold)"},
      {comp + u32(4) + u32(24) + "\xff\xff\xff\xff", "bad.pcd: byte 108: binary_compressed data is corrupt (LZF decompression failed)"},
      {comp + u32(2) + u32(24) + "\x05" "a", "bad.pcd: byte 108: binary_compressed data is corrupt (LZF decompression failed)"},
  };
  for (const Case& c : cases) {
    StatusOr<PointCloud> r = parse_pcd(bytes_of(c.bytes), "bad.pcd");
    ASSERT_FALSE(r.ok()) << c.expect;
    const std::string& m = r.status().message();
    EXPECT_EQ(m, c.expect);
  }
  EXPECT_TRUE(parse_pcd(bytes_of(ascii + "1 2 3\n4 5 6\n"), "good.pcd").ok());
  EXPECT_TRUE(parse_pcd(bytes_of(bin + std::string(24, '\0')), "good.pcd").ok());
  // Old PCD files name only FIELDS: PCL takes them as 4-byte floats.
  EXPECT_TRUE(parse_pcd(bytes_of("FIELDS x y z\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n"), "old.pcd").ok());
}

TEST_F(PcdFiles, EveryPrefixOfAValidFileFailsCleanly) {
  pcl::PointCloud<pcl::PointXYZRGB> cloud;
  for (int i = 0; i < 4; ++i) {
    pcl::PointXYZRGB p(std::uint8_t(i), 2, 3);
    p.x = 0.5f * float(i); p.y = -1.25f; p.z = 3.0f + float(i);
    cloud.push_back(p);
  }
  for (Kind k : kKinds) {
    save(path("p.pcd"), cloud, k);
    const std::string full = slurp(path("p.pcd"));
    // An ASCII file cut inside its last number still reads (as a shorter number).
    const std::size_t last_token = full.find_last_of(' ') + 1;
    for (std::size_t n = 0; n < full.size(); ++n) {
      std::vector<char> prefix(full.begin(), full.begin() + std::ptrdiff_t(n));  // exact-size buffer for ASan
      StatusOr<PointCloud> r = parse_pcd(prefix, "prefix.pcd");
      if (r.ok()) {
        EXPECT_TRUE(k == Kind::Ascii && n > last_token) << kind_name(k) << " prefix " << n << " of " << full.size();
        EXPECT_EQ(r.value().size(), 4u);
        continue;
      }
      const std::string& m = r.status().message();
      EXPECT_TRUE(m.rfind("prefix.pcd: line ", 0) == 0 || m.rfind("prefix.pcd: byte ", 0) == 0) << m;
      EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    }
    EXPECT_TRUE(parse_pcd(bytes_of(full), "full.pcd").ok()) << kind_name(k);
  }
}

}  // namespace
}  // namespace px
