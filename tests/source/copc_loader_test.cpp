// CopcLoader (source/copc_loader.h): the nodes a window's loader holds under each pose are
// those copc_view.h's rule chooses for it, decoded into the cloud one read of them gives;
// the budget holds, keeping the coarsest; a node that cannot be read mid-load is an error
// to take, the last good set kept. On the COPC files of ../shared/data/laz and a many-node
// file of our own writer's.
#include "source/copc_loader.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "io/copc_writer.h"
#include "lod/lod.h"
#include "support/fixtures.h"
#include "support/lighttpd.h"

namespace px {
namespace {

namespace fs = std::filesystem;

const std::string kData = PX_LAZ_DATA_DIR;
const std::string kSparse = kData + "/PDAL/test/data/copc/1.2-with-color.copc.laz";  // 1,065 points in 65 nodes, colour
const std::string kEllipsoid = kData + "/copc.js/src/test/data/ellipsoid.copc.laz";  // 100,000 points in 5 nodes

// A terrain of n points, 200 x 150 m, written by our COPC writer with small leaves: a tree of
// many nodes whose levels are full (the root's grid holds 128 x 96 of them, 1.56 m apart: 0.30
// view pixels on the paper display; level 1's 0.15, level 2's 0.075).
std::string many_node_file(const std::string& dir, std::size_t n = 250000, std::uint32_t leaf = 4096) {
  PointCloud c;
  c.origin = {523000.0, 4180000.0, 80.0};
  c.quantization = Quantization{{0.001, 0.001, 0.001}, c.origin};
  c.up = Axis::Z;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (std::size_t i = 0; i < n; ++i) {
    const float x = 200.0f * u(rng), y = 150.0f * u(rng);
    c.push(x, y, 6.0f * std::sin(x * 0.05f) * std::cos(y * 0.07f));
    c.intensity.push_back(float(std::uint16_t(rng())));
  }
  CopcWriteOptions o;
  o.leaf_points = leaf;
  const std::string path = dir + "/terrain.copc.laz";
  const Status s = write_copc(path, c, o);
  EXPECT_TRUE(s.ok()) << s.message();
  return path;
}

CopcLoaderOptions options(double tolerance_px, std::uint64_t budget_bytes = std::uint64_t(1) << 40) {
  CopcLoaderOptions o;
  o.tolerance_px = tolerance_px;
  o.budget_bytes = budget_bytes;
  return o;
}

// What copc_view.h's rule chooses for pose, read by a reader of its own: the keys in walk
// order and the cloud one read of them gives.
struct Chosen {
  std::vector<CopcKey> keys;
  PointCloud cloud;
};
Chosen chosen(const std::string& path, const Display& d, double tolerance_px, const PointPose& pose,
              std::uint64_t max_points = UINT64_MAX) {
  const std::vector<char> file = test::read_bytes(path);
  StatusOr<CopcReader> r = CopcReader::open(file, path);
  EXPECT_TRUE(r.ok()) << r.status().message();
  if (!r.ok()) return {};
  const auto [lo, hi] = turned_bounds(r.value().header().min, r.value().header().max, Axis::Z);
  StatusOr<std::vector<CopcShownNode>> s = select_copc_shown(r.value(), d, compute_placement(lo, hi, d, FitMode::Auto), Axis::Z,
                                                             tolerance_px, pose);
  EXPECT_TRUE(s.ok()) << s.status().message();
  std::set<std::vector<std::int32_t>> kept;
  for (const CopcShownNode& n : within_points(s.value(), max_points)) kept.insert({n.node.key.level, n.node.key.x, n.node.key.y, n.node.key.z});
  Chosen out;
  std::vector<CopcNode> nodes;
  for (const CopcShownNode& n : s.value())
    if (kept.count({n.node.key.level, n.node.key.x, n.node.key.y, n.node.key.z})) {
      out.keys.push_back(n.node.key);
      nodes.push_back(n.node);
    }
  StatusOr<PointCloud> c = r.value().read(nodes);
  EXPECT_TRUE(c.ok()) << c.status().message();
  if (c.ok()) out.cloud = std::move(c).value();
  return out;
}

// The camera moved towards the panel: the scene nearer the viewer by `metres`.
PointPose nearer(double metres) {
  PointPose p;
  p.t = {0, 0, metres};
  return p;
}

std::shared_ptr<const CopcSet> after(const CopcLoader& l, std::size_t serial) {
  EXPECT_TRUE(l.wait_idle(120)) << "the loader did not finish";
  std::shared_ptr<const CopcSet> s = l.newest();
  EXPECT_GT(s->serial, serial);
  return s;
}

// A loader of path at tolerance_px, its first set (read when open returns) checked to be the
// rule's for the pose at rest; null, the failure reported, where it does not open.
std::unique_ptr<CopcLoader> open_at_rest(const std::string& path, const Display& d, double tolerance_px) {
  StatusOr<std::unique_ptr<CopcLoader>> opened = CopcLoader::open(path, d, options(tolerance_px));
  EXPECT_TRUE(opened.ok() && opened.value()) << opened.status().message();
  if (!opened.ok() || !opened.value()) return nullptr;
  EXPECT_EQ(opened.value()->newest()->keys, chosen(path, d, tolerance_px, PointPose{}).keys);
  return std::move(opened).value();
}

TEST(CopcLoader, APoseThatZoomsInReadsTheFinerNodesTheRuleChoosesForIt) {
  const std::string dir = test::scratch_dir("copc_loader_zoom");
  const std::string path = many_node_file(dir);
  const Display d = paper_display();
  const double tol = 0.2;  // levels 0 and 1 first; level 2 nearer
  StatusOr<std::unique_ptr<CopcLoader>> opened = CopcLoader::open(path, d, options(tol));
  ASSERT_TRUE(opened.ok()) << opened.status().message();
  ASSERT_TRUE(opened.value());
  CopcLoader& l = *opened.value();
  // The first pose's set is there when open returns: what render reads.
  const std::shared_ptr<const CopcSet> a = l.newest();
  ASSERT_EQ(a->serial, 1u);
  const Chosen want_a = chosen(path, d, tol, PointPose{});
  EXPECT_EQ(a->keys, want_a.keys);
  test::expect_same_lidar_cloud(a->cloud, want_a.cloud);
  EXPECT_EQ(a->stats.nodes_read, a->keys.size());
  EXPECT_EQ(a->stats.points_read, a->cloud.size());
  EXPECT_EQ(a->stats.points, 250000u);
  EXPECT_LT(a->stats.nodes_read, a->stats.nodes);
  // Nearer: finer nodes, on the loader's thread; the frame's set stays a whole one meanwhile.
  const PointPose zoom = nearer(0.4 * d.viewing_distance_m);
  l.request(zoom);
  EXPECT_GE(l.newest()->serial, 1u);
  const std::shared_ptr<const CopcSet> b = after(l, a->serial);
  const Chosen want_b = chosen(path, d, tol, zoom);
  EXPECT_EQ(b->keys, want_b.keys);
  test::expect_same_lidar_cloud(b->cloud, want_b.cloud);
  EXPECT_GT(b->keys.size(), a->keys.size());
  auto fine = [](const CopcSet& s) { return std::count_if(s.keys.begin(), s.keys.end(), [](const CopcKey& k) { return k.level >= 2; }); };
  EXPECT_GT(fine(*b), fine(*a));
  std::size_t fresh = 0;
  for (const CopcKey& k : b->keys) fresh += std::find(a->keys.begin(), a->keys.end(), k) == a->keys.end();
  EXPECT_EQ(b->nodes_decoded, fresh) << "only the new nodes decoded";
  // Back to the first pose: its nodes again (the held ones not decoded again).
  l.request(PointPose{});
  const std::shared_ptr<const CopcSet> c = after(l, b->serial);
  EXPECT_EQ(c->keys, want_a.keys);
  EXPECT_EQ(c->nodes_decoded, 0u);
  test::expect_same_lidar_cloud(c->cloud, want_a.cloud);
  EXPECT_TRUE(l.take_error().ok());
  fs::remove_all(dir);
}

TEST(CopcLoader, TheSetIsTheCloudOneReadOfItsNodesGivesColourIncluded) {
  // The 65-node file, 16-bit colour: a coarse tolerance reads a few nodes, nearer more.
  const Display d = paper_display();
  StatusOr<std::unique_ptr<CopcLoader>> opened = CopcLoader::open(kSparse, d, options(8.0));
  ASSERT_TRUE(opened.ok() && opened.value()) << opened.status().message();
  CopcLoader& l = *opened.value();
  const Chosen want_a = chosen(kSparse, d, 8.0, PointPose{});
  EXPECT_EQ(l.newest()->keys, want_a.keys);
  test::expect_same_lidar_cloud(l.newest()->cloud, want_a.cloud);
  const PointPose zoom = nearer(0.5 * d.viewing_distance_m);
  l.request(zoom);
  const std::shared_ptr<const CopcSet> b = after(l, 1);
  const Chosen want_b = chosen(kSparse, d, 8.0, zoom);
  EXPECT_GT(want_b.keys.size(), want_a.keys.size());
  EXPECT_EQ(b->keys, want_b.keys);
  test::expect_same_lidar_cloud(b->cloud, want_b.cloud);
}

TEST(CopcLoader, TheBudgetHoldsAndKeepsTheCoarsestNodes) {
  const std::string dir = test::scratch_dir("copc_loader_budget");
  const std::string path = many_node_file(dir);
  const Display d = paper_display();
  const double tol = 0.2;
  const PointPose zoom = nearer(0.4 * d.viewing_distance_m);
  // Unbounded, to learn what a point costs and what each pose wants.
  StatusOr<std::unique_ptr<CopcLoader>> free_run = CopcLoader::open(path, d, options(tol));
  ASSERT_TRUE(free_run.ok() && free_run.value());
  const double bpp = free_run.value()->bytes_per_point();
  EXPECT_GT(bpp, 12.0);  // positions and more
  const std::shared_ptr<const CopcSet> all_a = free_run.value()->newest();
  ASSERT_GT(all_a->keys.size(), 3u);
  // A budget of 70% of the first pose's points.
  const std::uint64_t budget = std::uint64_t(0.7 * double(all_a->cloud.size()) * bpp);
  const std::uint64_t max_points = std::uint64_t(double(budget) / bpp);
  StatusOr<std::unique_ptr<CopcLoader>> opened = CopcLoader::open(path, d, options(tol, budget));
  ASSERT_TRUE(opened.ok() && opened.value()) << opened.status().message();
  CopcLoader& l = *opened.value();
  for (const PointPose& pose : {PointPose{}, zoom}) {
    if (!pose.identity()) l.request(pose);
    ASSERT_TRUE(l.wait_idle(120));
    const std::shared_ptr<const CopcSet> s = l.newest();
    EXPECT_LE(s->cloud.size(), max_points);
    EXPECT_LE(s->held_points, max_points) << "the nodes held, not only those handed over";
    EXPECT_GT(s->cloud.size(), max_points / 2) << "the budget used";
    EXPECT_LT(s->keys.size(), s->nodes_wanted);
    // The coarsest: every node kept has its parent kept, and none kept is finer than a
    // dropped node's level... the nodes of the levels above the deepest kept are all kept.
    const Chosen every = chosen(path, d, tol, pose);
    const Chosen within = chosen(path, d, tol, pose, max_points);
    EXPECT_EQ(s->keys, within.keys);
    int deepest = 0;
    for (const CopcKey& k : s->keys) deepest = std::max(deepest, int(k.level));
    std::size_t above = 0;
    for (const CopcKey& k : every.keys) above += k.level < deepest;
    std::size_t kept_above = 0;
    for (const CopcKey& k : s->keys) kept_above += k.level < deepest;
    EXPECT_EQ(kept_above, above) << "a level is dropped only once every coarser one is held";
    for (const CopcKey& k : s->keys) {
      if (k.level == 0) continue;
      const CopcKey parent{k.level - 1, k.x >> 1, k.y >> 1, k.z >> 1};
      EXPECT_NE(std::find(s->keys.begin(), s->keys.end(), parent), s->keys.end()) << key_name(k);
    }
  }
  // A budget that holds not even the root: one line naming it.
  StatusOr<std::unique_ptr<CopcLoader>> tiny = CopcLoader::open(kEllipsoid, d, options(tol, 1024));
  ASSERT_FALSE(tiny.ok());
  EXPECT_NE(tiny.status().message().find("holds not even the root node's 66272 points"), std::string::npos) << tiny.status().message();
  EXPECT_EQ(tiny.status().message().find('\n'), std::string::npos);
  fs::remove_all(dir);
}

TEST(CopcLoader, ANodeThatCannotBeReadMidLoadIsAnErrorAndTheLastSetStays) {
  // Over HTTP (lighttpd on loopback): the file is cut short on the server after the first
  // set; the zoomed pose's new nodes cannot be fetched.
  const std::string dir = test::scratch_dir("copc_loader_cut");
  const std::string path = many_node_file(dir);
  test::Server server(fs::path(dir) / "server");
  ASSERT_TRUE(server.running());
  fs::copy_file(path, server.root() / "terrain.copc.laz");
  const Display d = paper_display();
  const std::string url = server.url("terrain.copc.laz");
  StatusOr<std::unique_ptr<CopcLoader>> opened = CopcLoader::open(url, d, options(0.2));
  ASSERT_TRUE(opened.ok() && opened.value()) << opened.status().message();
  CopcLoader& l = *opened.value();
  const std::shared_ptr<const CopcSet> a = l.newest();
  EXPECT_EQ(a->keys, chosen(path, d, 0.2, PointPose{}).keys) << "over HTTP the same nodes";
  EXPECT_GT(a->stats.bytes_fetched, 0u);
  EXPECT_LT(a->stats.bytes_fetched, a->stats.file_bytes);
  fs::resize_file(server.root() / "terrain.copc.laz", fs::file_size(path) / 2);
  l.request(nearer(0.4 * d.viewing_distance_m));
  ASSERT_TRUE(l.wait_idle(120)) << "a hang";
  const Status e = l.take_error();
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.message().find(url), std::string::npos) << e.message();
  EXPECT_EQ(e.message().find('\n'), std::string::npos) << e.message();
  EXPECT_EQ(l.newest(), a) << "the last good set stays";
  EXPECT_TRUE(l.take_error().ok()) << "taken once";
  // The source a window reads through says so once, and has nothing newer to load.
  CopcLiveSource source(std::move(opened).value(), ColorPolicy{});
  StageTimer timer;
  ASSERT_TRUE(source.load(0, timer).ok());
  EXPECT_FALSE(source.updated());
  source.posed(nearer(0.3 * d.viewing_distance_m));
  ASSERT_TRUE(source.loader().wait_idle(120));
  const std::string notice = source.take_notice();
  EXPECT_NE(notice.find(url), std::string::npos) << notice;
  EXPECT_NE(notice.find("the nodes loaded before stay"), std::string::npos) << notice;
  EXPECT_FALSE(source.updated());
  ASSERT_EQ(source.copc_read()->nodes_read, a->keys.size());
  server.shut_down();
  fs::remove_all(dir);
}

TEST(CopcLoader, ALocalFileCutShortMidLoadIsAnErrorAndTheLastSetStays) {
  // The file mapped by the loader is cut (ftruncate) after the first set; the zoomed pose's
  // new nodes lie past the cut: a one-line error naming the file (not SIGBUS), the set kept.
  const std::string dir = test::scratch_dir("copc_loader_local_cut");
  const std::string path = many_node_file(dir);
  const Display d = paper_display();
  std::unique_ptr<CopcLoader> opened = open_at_rest(path, d, 0.2);
  ASSERT_TRUE(opened);
  CopcLoader& l = *opened;
  const std::shared_ptr<const CopcSet> a = l.newest();
  fs::resize_file(path, fs::file_size(path) / 2);
  l.request(nearer(0.4 * d.viewing_distance_m));
  ASSERT_TRUE(l.wait_idle(120)) << "a hang";
  const Status e = l.take_error();
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.message().rfind(path + ": cut short while it was read (", 0), 0u) << e.message();
  EXPECT_EQ(e.message().find('\n'), std::string::npos) << e.message();
  EXPECT_EQ(l.newest(), a) << "the last good set stays";
  // Each later pose is the same error (the file is not what was opened), the set still kept.
  l.request(nearer(0.3 * d.viewing_distance_m));
  ASSERT_TRUE(l.wait_idle(120));
  const Status again = l.take_error();
  EXPECT_NE(again.message().find(path + ": "), std::string::npos) << again.message();
  EXPECT_EQ(l.newest(), a);
  opened.reset();
  fs::remove_all(dir);
}

TEST(CopcLoader, ANewToleranceIsANewSelectionUnderTheLastPose) {
  // The window's [ and ] keys: a coarser tolerance reads the coarser nodes the rule chooses at
  // it, a finer the finer, under the pose last asked for; the same tolerance again is nothing.
  const std::string dir = test::scratch_dir("copc_loader_tolerance");
  const std::string path = many_node_file(dir);
  const Display d = paper_display();
  std::unique_ptr<CopcLoader> opened = open_at_rest(path, d, 0.2);
  ASSERT_TRUE(opened);
  CopcLoader& l = *opened;
  const std::shared_ptr<const CopcSet> a = l.newest();
  EXPECT_EQ(a->tolerance_px, 0.2);
  l.set_tolerance(0.4);
  EXPECT_EQ(l.tolerance_px(), 0.4);
  const std::shared_ptr<const CopcSet> coarser = after(l, a->serial);
  EXPECT_EQ(coarser->keys, chosen(path, d, 0.4, PointPose{}).keys);
  EXPECT_LT(coarser->keys.size(), a->keys.size()) << "coarser: fewer nodes";
  EXPECT_LT(coarser->stats.points_read, a->stats.points_read);
  EXPECT_EQ(coarser->tolerance_px, 0.4);
  // Under a nearer pose, then finer: the selection at the new tolerance under that pose.
  const PointPose near = nearer(0.4 * d.viewing_distance_m);
  l.request(near);
  const std::shared_ptr<const CopcSet> posed = after(l, coarser->serial);
  EXPECT_EQ(posed->keys, chosen(path, d, 0.4, near).keys);
  l.set_tolerance(0.1);
  const std::shared_ptr<const CopcSet> finer = after(l, posed->serial);
  EXPECT_EQ(finer->keys, chosen(path, d, 0.1, near).keys);
  EXPECT_GT(finer->keys.size(), posed->keys.size()) << "finer: more nodes";
  EXPECT_GT(finer->stats.points_read, posed->stats.points_read);
  EXPECT_EQ(finer->tolerance_px, 0.1);
  EXPECT_EQ(finer->cloud.x, chosen(path, d, 0.1, near).cloud.x) << "the cloud one read of them gives";
  l.set_tolerance(0.1);
  EXPECT_TRUE(l.idle()) << "the same tolerance again asks for nothing";
  EXPECT_EQ(l.newest(), finer);
  // Through the source a window reads: a recipe's level-of-detail tolerance is the loader's.
  CopcLiveSource source(std::move(opened), ColorPolicy{});
  FrameRecipe recipe;
  recipe.display = d;
  recipe.placement = source.loader().placement();
  recipe.lod.view.tolerance_px = 0.4;
  source.prepare_ahead(recipe);
  EXPECT_EQ(source.loader().tolerance_px(), 0.4);
  const std::shared_ptr<const CopcSet> again = after(source.loader(), finer->serial);
  EXPECT_EQ(again->keys, posed->keys) << "0.4 under the same pose: the same nodes as before";
  fs::remove_all(dir);
}

}  // namespace
}  // namespace px
