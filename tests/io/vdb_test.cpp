#include "io/vdb.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/points/PointConversion.h>
#include <openvdb/points/PointDataGrid.h>

#include "io/cloud_io.h"
#include "io/file_io.h"
#include "io/vdb_internal.h"

namespace px {
namespace {

namespace fs = std::filesystem;
namespace vdb = openvdb;
namespace vp = openvdb::points;

class VdbFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    vdb::initialize();
    dir_ = fs::temp_directory_path() / ("px_vdb_test_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

// A georeferenced scan: a 100 m tile 500 km from the origin of its coordinates.
PointCloud scan(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 100.0f);
  PointCloud c;
  c.origin = {512345.25, 4012345.5, 123.0};
  for (std::size_t i = 0; i < n; ++i) {
    c.push(u(rng), u(rng), u(rng) * 0.2f);
    c.color.push_back(pack_rgba(std::uint8_t(rng()), std::uint8_t(rng()), std::uint8_t(rng())));
    c.intensity.push_back(float(rng() % 65536));
  }
  c.has_file_color = true;
  c.up = Axis::Z;
  return c;
}

// World positions (in double), colour and intensity, sorted: a PointDataGrid keeps points
// in voxel order, so clouds are compared as sets.
using WorldPoint = std::tuple<double, double, double, Rgba8, float>;
std::vector<WorldPoint> world_points(const PointCloud& c) {
  std::vector<WorldPoint> out;
  for (std::size_t i = 0; i < c.size(); ++i)
    out.emplace_back(c.origin[0] + c.x[i], c.origin[1] + c.y[i], c.origin[2] + c.z[i], c.color.empty() ? 0 : c.color[i],
                     c.intensity.empty() ? 0.0f : c.intensity[i]);
  std::sort(out.begin(), out.end());
  return out;
}

TEST_F(VdbFiles, RoundTripKeepsEveryPointItsColourIntensityAndUpAxisInWorldSpace) {
  const PointCloud in = scan(5000, 1);
  ASSERT_TRUE(write_cloud(path("scan.vdb"), in).ok());
  StatusOr<LoadedCloud> out = read_cloud(path("scan.vdb"));
  ASSERT_TRUE(out.ok()) << out.status().message();
  EXPECT_EQ(out.value().format, CloudFormat::Vdb);
  const PointCloud& c = out.value().cloud;
  ASSERT_EQ(c.size(), in.size());
  EXPECT_TRUE(c.has_file_color);
  EXPECT_EQ(c.up, Axis::Z);
  const std::vector<WorldPoint> a = world_points(in), b = world_points(c);
  // The origin is a point of the cloud (the first one read, at offset 0), so offsets stay
  // within the tile's 100 m. Measured: the origin 9e-8 m from a point of the input (2.05 m
  // from its own origin in x), offsets up to 97.9 m.
  EXPECT_EQ(c.x[0], 0.0f);
  EXPECT_EQ(c.y[0], 0.0f);
  EXPECT_EQ(c.z[0], 0.0f);
  double nearest = std::numeric_limits<double>::infinity();
  for (const WorldPoint& p : a)
    nearest = std::min(nearest, std::max({std::abs(std::get<0>(p) - c.origin[0]), std::abs(std::get<1>(p) - c.origin[1]),
                                          std::abs(std::get<2>(p) - c.origin[2])}));
  EXPECT_LT(nearest, 2e-5);  // as every point below
  float offset = 0;
  for (std::size_t i = 0; i < c.size(); ++i) offset = std::max({offset, std::abs(c.x[i]), std::abs(c.y[i]), std::abs(c.z[i])});
  EXPECT_LE(offset, 100.0f);
  for (std::size_t i = 0; i < a.size(); ++i) {
    // Float offsets of up to 100 m carry about 8 um; the voxel offsets far less.
    EXPECT_NEAR(std::get<0>(a[i]), std::get<0>(b[i]), 2e-5) << i;
    EXPECT_NEAR(std::get<1>(a[i]), std::get<1>(b[i]), 2e-5) << i;
    EXPECT_NEAR(std::get<2>(a[i]), std::get<2>(b[i]), 2e-5) << i;
    EXPECT_EQ(std::get<3>(a[i]), std::get<3>(b[i])) << i;
    EXPECT_EQ(std::get<4>(a[i]), std::get<4>(b[i])) << i;
  }
}

TEST_F(VdbFiles, ACloudWithoutColourOrIntensityAndAOnePointCloud) {
  PointCloud in;
  in.push(1, 2, 3);
  ASSERT_TRUE(write_cloud(path("one.vdb"), in).ok());
  StatusOr<LoadedCloud> out = read_cloud(path("one.vdb"));
  ASSERT_TRUE(out.ok()) << out.status().message();
  const PointCloud& c = out.value().cloud;
  ASSERT_EQ(c.size(), 1u);
  EXPECT_TRUE(c.color.empty());
  EXPECT_TRUE(c.intensity.empty());
  EXPECT_FALSE(c.has_file_color);
  EXPECT_EQ(c.up, Axis::Y);
  EXPECT_NEAR(c.origin[0] + c.x[0], 1.0, 1e-6);
  EXPECT_NEAR(c.origin[2] + c.z[0], 3.0, 1e-6);
}

// What Houdini and OpenVDB's own tools write: 16-bit fixed-point positions, colour as
// half floats, several grids in one file (a level set beside the points), a voxel size and
// transform of the writer's choosing.
TEST_F(VdbFiles, ReadsEveryPointGridOfAFileWhateverItsCodecsAndTransform) {
  std::vector<vdb::Vec3f> pa, pb, cd;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  for (int i = 0; i < 3000; ++i) {
    pa.emplace_back(u(rng), u(rng), u(rng));
    cd.emplace_back(float(i % 256) / 255.0f, 0.5f, 1.0f);
  }
  for (int i = 0; i < 1000; ++i) pb.emplace_back(u(rng) + 10.0f, u(rng), u(rng));
  const vp::PointAttributeVector<vdb::Vec3f> wa(pa), wb(pb);
  const vdb::math::Transform::Ptr ta = vdb::math::Transform::createLinearTransform(0.25);
  const vdb::math::Transform::Ptr tb = vdb::math::Transform::createLinearTransform(0.5);
  auto ia = vdb::tools::createPointIndexGrid<vdb::tools::PointIndexGrid>(wa, *ta);
  auto a = vp::createPointDataGrid<vp::FixedPointCodec</*OneByte=*/false>, vp::PointDataGrid>(*ia, wa, *ta);
  vp::appendAttribute<vdb::Vec3f, vp::TruncateCodec>(a->tree(), "Cd");
  vp::populateAttribute<vp::PointDataTree, vdb::tools::PointIndexTree, vp::PointAttributeVector<vdb::Vec3f>>(
      a->tree(), ia->tree(), "Cd", vp::PointAttributeVector<vdb::Vec3f>(cd));
  a->setName("points");
  auto b = vp::createPointDataGrid<vp::FixedPointCodec<false>, vp::PointDataGrid>(pb, *tb);
  b->setName("more");
  vdb::FloatGrid::Ptr density = vdb::FloatGrid::create(0.0f);
  density->tree().setValue(vdb::Coord(1, 2, 3), 1.0f);
  density->setName("density");
  vdb::io::File(path("houdini.vdb")).write({density, a, b});

  StatusOr<LoadedCloud> out = read_cloud(path("houdini.vdb"));
  ASSERT_TRUE(out.ok()) << out.status().message();
  const PointCloud& c = out.value().cloud;
  ASSERT_EQ(c.size(), 4000u);
  ASSERT_EQ(c.color.size(), 4000u);  // the first grid's colour; the second has none (black)
  // Every point written is found, to the 16-bit fixed point's step of its voxel (the
  // nearest point read, each used once).
  std::vector<vdb::Vec3d> want;
  for (const auto& p : pa) want.emplace_back(p);
  for (const auto& p : pb) want.emplace_back(p);
  std::vector<bool> used(c.size(), false);
  double worst = 0;
  for (const vdb::Vec3d& w : want) {
    std::size_t best = 0;
    double best_d = 1e30;
    for (std::size_t i = 0; i < c.size(); ++i) {
      const double d = std::max({std::abs(c.origin[0] + c.x[i] - w.x()), std::abs(c.origin[1] + c.y[i] - w.y()),
                                 std::abs(c.origin[2] + c.z[i] - w.z())});
      if (!used[i] && d < best_d) { best_d = d; best = i; }
    }
    used[best] = true;
    worst = std::max(worst, best_d);
  }
  EXPECT_LT(worst, 0.5 / 65535.0 + 1e-5);  // the step, and float offsets from the origin
  // Half-float colour to 8 bits: each grey level back to itself.
  int reds[256] = {};
  for (std::size_t i = 0; i < c.size(); ++i)
    if (blue(c.color[i]) == 255) ++reds[red(c.color[i])];
  for (int r = 0; r < 256; ++r) EXPECT_GE(reds[r], 11) << r;
}

TEST_F(VdbFiles, AFileWithoutPointGridsOrNotOpenVdbIsAOneLineError) {
  vdb::FloatGrid::Ptr density = vdb::FloatGrid::create(0.0f);
  density->setName("density");
  vdb::io::File(path("levelset.vdb")).write({density});
  StatusOr<LoadedCloud> out = read_cloud(path("levelset.vdb"));
  ASSERT_FALSE(out.ok());
  EXPECT_NE(out.status().message().find("levelset.vdb: holds no point grid"), std::string::npos) << out.status().message();
  EXPECT_EQ(out.status().message().find('\n'), std::string::npos);

  const std::string junk = " BDV\0\0\0\0 and then nothing OpenVDB can read";
  StatusOr<PointCloud> bad = parse_vdb({junk.data(), junk.size()}, "junk.vdb");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().message().rfind("junk.vdb: ", 0), 0u) << bad.status().message();
}

// Cuts of a valid file, and bytes flipped all through it: an error naming the file or (a
// flip in data that nothing checks, such as a colour) a cloud; never a crash. Each parse
// forks (15 ms idle, up to 150 ms on a loaded machine), so the file is cut at 40 places and flipped at
// 80, evenly through it.
TEST_F(VdbFiles, EveryPrefixAndByteFlipOfAValidFileFailsCleanly) {
  ASSERT_TRUE(write_vdb(path("small.vdb"), scan(60, 3)).ok());
  StatusOr<std::vector<char>> file = read_file(path("small.vdb"));
  ASSERT_TRUE(file.ok());
  const std::vector<char>& bytes = file.value();
  ASSERT_GT(bytes.size(), 1000u);
  for (std::size_t k = 0; k < 40; ++k) {
    const std::size_t n = k * bytes.size() / 40;
    StatusOr<PointCloud> c = parse_vdb({bytes.data(), n}, "cut.vdb");
    ASSERT_FALSE(c.ok()) << "a prefix of " << n << " bytes";
    ASSERT_EQ(c.status().message().rfind("cut.vdb: ", 0), 0u) << c.status().message();
    ASSERT_EQ(c.status().message().find('\n'), std::string::npos) << c.status().message();
  }
  int rejected = 0;
  for (std::size_t k = 0; k < 80; ++k) {
    const std::size_t i = k * bytes.size() / 80;
    std::vector<char> flipped = bytes;
    flipped[i] = char(~flipped[i]);
    StatusOr<PointCloud> c = parse_vdb({flipped.data(), flipped.size()}, "flipped.vdb");
    if (!c.ok()) {
      ++rejected;
      ASSERT_EQ(c.status().message().rfind("flipped.vdb: ", 0), 0u) << c.status().message();
    } else {
      ASSERT_LE(c.value().size(), 60u) << "a flip at byte " << i;
    }
  }
  EXPECT_GT(rejected, 0);
  std::printf("%zu bytes; %d of the flips rejected\n", bytes.size(), rejected);
}

TEST_F(VdbFiles, AFailedWriteLeavesNothingBehind) {
  const std::string target = path("no/such/dir/scan.vdb");
  EXPECT_FALSE(write_cloud(target, scan(10, 4)).ok());
  EXPECT_FALSE(fs::exists(target));
  // And an existing file is replaced whole.
  ASSERT_TRUE(write_cloud(path("scan.vdb"), scan(10, 4)).ok());
  ASSERT_TRUE(write_cloud(path("scan.vdb"), scan(20, 5)).ok());
  StatusOr<LoadedCloud> out = read_cloud(path("scan.vdb"));
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out.value().cloud.size(), 20u);
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) ++files;
  EXPECT_EQ(files, 1u);  // no temporary left
}

// The parent's side of the child's reply (io/vdb_internal.h), fed bytes through a pipe.
StatusOr<PointCloud> receive(const std::vector<char>& bytes) {
  int fds[2];
  EXPECT_EQ(::pipe(fds), 0);
  EXPECT_EQ(::write(fds[1], bytes.data(), bytes.size()), ssize_t(bytes.size()));  // (under the pipe's 64 KiB)
  ::close(fds[1]);
  StatusOr<PointCloud> r = vdb_detail::receive_reply(fds[0]);
  ::close(fds[0]);
  return r;
}

TEST(VdbReply, ACloudAndAnErrorComeBackAsSent) {
  PointCloud c = scan(3, 7);
  c.origin = {5.0, -6.0, 7.5};
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  ASSERT_TRUE(vdb_detail::send_reply(fds[1], c));
  ASSERT_TRUE(vdb_detail::send_reply(fds[1], Status::error("x.vdb: no PointDataGrid")));
  ::close(fds[1]);
  const StatusOr<PointCloud> got = vdb_detail::receive_reply(fds[0]);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got.value().origin, c.origin);
  EXPECT_EQ(got.value().x, c.x);
  EXPECT_EQ(got.value().z, c.z);
  EXPECT_EQ(got.value().color, c.color);
  const StatusOr<PointCloud> error = vdb_detail::receive_reply(fds[0]);
  ::close(fds[0]);
  ASSERT_FALSE(error.ok());
  EXPECT_EQ(error.status().message(), "x.vdb: no PointDataGrid");
}

// fuzz_vdb_reply's first finding (docs/fuzzing.md): a reply whose head says 0x23 << 48 points
// with no point behind it made the parent reserve and populate its arrays for that count
// (std::bad_alloc out of parse_vdb; a count of some billions would have been gigabytes
// faulted in before the read failed). What a corrupt child says it sends must arrive before
// it is allocated: this is the reduced input, and a head that promises 2^20 + 1 points (16 of
// the blocks x is read in, and a point) and sends 1,000. Each is an error with no message
// (parse_vdb then names the file).
TEST(VdbReply, ACountTheBytesDoNotBackIsRefusedWithoutAllocatingIt) {
  std::vector<char> finding(68, '\0');
  finding[0] = 1;  // ok
  finding[1] = 1;  // up
  finding[14] = 0x23;  // the point count's seventh byte
  const StatusOr<PointCloud> r = receive(finding);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(), "");

  PointCloud few = scan(1000, 100);
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  ASSERT_TRUE(vdb_detail::send_reply(fds[1], few));
  ::close(fds[1]);
  std::vector<char> bytes(1 << 16);
  const ssize_t n = ::read(fds[0], bytes.data(), bytes.size());
  ::close(fds[0]);
  ASSERT_GT(n, 16);
  bytes.resize(std::size_t(n));
  const std::uint64_t promised = (std::uint64_t(1) << 20) + 1;
  std::memcpy(bytes.data() + 8, &promised, sizeof promised);  // the head's point count (after five bytes and padding)
  const StatusOr<PointCloud> short_reply = receive(bytes);
  ASSERT_FALSE(short_reply.ok());
  EXPECT_EQ(short_reply.status().message(), "");
}

}  // namespace
}  // namespace px
