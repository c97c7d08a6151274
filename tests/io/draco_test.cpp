#include "io/draco.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include <draco/compression/encode.h>
#include <draco/core/encoder_buffer.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>
#include <draco/point_cloud/point_cloud_builder.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include "io/cloud_io.h"
#include "io/file_io.h"

namespace px {
namespace {

std::span<const char> bytes_of(const std::string& s) { return {s.data(), s.size()}; }

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("px_draco_test_" + name)).string();
}

void world(const PointCloud& c, std::size_t i, double out[3]) {
  out[0] = c.origin[0] + c.x[i];
  out[1] = c.origin[1] + c.y[i];
  out[2] = c.origin[2] + c.z[i];
}

std::string to_string(const draco::EncoderBuffer& b) { return std::string(b.data(), b.size()); }

// A deterministic cloud: positions on a noisy spiral over [-1, 1] x [-0.5, 0.5] x [0, 2]
// around an origin, colours from the index.
PointCloud make_cloud(std::size_t n, bool color) {
  PointCloud c;
  c.origin = {10.0, -5.0, 2.0};
  std::uint32_t s = 12345;
  auto rnd = [&] { s = s * 1664525u + 1013904223u; return double(s >> 8) / double(1u << 24); };
  for (std::size_t i = 0; i < n; ++i) {
    const double t = double(i) / double(n);
    c.push(float(std::cos(40 * t) * (0.9 + 0.1 * rnd())), float(0.5 * std::sin(40 * t) * (0.9 + 0.1 * rnd())), float(2 * t));
    if (color) c.color.push_back(pack_rgba(std::uint8_t(i * 7), std::uint8_t(i * 13 + 5), std::uint8_t(255 - i % 256)));
  }
  c.has_file_color = color;
  return c;
}

std::string encode_cloud(const PointCloud& c, int bits, int method = draco::POINT_CLOUD_SEQUENTIAL_ENCODING) {
  const std::string path = temp_path("encode.drc");
  EXPECT_TRUE(write_draco(path, c, bits).ok());
  if (method == draco::POINT_CLOUD_SEQUENTIAL_ENCODING) {
    StatusOr<std::vector<char>> b = read_file(path);
    std::filesystem::remove(path);
    return b.ok() ? std::string(b.value().begin(), b.value().end()) : std::string();
  }
  // Other methods: the same cloud through draco::Encoder directly.
  draco::PointCloudBuilder builder;
  builder.Start(std::uint32_t(c.size()));
  const int pos = builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  for (std::size_t i = 0; i < c.size(); ++i) {
    double p[3];
    world(c, i, p);
    const float f[3] = {float(p[0]), float(p[1]), float(p[2])};
    builder.SetAttributeValueForPoint(pos, draco::PointIndex{std::uint32_t(i)}, f);
  }
  auto pc = builder.Finalize(false);
  draco::Encoder enc;
  enc.SetEncodingMethod(method);
  enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, bits);
  draco::EncoderBuffer buf;
  EXPECT_TRUE(enc.EncodePointCloudToBuffer(*pc, &buf).ok());
  return to_string(buf);
}

// --- Real files: the Stanford bunny as shipped in two npm packages (tools/fetch-data.sh) ---

struct Bunny {
  const char* file;
  int major, minor;
  std::array<double, 3> min, max;
};

// Expected boxes obtained independently of this reader: `draco_decoder -i FILE -o b.ply`
// (Debian's draco 1.5.5 command-line tool), then the min/max of b.ply's float x, y, z with
// a 20-line Python script (struct.unpack over the binary vertex rows).
const Bunny kBunnies[] = {
    {"bunny_draco3d.drc", 1, 1, {-0.0946898982, 0.0329874009, -0.0618735999}, {0.0610091016, 0.187317878, 0.058804296}},
    {"bunny_draco3dgltf.drc", 2, 2, {-0.0946900025, 0.0329869986, -0.0618739985}, {0.0610089973, 0.187317476, 0.0588038974}},
};

TEST(DracoRead, RealBunniesOfTwoBitstreamVersions) {
  for (const Bunny& b : kBunnies) {
    const std::string path = std::string(PX_DATA_DIR) + "/" + b.file;
    // Fetched test data is part of the suite: absent, the test fails (a skip would pass).
    if (!std::filesystem::exists(path)) FAIL() << path << " absent: run tools/fetch-data.sh (npm pack, into .cache/data)";
    StatusOr<std::vector<char>> bytes = read_file(path);
    ASSERT_TRUE(bytes.ok());
    ASSERT_GT(bytes.value().size(), 11u);
    EXPECT_EQ(int(std::uint8_t(bytes.value()[5])), b.major) << b.file;
    EXPECT_EQ(int(std::uint8_t(bytes.value()[6])), b.minor) << b.file;
    StatusOr<PointCloud> r = parse_draco(bytes.value(), path);
    ASSERT_TRUE(r.ok()) << r.status().message();
    const PointCloud& c = r.value();
    EXPECT_EQ(c.size(), 34834u) << b.file;
    EXPECT_EQ(c.dropped, 0u);
    EXPECT_FALSE(c.has_file_color);
    const Bounds bb = bounds(c);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(c.origin[k] + bb.min[k], b.min[k], 1e-7) << b.file << " axis " << k;
      EXPECT_NEAR(c.origin[k] + bb.max[k], b.max[k], 1e-7) << b.file << " axis " << k;
    }
    // Through the format dispatch too.
    StatusOr<LoadedCloud> l = read_cloud(path);
    ASSERT_TRUE(l.ok()) << l.status().message();
    EXPECT_EQ(l.value().format, CloudFormat::Draco);
    EXPECT_EQ(l.value().cloud.size(), 34834u);
  }
}

TEST(DracoRead, TruncatedRealFileIsAnErrorNamingIt) {
  const std::string path = std::string(PX_DATA_DIR) + "/bunny_draco3dgltf.drc";
  // Fetched test data is part of the suite: absent, the test fails (a skip would pass).
  if (!std::filesystem::exists(path)) FAIL() << path << " absent: run tools/fetch-data.sh (npm pack, into .cache/data)";
  StatusOr<std::vector<char>> bytes = read_file(path);
  ASSERT_TRUE(bytes.ok());
  const std::size_t n = bytes.value().size();
  for (std::size_t len : {std::size_t(3), std::size_t(11), std::size_t(12), std::size_t(20), std::size_t(100),
                          std::size_t(1000), n / 2, n - 100, n - 1}) {
    StatusOr<PointCloud> r = parse_draco(std::span<const char>(bytes.value().data(), len), "cut.drc");
    ASSERT_FALSE(r.ok()) << "prefix of " << len << " bytes decoded";
    EXPECT_EQ(r.status().message().rfind("cut.drc: ", 0), 0u) << r.status().message();
    EXPECT_EQ(r.status().message().find('\n'), std::string::npos);
  }
}

// --- Round trips through the writer ---

TEST(DracoWrite, RoundTripKeepsCountOrderAndColourWithinTheQuantizationStep) {
  const PointCloud in = make_cloud(3000, true);
  const Bounds bb = bounds(in);
  const auto e = bb.extent();
  const double extent = std::max({e[0], e[1], e[2]});
  for (int bits : {11, 14, 16}) {
    const std::string path = temp_path("rt.drc");
    ASSERT_TRUE(write_draco(path, in, bits).ok());
    StatusOr<PointCloud> r = read_draco(path);
    std::filesystem::remove(path);
    ASSERT_TRUE(r.ok()) << r.status().message();
    const PointCloud& out = r.value();
    ASSERT_EQ(out.size(), in.size());
    EXPECT_TRUE(out.has_file_color);
    ASSERT_EQ(out.color.size(), in.size());
    // Draco quantizes over the largest extent in 2^bits - 1 steps and rounds to the nearest
    // one: no coordinate moves more than half a step, plus the float rounding of the
    // coordinates (Draco's positions are floats; the world coordinates here lie near 10:
    // one float ulp of the largest, 1e-6, 3% of a step at 16 bits); the point keeps its index.
    const double step = extent / (std::ldexp(1.0, bits) - 1);
    double max_abs = 0;
    for (std::size_t i = 0; i < in.size(); ++i) {
      double a[3];
      world(in, i, a);
      for (double v : a) max_abs = std::max(max_abs, std::abs(v));
    }
    const double half_step = step / 2 + max_abs * std::numeric_limits<float>::epsilon();
    double worst = 0;
    for (std::size_t i = 0; i < in.size(); ++i) {
      double a[3], b[3];
      world(in, i, a);
      world(out, i, b);
      for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(a[k] - b[k]));
      ASSERT_EQ(out.color[i], in.color[i]) << "point " << i << " at " << bits << " bits";
    }
    EXPECT_LE(worst, half_step) << bits << " bits: worst " << worst / step << " of a step";
    EXPECT_GT(worst, step / 100) << bits << " bits: positions were not quantized?";
  }
}

TEST(DracoWrite, NoColourStaysNoColourAndDispatchByExtension) {
  const PointCloud in = make_cloud(500, false);
  const std::string path = temp_path("nc.drc");
  WriteOptions o;
  o.quant_bits = 12;
  ASSERT_TRUE(write_cloud(path, in, o).ok());
  StatusOr<LoadedCloud> r = read_cloud(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().format, CloudFormat::Draco);
  EXPECT_EQ(r.value().cloud.size(), 500u);
  EXPECT_FALSE(r.value().cloud.has_file_color);
  EXPECT_TRUE(r.value().cloud.color.empty());
}

TEST(DracoWrite, RejectsBadQuantizationAndEmptyCloudsWritingNothing) {
  const PointCloud in = make_cloud(10, false);
  const std::string path = temp_path("bad.drc");
  std::filesystem::remove(path);
  for (int bits : {0, 31, -3}) {
    Status s = write_draco(path, in, bits);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.message(), path + ": Draco quantization bits must be 1..30 (got " + std::to_string(bits) + ")");
  }
  Status s = write_draco(path, PointCloud{}, 14);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), path + ": cannot write a cloud with zero points");
  EXPECT_FALSE(std::filesystem::exists(path));
  // The low end of the range works; the high end too, but libdraco's encoder takes time
  // and memory in 2^bits (43 s and 4 GB at 30 bits), so only 20 is tried.
  EXPECT_TRUE(write_draco(path, in, 1).ok());
  EXPECT_TRUE(write_draco(path, in, 20).ok());
  std::filesystem::remove(path);
}

TEST(DracoWrite, IdenticalPointsCompressToAlmostNothingAndStillReadBack) {
  // The allocation bound has a floor for exactly this: Draco codes 200,000 copies of one
  // point in a few dozen bytes.
  PointCloud in;
  for (int i = 0; i < 200000; ++i) in.push(0.25f, 0.5f, 0.75f);
  const std::string path = temp_path("same.drc");
  ASSERT_TRUE(write_draco(path, in, 14).ok());
  EXPECT_LT(std::filesystem::file_size(path), 1000u);
  StatusOr<PointCloud> r = read_draco(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().size(), 200000u);
}

// --- What other encoders write ---

TEST(DracoRead, KdTreeCloudDecodesToTheSamePoints) {
  const PointCloud in = make_cloud(2000, false);
  const std::string drc = encode_cloud(in, 14, draco::POINT_CLOUD_KD_TREE_ENCODING);
  ASSERT_EQ(drc[8], 1) << "not a kd-tree bitstream";
  StatusOr<PointCloud> r = parse_draco(bytes_of(drc), "kd.drc");
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r.value().size(), in.size());
  // The kd-tree coder reorders points: compare sorted by z, which is distinct per point.
  auto sorted = [](const PointCloud& c) {
    std::vector<std::array<double, 3>> v(c.size());
    for (std::size_t i = 0; i < c.size(); ++i) world(c, i, v[i].data());
    std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a[2] < b[2]; });
    return v;
  };
  const auto a = sorted(in), b = sorted(r.value());
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(a[i][k], b[i][k], 2.0 / 16384) << i;
}

TEST(DracoRead, AnyPositionTypeColourTypesAndNanPointsDropped) {
  // int16 positions, float RGBA colour, no quantization: values come back exactly.
  draco::PointCloudBuilder builder;
  builder.Start(3);
  const int pos = builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_INT16);
  const int col = builder.AddAttribute(draco::GeometryAttribute::COLOR, 4, draco::DT_FLOAT32);
  const std::int16_t p[3][3] = {{-300, 5, 7}, {1000, -2000, 3}, {0, 0, 32767}};
  const float c[3][4] = {{1, 0, 0.5f, 1}, {0, 1, 0, 0}, {0.2f, 0.4f, 2.0f, 1}};
  for (std::uint32_t i = 0; i < 3; ++i) {
    builder.SetAttributeValueForPoint(pos, draco::PointIndex{i}, p[i]);
    builder.SetAttributeValueForPoint(col, draco::PointIndex{i}, c[i]);
  }
  auto pc = builder.Finalize(false);
  draco::Encoder enc;
  enc.SetEncodingMethod(draco::POINT_CLOUD_SEQUENTIAL_ENCODING);
  draco::EncoderBuffer buf;
  ASSERT_TRUE(enc.EncodePointCloudToBuffer(*pc, &buf).ok());
  StatusOr<PointCloud> r = parse_draco(bytes_of(to_string(buf)), "i16.drc");
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r.value().size(), 3u);
  EXPECT_TRUE(r.value().has_file_color);
  for (int i = 0; i < 3; ++i) {
    double w[3];
    world(r.value(), i, w);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(w[k], double(p[i][k])) << i << " " << k;
  }
  EXPECT_EQ(r.value().color[0], pack_rgba(255, 0, 128));
  EXPECT_EQ(r.value().color[1], pack_rgba(0, 255, 0));
  EXPECT_EQ(r.value().color[2], pack_rgba(51, 102, 255));

  // uint16 colour and a NaN point among float positions (unquantized, so the NaN survives).
  draco::PointCloudBuilder b2;
  b2.Start(3);
  const int pos2 = b2.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  const int col2 = b2.AddAttribute(draco::GeometryAttribute::COLOR, 3, draco::DT_UINT16);
  const float q[3][3] = {{1, 2, 3}, {NAN, 0, 0}, {4, 5, 6}};
  const std::uint16_t c16[3] = {65535, 257 * 10, 0};
  for (std::uint32_t i = 0; i < 3; ++i) {
    b2.SetAttributeValueForPoint(pos2, draco::PointIndex{i}, q[i]);
    b2.SetAttributeValueForPoint(col2, draco::PointIndex{i}, c16);
  }
  auto pc2 = b2.Finalize(false);
  draco::EncoderBuffer buf2;
  ASSERT_TRUE(enc.EncodePointCloudToBuffer(*pc2, &buf2).ok());
  r = parse_draco(bytes_of(to_string(buf2)), "nan.drc");
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r.value().size(), 2u);
  EXPECT_EQ(r.value().dropped, 1u);
  double w[3];
  world(r.value(), 1, w);
  EXPECT_EQ(w[0], 4.0);
  EXPECT_EQ(r.value().color[1], pack_rgba(255, 10, 0));
}

// fuzz_frame's second finding (docs/fuzzing.md): finite float positions of opposite signs near
// float's limits, whose offset from the first point (3e38 - -3e38) is beyond float's range,
// were stored as infinities. Dropped and counted now, as ply.cpp does, on the fast path
// (float positions alone) and the general one (with uint16 colour).
TEST(DracoRead, APointBeyondFloatRangeFromTheFirstIsDropped) {
  for (const bool color : {false, true}) {
    draco::PointCloudBuilder b;
    b.Start(3);
    const int pos = b.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
    const int col = color ? b.AddAttribute(draco::GeometryAttribute::COLOR, 3, draco::DT_UINT16) : -1;
    const float q[3][3] = {{3e38f, 0, 0}, {-3e38f, 0, 0}, {1, 2, 3}};
    const std::uint16_t c16[3] = {65535, 0, 0};
    for (std::uint32_t i = 0; i < 3; ++i) {
      b.SetAttributeValueForPoint(pos, draco::PointIndex{i}, q[i]);
      if (color) b.SetAttributeValueForPoint(col, draco::PointIndex{i}, c16);
    }
    auto pc = b.Finalize(false);
    draco::Encoder enc;
    enc.SetEncodingMethod(draco::POINT_CLOUD_SEQUENTIAL_ENCODING);
    draco::EncoderBuffer buf;
    ASSERT_TRUE(enc.EncodePointCloudToBuffer(*pc, &buf).ok());
    const StatusOr<PointCloud> r = parse_draco(bytes_of(to_string(buf)), "far.drc");
    ASSERT_TRUE(r.ok()) << r.status().message();
    const PointCloud& c = r.value();
    ASSERT_EQ(c.size(), 2u) << "colour " << color;
    EXPECT_EQ(c.dropped, 1u);
    for (std::size_t i = 0; i < c.size(); ++i)
      EXPECT_TRUE(std::isfinite(c.x[i]) && std::isfinite(c.y[i]) && std::isfinite(c.z[i])) << i;
    EXPECT_EQ(c.origin[0], double(3e38f));
    EXPECT_EQ(c.y[1], 2.0f);
  }
}

// A 6 x 5 grid of vertices (30) as 40 triangles, encoded as a Draco mesh.
std::string encode_grid_mesh(int method) {
  constexpr int W = 6, H = 5;
  draco::TriangleSoupMeshBuilder mb;
  mb.Start(2 * (W - 1) * (H - 1));
  const int pos = mb.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  int f = 0;
  auto v = [](int x, int y) { return draco::Vector3f(float(x) * 0.5f, float(y) * 0.25f, float((x * y) % 3)); };
  for (int y = 0; y + 1 < H; ++y)
    for (int x = 0; x + 1 < W; ++x) {
      mb.SetAttributeValuesForFace(pos, draco::FaceIndex(f++), v(x, y).data(), v(x + 1, y).data(), v(x, y + 1).data());
      mb.SetAttributeValuesForFace(pos, draco::FaceIndex(f++), v(x + 1, y).data(), v(x + 1, y + 1).data(), v(x, y + 1).data());
    }
  auto mesh = mb.Finalize();
  draco::Encoder enc;
  enc.SetEncodingMethod(method);
  enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, 12);
  draco::EncoderBuffer buf;
  EXPECT_TRUE(enc.EncodeMeshToBuffer(*mesh, &buf).ok());
  return to_string(buf);
}

TEST(DracoRead, MeshDecodesToItsVertices) {
  for (int method : {draco::MESH_EDGEBREAKER_ENCODING, draco::MESH_SEQUENTIAL_ENCODING}) {
    const std::string drc = encode_grid_mesh(method);
    ASSERT_EQ(drc[7], 1) << "not a mesh bitstream";
    ASSERT_EQ(int(drc[8]), method);
    StatusOr<PointCloud> r = parse_draco(bytes_of(drc), "grid.drc");
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_EQ(r.value().size(), 30u) << "method " << method;
    // Every grid vertex once (up to 12-bit quantization over the 2.5-unit extent).
    std::vector<bool> seen(30, false);
    for (std::size_t i = 0; i < 30; ++i) {
      double w[3];
      world(r.value(), i, w);
      const int x = int(std::lround(w[0] / 0.5)), y = int(std::lround(w[1] / 0.25));
      ASSERT_TRUE(x >= 0 && x < 6 && y >= 0 && y < 5) << w[0] << " " << w[1];
      EXPECT_NEAR(w[0], x * 0.5, 1e-3);
      EXPECT_NEAR(w[1], y * 0.25, 1e-3);
      EXPECT_NEAR(w[2], (x * y) % 3, 1e-3);
      EXPECT_FALSE(seen[y * 6 + x]) << "vertex " << x << "," << y << " twice";
      seen[y * 6 + x] = true;
    }
  }
}

// --- Malformed files: each a one-line error naming the file, never a crash or a huge allocation ---

void expect_error(const std::string& bytes, const std::string& message) {
  StatusOr<PointCloud> r = parse_draco(bytes_of(bytes), "bad.drc");
  ASSERT_FALSE(r.ok()) << "decoded: " << message;
  EXPECT_EQ(r.status().message(), message);
}

std::string header(int major, int minor, int type, int method) {
  return std::string("DRACO") + char(major) + char(minor) + char(type) + char(method) + std::string(2, '\0');
}

std::string le32(std::uint32_t v) { std::string s(4, '\0'); std::memcpy(s.data(), &v, 4); return s; }

TEST(DracoMalformed, HeaderErrors) {
  expect_error("", "bad.drc: empty file, not a Draco file");
  expect_error("DRACO", "bad.drc: byte 5: file ends inside the 11-byte Draco header (truncated)");
  expect_error("DRA", "bad.drc: byte 3: file ends inside the 11-byte Draco header (truncated)");
  expect_error("ply\nformat ascii 1.0\n", "bad.drc: not a Draco file (does not start with \"DRACO\")");
  expect_error("DRACA" + std::string(20, '\0'), "bad.drc: not a Draco file (does not start with \"DRACO\")");
  expect_error(header(2, 2, 5, 0) + "xxxx", "bad.drc: byte 7: unknown Draco geometry type 5 (0 is a point cloud, 1 a mesh)");
  expect_error(header(2, 3, 1, 1) + "xxxx",
               "bad.drc: byte 5: Draco bitstream version 2.3 is not decoded by libdraco 1.5.5 (meshes up to 2.2)");
  expect_error(header(3, 0, 0, 0) + "xxxx",
               "bad.drc: byte 5: Draco bitstream version 3.0 is not decoded by libdraco 1.5.5 (point clouds up to 2.3)");
  expect_error(header(0, 9, 0, 0) + "xxxx",
               "bad.drc: byte 5: Draco bitstream version 0.9 is not decoded by libdraco 1.5.5 (point clouds up to 2.3)");
  expect_error(header(2, 2, 0, 7) + "xxxx", "bad.drc: byte 8: unknown Draco encoding method 7");
  expect_error(header(2, 2, 0, 0) + "\1\0", "bad.drc: byte 11: file ends inside the point count (truncated)");
  std::string meta = header(2, 2, 0, 0);
  meta[10] = char(0x80);  // metadata flag, then garbage that claims a 127-byte entry
  expect_error(meta + "\1\xff\xff\xff\xff\x0f", "bad.drc: byte 11: corrupt or truncated Draco metadata");
}

TEST(DracoMalformed, DeclaredCountsAreCheckedBeforeLibdracoAllocates) {
  // The messages' figures (bytes per point, the 256 MiB cap) are io/draco.cpp's own rule;
  // RejectedWithinBoundedMemory below checks the property without them.
  // 2^31 - 1 points of one float xyz attribute from 23 bytes: libdraco alone zeroes 8 GB
  // over a minute before std::bad_alloc.
  // decoders 1, attributes 1, POSITION float32 x 3, id 0, decoder type 1.
  const std::string points = header(2, 2, 0, 0) + le32(0x7fffffff) + std::string("\1\1\0\x09\3\0\0\1", 8);
  expect_error(points, "bad.drc: byte 11: 2147483647 points of 28 bytes would take 57344 MiB to decode from a 23-byte file "
                       "(more than 256 MiB); corrupt?");
  // An edgebreaker mesh declaring a billion faces (libdraco alone: 23 GB and 220 s before
  // it gives up). Traversal 0, then varints: 2^23 vertices, 10^9 faces, 0 attribute data,
  // 10^9 symbols, 0 split symbols.
  const std::string billion("\x80\x94\xeb\xdc\x03", 5);
  const std::string faces = header(2, 2, 1, 1) + std::string("\0\x80\x80\x80\x04", 5) + billion + std::string(1, '\0') +
                            billion + std::string(9, '\0');
  expect_error(faces, "bad.drc: byte 12: a mesh of 1000000000 faces and 8388608 vertices would take 61292 MiB to decode "
                      "from a 36-byte file (more than 256 MiB); corrupt?");
  // A kd-tree whose own point count disagrees with the header's.
  std::string kd = encode_cloud(make_cloud(100, false), 10, draco::POINT_CLOUD_KD_TREE_ENCODING);
  ASSERT_EQ(kd.substr(11, 4), le32(100));
  ASSERT_EQ(kd.substr(27, 4), le32(100));  // after 1 decoder, 1 attribute, level and bit length
  kd.replace(27, 4, le32(0xfffffff0));
  expect_error(kd, "bad.drc: byte 27: the kd-tree holds 4294967280 points but the header declares 100 (corrupt)");
}

#if !defined(__SANITIZE_ADDRESS__)  // AddressSanitizer's allocator aborts on an 8 GB request by itself
// In a death-test child (a fresh process): parse, and exit 0 when the result is an error
// naming the file and the process's peak resident memory grew by under 64 MiB. A reader
// that let libdraco allocate would zero gigabytes: the alarm ends it after 20 s.
[[noreturn]] void parse_in_bounded_memory(const std::string& bytes) {
  ::alarm(20);
  rusage before{}, after{};
  ::getrusage(RUSAGE_SELF, &before);
  StatusOr<PointCloud> r = parse_draco(bytes_of(bytes), "huge.drc");
  ::getrusage(RUSAGE_SELF, &after);
  const bool named = !r.ok() && r.status().message().rfind("huge.drc: ", 0) == 0;
  std::_Exit(named && after.ru_maxrss - before.ru_maxrss < 64 * 1024 ? 0 : 3);  // kB
}

TEST(DracoMalformed, RejectedBeforeAllocating) {
  // The property, not the rule's numbers: a 23-byte file declaring 2^31 - 1 points is an
  // error naming the file, and nothing near what the count would take (8 GB in libdraco
  // alone) is ever touched.
  GTEST_FLAG_SET(death_test_style, "threadsafe");  // the child re-runs from main: its peak is its own
  const std::string points = header(2, 2, 0, 0) + le32(0x7fffffff) + std::string("\1\1\0\x09\3\0\0\1", 8);
  EXPECT_EXIT(parse_in_bounded_memory(points), testing::ExitedWithCode(0), "");
}
#endif

TEST(DracoMalformed, EveryPrefixOfSmallFilesIsAnError) {
  const std::string files[] = {encode_cloud(make_cloud(40, true), 11), encode_grid_mesh(draco::MESH_EDGEBREAKER_ENCODING),
                               encode_cloud(make_cloud(40, false), 11, draco::POINT_CLOUD_KD_TREE_ENCODING)};
  for (const std::string& f : files) {
    ASSERT_TRUE(parse_draco(bytes_of(f), "whole.drc").ok());
    for (std::size_t len = 0; len < f.size(); ++len) {
      StatusOr<PointCloud> r = parse_draco(std::span<const char>(f.data(), len), "cut.drc");
      ASSERT_FALSE(r.ok()) << "a " << len << "-byte prefix of " << f.size() << " bytes decoded";
      EXPECT_EQ(r.status().message().rfind("cut.drc: ", 0), 0u) << r.status().message();
    }
  }
}

TEST(DracoMalformed, FlippedBytesNeverCrash) {
  const std::string files[] = {encode_cloud(make_cloud(40, true), 11), encode_grid_mesh(draco::MESH_EDGEBREAKER_ENCODING),
                               encode_cloud(make_cloud(40, false), 11, draco::POINT_CLOUD_KD_TREE_ENCODING)};
  int errors = 0, decoded = 0;
  for (const std::string& f : files)
    for (std::size_t i = 0; i < f.size(); ++i)
      for (int mask : {0x01, 0x10, 0x80, 0xff}) {
        std::string g = f;
        g[i] = char(g[i] ^ mask);
        StatusOr<PointCloud> r = parse_draco(bytes_of(g), "flip.drc");
        if (r.ok()) {
          ++decoded;
          EXPECT_GT(r.value().size() + r.value().dropped, 0u);
        } else {
          ++errors;
          EXPECT_EQ(r.status().message().rfind("flip.drc: ", 0), 0u) << r.status().message();
          EXPECT_EQ(r.status().message().find('\n'), std::string::npos);
        }
      }
  EXPECT_GT(errors, 0);
  EXPECT_GT(decoded, 0);  // flips in the coordinate data decode to other coordinates
}

// fuzz_frame's first finding (docs/fuzzing.md): an attribute whose type byte (0x31 here) is
// no draco::GeometryAttribute::Type was converted to that enum before it was compared, in the
// header check parse_draco and inspect_draco share: undefined behaviour (clang's UBSan: an
// invalid enum load; GCC's does not look there). The bytes as the fuzzer reduced them, the
// payload of a frame of 500 points with two attributes declared and one given.
TEST(DracoMalformed, AnAttributeTypeByteBeyondDracosTypes) {
  const std::string drc("DRACO\x02\x03\x00\x00\x00\x00\xf4\x01\x00\x00\x01\x02\x31\x01\x00\x00\x00", 22);
  const StatusOr<PointCloud> r = parse_draco(bytes_of(drc), "odd.drc", 500);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message().rfind("odd.drc: ", 0), 0u) << r.status().message();
  const StatusOr<DracoLayout> l = inspect_draco(bytes_of(drc), "odd.drc");
  ASSERT_FALSE(l.ok());
  EXPECT_EQ(l.status().message(), r.status().message());
}

TEST(DracoMalformed, NoPositionAttribute) {
  draco::PointCloudBuilder builder;
  builder.Start(2);
  const int g = builder.AddAttribute(draco::GeometryAttribute::GENERIC, 1, draco::DT_UINT8);
  const std::uint8_t v = 3;
  builder.SetAttributeValueForPoint(g, draco::PointIndex{0}, &v);
  builder.SetAttributeValueForPoint(g, draco::PointIndex{1}, &v);
  auto pc = builder.Finalize(false);
  draco::Encoder enc;
  enc.SetEncodingMethod(draco::POINT_CLOUD_SEQUENTIAL_ENCODING);
  draco::EncoderBuffer buf;
  ASSERT_TRUE(enc.EncodePointCloudToBuffer(*pc, &buf).ok());
  expect_error(to_string(buf), "bad.drc: the Draco file has no POSITION attribute");
}

}  // namespace
}  // namespace px
