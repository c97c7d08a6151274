// read_copc_shown (source/copc_view.h) and the still-file path through it (FrameSource::show_on,
// FramePlacer): which nodes of the COPC files of ../shared/data/laz a display reads, by their
// spacing against the tolerance and by the views' frustums, and that the frame is placed as
// the whole file is.
#include "source/copc_view.h"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "io/copc.h"
#include "lod/lod.h"
#include "source/frame_source.h"
#include "support/fixtures.h"
#include "support/lighttpd.h"

namespace px {
namespace {

const std::string kData = PX_LAZ_DATA_DIR;
const std::string kSparse = kData + "/PDAL/test/data/copc/1.2-with-color.copc.laz";  // 1,065 points in 65 nodes over 4.6 km
const std::string kEllipsoid = kData + "/copc.js/src/test/data/ellipsoid.copc.laz";  // 100,000 points: a root of 66,272, four children

std::vector<char> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

CopcReadStats shown(const std::string& path, double tolerance_px, FitMode fit = FitMode::Auto) {
  const std::vector<char> file = read_file(path);
  StatusOr<CopcShown> s = read_copc_shown(file, path, paper_display(), fit, Axis::Z, tolerance_px);
  EXPECT_TRUE(s.ok()) << s.status().message();
  if (!s.ok()) return {};
  EXPECT_EQ(s.value().cloud.size(), s.value().stats.points_read);
  EXPECT_TRUE(s.value().cloud.radius.empty());  // the placer's to make
  return s.value().stats;
}

TEST(CopcShown, NodesAreReadDownToTheSpacingTheDisplayShows) {
  // The ellipsoid's root samples it at 2.34 m (0.0022 m placed, 0.35 view pixels on paper):
  // finer than a pixel, coarser than the default tolerance's eighth.
  const CopcReadStats fine = shown(kEllipsoid, kLodTolerancePx);
  EXPECT_EQ(fine.nodes_read, 5u);
  EXPECT_EQ(fine.points_read, 100000u);
  const CopcReadStats coarse = shown(kEllipsoid, 0.5);
  EXPECT_EQ(coarse.nodes_read, 1u);
  EXPECT_EQ(coarse.points_read, 66272u);
  EXPECT_EQ(coarse.nodes, 5u);
  EXPECT_EQ(coarse.points, 100000u);
  EXPECT_EQ(coarse.depth_read, 0);
  // A sparse scan (1,065 points, a node's grid far from full) is read whole at the default
  // tolerance: its points lie farther apart than its nodes' grids say.
  const CopcReadStats sparse = shown(kSparse, kLodTolerancePx);
  EXPECT_EQ(sparse.nodes_read, 65u);
  EXPECT_EQ(sparse.points_read, 1065u);
  // And at coarser tolerances less of it, always a union from the root down.
  std::size_t last = sparse.points_read;
  for (double t : {2.0, 8.0, 32.0, 1e6}) {
    SCOPED_TRACE(t);
    const CopcReadStats s = shown(kSparse, t);
    EXPECT_LE(s.points_read, last);
    EXPECT_GE(s.nodes_read, 1u);
    last = s.points_read;
  }
  EXPECT_EQ(last, 24u);  // the root node alone
}

TEST(CopcShown, WhatIsReadIsAUnionFromTheRootDown) {
  const std::vector<char> file = read_file(kSparse);
  StatusOr<CopcReader> r = CopcReader::open(file, kSparse);
  ASSERT_TRUE(r.ok());
  const Display d = paper_display();
  for (double t : {4.0, 8.0}) {  // 21 and 7 of 65 nodes
    // Coarser tolerances: fewer nodes than the file's, more than the root.
    StatusOr<CopcShown> s = read_copc_shown(file, kSparse, d, FitMode::Auto, Axis::Z, t);
    ASSERT_TRUE(s.ok());
    EXPECT_LT(s.value().stats.nodes_read, 65u) << t;
    EXPECT_GT(s.value().stats.nodes_read, 1u) << t;
  }
  // A walk that takes a node takes its parent (select only reaches children of nodes it read).
  StatusOr<std::vector<CopcNode>> some = r.value().select([](const CopcKey& k) { return k.x == 0; });
  ASSERT_TRUE(some.ok());
  std::set<std::string> keys;
  for (const CopcNode& n : some.value()) keys.insert(key_name(n.key));
  for (const CopcNode& n : some.value()) {
    if (n.key.level > 0) {
      EXPECT_TRUE(keys.count(key_name({n.key.level - 1, n.key.x >> 1, n.key.y >> 1, n.key.z >> 1}))) << key_name(n.key);
    }
  }
}

TEST(CopcShown, NodesOutsideEveryViewAreNotRead) {
  // --fit none: the scan lies 637 km east of the display, in no view: the root alone is read.
  const CopcReadStats s = shown(kSparse, kLodTolerancePx, FitMode::None);
  EXPECT_EQ(s.nodes_read, 1u);
  EXPECT_EQ(s.points_read, 24u);
}

TEST(CopcShown, AStillFileShownOnADisplayIsReadInPartAndPlacedAsTheWholeFile) {
  StatusOr<std::unique_ptr<FrameSource>> whole = open_frame_source(kEllipsoid), part = open_frame_source(kEllipsoid);
  ASSERT_TRUE(whole.ok() && part.ok());
  const Display d = paper_display();
  PlacerSettings ps;
  FramePlacer all(*whole.value(), d, ps);
  ps.show_tolerance_px = 0.5;
  FramePlacer shown_part(*part.value(), d, ps);
  StatusOr<PlacedFrame*> a = all.frame(0), b = shown_part.frame(0);
  ASSERT_TRUE(a.ok() && b.ok()) << b.status().message();
  EXPECT_EQ(a.value()->cloud->size(), 100000u);
  EXPECT_EQ(b.value()->cloud->size(), 66272u);
  EXPECT_FALSE(whole.value()->copc_read().has_value());
  ASSERT_TRUE(part.value()->copc_read().has_value());
  EXPECT_EQ(part.value()->copc_read()->nodes_read, 1u);
  // Placed by the header's bounds: the whole file's placement, not its root node's.
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(all.placement().centre[k], shown_part.placement().centre[k], 1e-3) << k;
  EXPECT_NEAR(all.placement().scale, shown_part.placement().scale, 1e-9);
}

// Over HTTP (io/http_file.h, against Debian's lighttpd on loopback): the same nodes and
// points as the local file, and only what they need travels (the header, the chunk table,
// the hierarchy's EVLR header and page, the nodes read).
TEST(CopcShown, OverHttpOnlyWhatTheDisplayShowsTravels) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("px_copc_http_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  test::Server server(dir);
  ASSERT_TRUE(server.running());
  fs::copy_file(kEllipsoid, server.root() / "ellipsoid.copc.laz");
  const std::uint64_t size = fs::file_size(kEllipsoid);
  std::uint64_t fetched_total = 0;
  for (const double tolerance : {0.5, 0.125}) {  // the root alone, then every node
    StatusOr<std::optional<CopcShown>> here = read_copc_shown(kEllipsoid, paper_display(), FitMode::Auto, Axis::Z, tolerance);
    StatusOr<std::optional<CopcShown>> there =
        read_copc_shown(server.url("ellipsoid.copc.laz"), paper_display(), FitMode::Auto, Axis::Z, tolerance);
    ASSERT_TRUE(here.ok() && here.value()) << here.status().message();
    ASSERT_TRUE(there.ok() && there.value()) << there.status().message();
    const CopcReadStats &h = here.value()->stats, &t = there.value()->stats;
    EXPECT_EQ(t.nodes_read, h.nodes_read);
    EXPECT_EQ(t.points_read, h.points_read);
    EXPECT_EQ(h.file_bytes, 0u) << "a local file fetches nothing";
    EXPECT_EQ(t.file_bytes, size);
    test::expect_same_cloud(here.value()->cloud, there.value()->cloud);
    EXPECT_LE(t.bytes_fetched, size);
    if (tolerance == 0.5) {
      EXPECT_EQ(t.nodes_read, 1u);
      EXPECT_LT(double(t.bytes_fetched), 0.8 * double(size)) << "the root node's bytes, not the four others'";
    }
    fetched_total += t.bytes_fetched;
  }
  server.shut_down();
  EXPECT_EQ(server.bytes_served(), fetched_total) << "what lighttpd logged as sent";
  fs::remove_all(dir);
}

// A URL that is no COPC file is left to the other readers (nullopt), one that is not there is
// an error naming it.
TEST(CopcShown, AUrlThatIsNotCopcIsLeftToTheOtherReaders) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("px_copc_http_plain_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  test::Server server(dir);
  fs::copy_file(kData + "/PDAL/test/data/laz/las_with_several_extra_byte_bloc.laz", server.root() / "plain.laz");
  StatusOr<std::optional<CopcShown>> plain = read_copc_shown(server.url("plain.laz"), paper_display(), FitMode::Auto, Axis::Z, 0.5);
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  EXPECT_FALSE(plain.value().has_value());
  StatusOr<std::optional<CopcShown>> missing = read_copc_shown(server.url("none.copc.laz"), paper_display(), FitMode::Auto, Axis::Z, 0.5);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("HTTP 404"), std::string::npos) << missing.status().message();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace px
