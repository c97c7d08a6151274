// The COPC writer (io/copc_writer.h): files of ../shared/data/laz and a synthetic survey
// written as COPC read back through the hierarchy (io/copc.h) to the input's records as a
// multiset, every column the LAS writer keeps; the octree's nodes each a sample of their
// cube at their spacing; the laz-perf oracle reads the file as LAZ to our decoder's records;
// read_copc_shown (source/copc_view.h) reads part of a written file at a coarse tolerance
// and renders close to the whole; a large hierarchy in pages; variable LAZ chunks
// (io/laz_writer.h encode_laz_variable);
// the errors, one line with nothing written. The streaming writer (CopcStreamWriter) on the
// synthetic terrain scan: the nodes and records added read back, by `info` and both oracles,
// in one page and in several; a bad node is one line and leaves no file.
#include "io/copc_writer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "eval/metrics.h"
#include "io/cloud_io.h"
#include "io/copc.h"
#include "io/las.h"
#include "io/laz.h"
#include "io/laz_writer.h"
#include "render/mvr.h"
#include "source/copc_view.h"
#include "source/frame_source.h"
#include "splat/splat.h"
#include "splat/view_points.h"
#include "support/fixtures.h"
#include "support/las_facts.h"
#include "support/sha256.h"
#include "support/terrain_scan.h"

namespace px {
namespace {

const std::string kData = PX_LAZ_DATA_DIR;

using test::read_bytes;
std::string temp_dir() { return test::scratch_dir("copc_write"); }

template <typename T>
T load(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// The records of a LAS file's bytes, one string each, sorted: the file's points as a multiset.
std::vector<std::string> sorted_records(std::span<const char> records, std::size_t R) {
  std::vector<std::string> out;
  for (std::size_t at = 0; at + R <= records.size(); at += R) out.emplace_back(records.data() + at, R);
  std::sort(out.begin(), out.end());
  return out;
}

// What the LAS writer makes of cloud as format 6 or 7, uncompressed: the records a COPC
// file of it must hold, sorted.
std::vector<std::string> records14(const PointCloud& cloud) {
  LasWriteOptions o;
  o.las14 = true;
  StatusOr<std::vector<char>> las = encode_las(cloud, o, "las");
  EXPECT_TRUE(las.ok()) << las.status().message();
  if (!las.ok()) return {};
  const auto f = test::read_las_facts(las.value());
  return sorted_records(std::span<const char>(las.value()).subspan(f->data_offset), f->record_length);
}

// Every node's records decoded by our LAZ decoder, in file order (the chunk table's).
std::vector<char> decoded_records(const std::vector<char>& file) {
  const auto f = test::read_las_facts(file);
  StatusOr<LazDecoder> d = LazDecoder::open(file, *f, "written");
  EXPECT_TRUE(d.ok()) << d.status().message();
  if (!d.ok()) return {};
  std::vector<char> out(std::size_t(f->count) * f->record_length);
  std::size_t at = 0;
  for (std::size_t i = 0; i < d.value().chunks().size(); ++i) {
    const std::size_t bytes = std::size_t(d.value().chunks()[i].points) * f->record_length;
    EXPECT_TRUE(d.value().decode(i, std::span<char>(out.data() + at, bytes)).ok());
    at += bytes;
  }
  return out;
}

// A survey of n points over a 200 m x 150 m wavy ground with a building, far from the origin,
// at a millimetre scale, with every LiDAR column and values that need LAS 1.4 (class 40, 9
// returns, a 0.006-degree angle); its colour a smooth ramp (and random low bits).
PointCloud survey(std::size_t n, unsigned seed = 7) {
  PointCloud c;
  c.origin = {523000.0, 4180000.0, 80.0};
  c.quantization = Quantization{{0.001, 0.001, 0.001}, c.origin};
  c.up = Axis::Z;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (std::size_t i = 0; i < n; ++i) {
    const float x = 200.0f * u(rng), y = 150.0f * u(rng);
    const float z = 4.0f * std::sin(x * 0.05f) * std::cos(y * 0.07f) + 0.05f * u(rng) + (x > 120 && x < 140 && y < 30 ? 9.0f : 0.0f);
    c.push(x, y, z);
    c.intensity.push_back(float(std::uint16_t(rng())));
    c.classification.push_back(std::uint8_t(i % 97 == 0 ? 40 : z > 8 ? 6 : 2));
    c.class_flags.push_back(std::uint8_t(i % 31 == 0 ? kOverlap : 0));
    const std::uint8_t count = std::uint8_t(1 + rng() % 9);
    c.return_count.push_back(count);
    c.return_number.push_back(std::uint8_t(1 + rng() % count));
    c.scan_angle.push_back(0.006f * float(int(rng() % 5001) - 2500));
    c.gps_time.push_back(1.0e8 + 0.00001 * double(i));
    const auto ramp = [&](float v) { return std::uint16_t((std::uint32_t(std::clamp(v, 0.0f, 1.0f) * 255.0f) << 8) | (rng() & 255)); };
    c.color16.push_back({ramp(x / 200.0f), ramp(0.5f + z / 10.0f), ramp(y / 150.0f)});
    c.color.push_back(pack_rgba(std::uint8_t(c.color16.back().r >> 8), std::uint8_t(c.color16.back().g >> 8),
                                std::uint8_t(c.color16.back().b >> 8)));
  }
  c.has_file_color = true;
  return c;
}

struct Input {
  PointCloud cloud;
  std::string name;
};

std::vector<Input> inputs() {
  std::vector<Input> in;
  for (const char* path : {"PDAL/test/data/las/autzen_trim.las", "copc.js/src/test/data/ellipsoid.copc.laz"}) {
    StatusOr<PointCloud> c = read_cloud(kData + "/" + path).value().cloud;
    in.push_back({std::move(c).value(), path});
  }
  in.push_back({survey(150000), "the synthetic survey"});
  return in;
}

// The octree as written: every key's parent is a node; every node's points lie in its cube;
// a node with children keeps one point a cell of its 128^3 grid; a leaf holds at most
// leaf_points unless it is at the deepest level.
void expect_octree(CopcReader& r, const std::vector<CopcNode>& nodes, std::uint32_t leaf_points) {
  std::set<std::tuple<int, int, int, int>> keys;
  for (const CopcNode& n : nodes) keys.insert({n.key.level, n.key.x, n.key.y, n.key.z});
  const Quantization q = r.header().quantization;
  const std::size_t R = r.header().record_length;
  for (const CopcNode& n : nodes) {
    SCOPED_TRACE(key_name(n.key));
    if (n.key.level > 0) {
      EXPECT_TRUE(keys.count({n.key.level - 1, n.key.x >> 1, n.key.y >> 1, n.key.z >> 1}));
    }
    std::vector<char> rec(std::size_t(n.points) * R);
    ASSERT_TRUE(r.decoder().decode(n.chunk(), rec).ok());
    const auto [lo, hi] = r.cube(n.key);
    const bool inner = r.has_children(n.key);
    const double cell = r.spacing(n.key.level);
    std::set<std::tuple<long, long, long>> cells;
    std::size_t outside = 0, shared = 0;
    for (std::size_t i = 0; i < n.points; ++i) {
      long c[3];
      for (std::size_t k = 0; k < 3; ++k) {
        const double v = double(load<std::int32_t>(rec.data() + i * R + 4 * k)) * q.scale[k] + q.offset[k];
        if (v < lo[k] - 1e-9 * (hi[k] - lo[k]) || v > hi[k] + 1e-9 * (hi[k] - lo[k])) ++outside;
        c[k] = std::min(long(std::floor((v - lo[k]) / cell)), long(kCopcGridCells - 1));
      }
      if (!cells.insert({c[0], c[1], c[2]}).second) ++shared;
    }
    EXPECT_EQ(outside, 0u);
    if (inner) {
      EXPECT_EQ(shared, 0u) << "a node with children keeps one point a cell";
    } else if (n.key.level < kCopcMaxLevel) {
      EXPECT_LE(n.points, leaf_points);
    }
  }
}

TEST(CopcWrite, TheDataAndASurveyReadBackThroughTheHierarchyToTheirRecords) {
  for (const Input& in : inputs()) {
    SCOPED_TRACE(in.name);
    CopcWritePlan plan;
    StatusOr<std::vector<char>> file = encode_copc(in.cloud, {}, "out.copc.laz", &plan);
    ASSERT_TRUE(file.ok()) << file.status().message();
    ASSERT_TRUE(is_copc(file.value()));
    StatusOr<CopcReader> r = CopcReader::open(file.value(), "out.copc.laz");
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r.value().header().version_minor, 4);
    EXPECT_EQ(r.value().header().format, in.cloud.color16.empty() ? 6 : 7);
    EXPECT_EQ(r.value().decoder().chunk_size(), 0xFFFFFFFFu);  // variable chunks
    // The info VLR: the cube holds the header's bounds, spacing its edge / 128, the GPS range the cloud's.
    const CopcInfo& info = r.value().info();
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_LE(info.center[k] - info.halfsize, r.value().header().min[k]);
      EXPECT_GE(info.center[k] + info.halfsize, r.value().header().max[k]);
    }
    EXPECT_DOUBLE_EQ(info.spacing, 2 * info.halfsize / 128);
    EXPECT_EQ(info.gps_min, *std::min_element(in.cloud.gps_time.begin(), in.cloud.gps_time.end()));
    EXPECT_EQ(info.gps_max, *std::max_element(in.cloud.gps_time.begin(), in.cloud.gps_time.end()));
    EXPECT_EQ(info.root_offset + info.root_bytes, file.value().size());  // the hierarchy EVLR ends the file
    // Every node through the hierarchy (its entries checked against the chunk table, the
    // points adding up to the header's), as many as the plan says, more than the root.
    StatusOr<std::vector<CopcNode>> nodes = r.value().nodes();
    ASSERT_TRUE(nodes.ok()) << nodes.status().message();
    EXPECT_EQ(nodes.value().size(), plan.nodes);
    EXPECT_GT(plan.nodes, 1u);
    EXPECT_EQ(r.value().pages_read(), 1u);
    expect_octree(r.value(), nodes.value(), CopcWriteOptions{}.leaf_points);
    // The points as a multiset: the cloud read through the hierarchy, written as records,
    // gives the input's records; and the plain LAZ reader reads the same cloud.
    StatusOr<PointCloud> back = r.value().read(nodes.value());
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_EQ(back.value().size(), in.cloud.size());
    EXPECT_TRUE(records14(back.value()) == records14(in.cloud));
    StatusOr<PointCloud> plain = parse_las(file.value(), "out.copc.laz");
    ASSERT_TRUE(plain.ok());
    test::expect_same_lidar_cloud(plain.value(), back.value());
    // And the records in the file are those records: the same as the LAS writer's of the input.
    EXPECT_TRUE(sorted_records(decoded_records(file.value()), r.value().header().record_length) == records14(in.cloud));
  }
}

TEST(CopcWrite, ASampleAtEachLevelTheSparseDeepAndTheCoincident) {
  // A tiny leaf bound makes a deep tree; every octree rule still holds.
  const PointCloud c = survey(40000, 11);
  CopcWriteOptions o;
  o.leaf_points = 16;
  CopcWritePlan plan;
  StatusOr<std::vector<char>> file = encode_copc(c, o, "deep.copc.laz", &plan);
  ASSERT_TRUE(file.ok());
  StatusOr<CopcReader> r = CopcReader::open(file.value(), "deep.copc.laz");
  ASSERT_TRUE(r.ok());
  StatusOr<std::vector<CopcNode>> nodes = r.value().nodes();
  ASSERT_TRUE(nodes.ok());
  EXPECT_GE(plan.depth, 3);
  EXPECT_EQ(std::size_t(r.value().deepest_level()), std::size_t(plan.depth));
  expect_octree(r.value(), nodes.value(), o.leaf_points);
  // The root is the first chunk: the coarse levels come first.
  EXPECT_EQ(nodes.value().front().key, CopcKey{});
  for (std::size_t i = 1; i < nodes.value().size(); ++i) EXPECT_LE(nodes.value()[i - 1].key.level, nodes.value()[i].key.level);

  // Points that coincide cannot be split: one a level down to the deepest, which keeps the rest.
  PointCloud same;
  same.quantization = Quantization{{0.01, 0.01, 0.01}, {0, 0, 0}};
  for (int i = 0; i < 5000; ++i) same.push(1.0f, 2.0f, 3.0f);
  same.push(9.0f, 2.0f, 3.0f);
  StatusOr<std::vector<char>> f2 = encode_copc(same, o, "same.copc.laz", &plan);
  ASSERT_TRUE(f2.ok()) << f2.status().message();
  EXPECT_EQ(plan.depth, kCopcMaxLevel);
  StatusOr<CopcReader> r2 = CopcReader::open(f2.value(), "same.copc.laz");
  ASSERT_TRUE(r2.ok());
  StatusOr<std::vector<CopcNode>> n2 = r2.value().nodes();
  ASSERT_TRUE(n2.ok());
  // The root keeps one of the 5000 and the lone point; levels 1 to 13 one each; 14 the rest.
  EXPECT_EQ(n2.value().size(), std::size_t(kCopcMaxLevel) + 1);
  EXPECT_EQ(plan.largest_node, 5000u - 1 - 13);
  StatusOr<PointCloud> back = r2.value().read(n2.value());
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(records14(back.value()) == records14(same));
}

// A second reader, npm laz-perf (tests/io/laz_perf_read.cjs, as in las_write_test.cpp), reads
// each COPC file we write as LAZ to the records our decoder reads, in file order. Without node
// or laz-perf@0.0.7 (tools/fetch-data.sh installs it into .cache/npm) the test fails, saying so.
// A hierarchy of more nodes than page_entries comes in pages (a subtree's each, the root page
// last): the same nodes, read lazily; the same chunks.
TEST(CopcWrite, ALargeHierarchyIsWrittenInPagesReadLazily) {
  const PointCloud c = survey(40000, 11);
  CopcWriteOptions one, paged;
  one.leaf_points = paged.leaf_points = 16;
  paged.page_entries = 16;
  CopcWritePlan p1, p2;
  StatusOr<std::vector<char>> f1 = encode_copc(c, one, "one.copc.laz", &p1), f2 = encode_copc(c, paged, "paged.copc.laz", &p2);
  ASSERT_TRUE(f1.ok() && f2.ok());
  EXPECT_EQ(p1.pages, 1u);
  EXPECT_EQ(p1.page_level, 0);
  EXPECT_GT(p2.nodes, 4 * 16u);  // 86
  EXPECT_GE(p2.page_level, 1);
  EXPECT_GT(p2.pages, 2u);
  StatusOr<CopcReader> r1 = CopcReader::open(f1.value(), "one"), r2 = CopcReader::open(f2.value(), "paged");
  ASSERT_TRUE(r1.ok() && r2.ok()) << r2.status().message();
  EXPECT_EQ(r2.value().pages_read(), 1u);
  EXPECT_LE(std::size_t(r2.value().info().root_bytes / 32), paged.page_entries);
  // A walk above the paged level reads the root page alone; down to it, a page a subtree reached.
  const int P = p2.page_level;
  StatusOr<std::vector<CopcNode>> top = r2.value().select([&](const CopcKey& k) { return k.level < P; });
  ASSERT_TRUE(top.ok());
  EXPECT_EQ(r2.value().pages_read(), 1u);
  StatusOr<std::vector<CopcNode>> down = r2.value().select([&](const CopcKey& k) { return k.level <= P; });
  ASSERT_TRUE(down.ok());
  const auto at_p = std::count_if(down.value().begin(), down.value().end(), [&](const CopcNode& n) { return n.key.level == P; });
  EXPECT_EQ(r2.value().pages_read(), 1u + std::size_t(at_p));
  StatusOr<std::vector<CopcNode>> n1 = r1.value().nodes(), n2 = r2.value().nodes();
  ASSERT_TRUE(n1.ok() && n2.ok()) << n2.status().message();
  EXPECT_EQ(r2.value().pages_read(), p2.pages);
  ASSERT_EQ(n1.value().size(), n2.value().size());
  for (std::size_t i = 0; i < n1.value().size(); ++i) {
    EXPECT_EQ(n1.value()[i].key, n2.value()[i].key);
    EXPECT_EQ(n1.value()[i].offset, n2.value()[i].offset);
    EXPECT_EQ(n1.value()[i].points, n2.value()[i].points);
  }
  expect_octree(r2.value(), n2.value(), paged.leaf_points);
  // The point data is the same bytes; only the hierarchy differs.
  EXPECT_TRUE(decoded_records(f1.value()) == decoded_records(f2.value()));
  const std::size_t data_end = std::size_t(r1.value().info().root_offset) - 60;
  EXPECT_TRUE(std::equal(f1.value().begin() + 500, f1.value().begin() + std::ptrdiff_t(data_end), f2.value().begin() + 500));
}

// Two other readers: npm laz-perf (tests/io/laz_perf_read.cjs) reads each COPC file we write as
// plain LAZ, and npm copc (copc.js 0.0.8, tests/io/copc_js_read.cjs) as a COPC client does,
// through the info VLR and every hierarchy page, node by node: both to the records our decoder
// reads, in file order, with every point inside its node's cube; copc.js also finds our nodes
// and pages (a paged hierarchy among the files). Without node, laz-perf@0.0.7 or copc@0.0.8
// (tools/fetch-data.sh installs both into .cache/npm) the test fails, saying so.
std::string run_node(const std::string& node_path, const char* script, const std::string& file) {
  return test::command_output("NODE_PATH='" + node_path + "' node '" + std::string(script) + "' '" + file + "' 2>&1");
}

TEST(CopcWrite, TheOraclesReadOurCopcToOurRecords) {
  const std::string node_path = std::getenv("NODE_PATH") ? std::getenv("NODE_PATH") : PX_LAZ_PERF_MODULES;
  ASSERT_EQ(std::system("node --version >/dev/null 2>&1"), 0) << "node is missing: tools/install-deps.sh installs it (with npm)";
  for (const char* package : {"laz-perf", "copc"})
    ASSERT_TRUE(std::filesystem::exists(node_path + "/" + package))
        << node_path << "/" << package << " is missing: run tools/fetch-data.sh (it installs npm laz-perf@0.0.7 and copc@0.0.8 there, test-only)";
  const std::string dir = temp_dir();
  struct Written {
    std::string name, path;
    std::size_t points = 0;
  };
  std::vector<Written> written;
  for (const Input& in : inputs()) {
    Written w{in.name, dir + "/" + std::to_string(written.size()) + ".copc.laz", in.cloud.size()};
    ASSERT_TRUE(write_copc(w.path, in.cloud).ok()) << in.name;
    written.push_back(w);
  }
  CopcWriteOptions paged;
  paged.leaf_points = 16;
  paged.page_entries = 16;
  const PointCloud c = survey(40000, 11);
  CopcWritePlan plan;
  Written w{"a survey in pages", dir + "/paged.copc.laz", c.size()};
  {
    StatusOr<std::vector<char>> f = encode_copc(c, paged, "paged.copc.laz", &plan);
    ASSERT_TRUE(f.ok());
    std::ofstream(w.path, std::ios::binary).write(f.value().data(), std::streamsize(f.value().size()));
  }
  ASSERT_GT(plan.pages, 2u);
  written.push_back(w);
  for (const Written& f : written) {
    SCOPED_TRACE(f.name);
    const std::vector<char> file = read_bytes(f.path);
    const std::vector<char> records = decoded_records(file);
    test::Sha256 sha;
    sha.add(records.data(), records.size());
    const std::string hash = "\"sha256\":\"" + sha.hex() + "\"", n = "\"n\":" + std::to_string(f.points) + ",";
    const std::string lp = run_node(node_path, PX_LAZ_ORACLE, f.path);
    EXPECT_NE(lp.find(hash), std::string::npos) << lp;
    EXPECT_NE(lp.find(n), std::string::npos) << lp;
    const std::string cj = run_node(node_path, PX_COPC_JS_READ, f.path);
    EXPECT_NE(cj.find(hash), std::string::npos) << cj;
    EXPECT_NE(cj.find(n), std::string::npos) << cj;
    EXPECT_NE(cj.find("\"points\":" + std::to_string(f.points) + ","), std::string::npos) << cj;
    EXPECT_NE(cj.find("\"outside\":0,"), std::string::npos) << cj;
    StatusOr<CopcReader> r = CopcReader::open(file, f.name);
    ASSERT_TRUE(r.ok()) << r.status().message();
    StatusOr<std::vector<CopcNode>> nodes = r.value().nodes();
    ASSERT_TRUE(nodes.ok());
    EXPECT_NE(cj.find("\"pages\":" + std::to_string(r.value().pages_read()) + ","), std::string::npos) << cj;
    EXPECT_NE(cj.find("\"nodes\":" + std::to_string(nodes.value().size()) + ","), std::string::npos) << cj;
  }
  std::filesystem::remove_all(dir);
}

// Six views of the paper display splatted by MVR (the placed cloud's radii), luma.
std::vector<std::vector<float>> six_views(const PointCloud& placed, const Display& d) {
  const std::vector<ViewId> views = {{0, 0}, {79, 0}, {40, 40}, {0, 79}, {79, 79}, {20, 60}};
  std::vector<std::vector<float>> out(views.size());
  const SplatPoints all = prepare_splat_points(placed, d, 4);
  render_mvr_views(AllPoints(all), d, RenderSettings{}, views, [&](ViewId v, std::span<const Rgba8> px) {
    out[std::size_t(std::find(views.begin(), views.end(), v) - views.begin())] = luma(px);
  });
  return out;
}

// The first frame of a file as a still source placed on d reads it (at tolerance_px, or whole),
// and six of its views.
struct Shown {
  std::size_t nodes_read = 0, points = 0;
  std::vector<std::vector<float>> views;
};
Shown shown(const std::string& path, const Display& d, std::optional<double> tolerance_px) {
  Shown out;
  StatusOr<std::unique_ptr<FrameSource>> source = open_frame_source(path);
  EXPECT_TRUE(source.ok());
  if (!source.ok()) return out;
  PlacerSettings ps;
  ps.show_tolerance_px = tolerance_px;
  FramePlacer placer(*source.value(), d, ps);
  StatusOr<PlacedFrame*> f = placer.frame(0);
  EXPECT_TRUE(f.ok()) << f.status().message();
  if (!f.ok()) return out;
  out.nodes_read = source.value()->copc_read() ? source.value()->copc_read()->nodes_read : 0;
  out.points = f.value()->cloud->size();
  out.views = six_views(*f.value()->cloud, d);
  return out;
}

double ssim_min(const Shown& a, const Shown& b, const Display& d) {
  double lo = 1.0;
  for (std::size_t i = 0; i < a.views.size() && i < b.views.size(); ++i)
    lo = std::min(lo, ssim(a.views[i], b.views[i], d.lenses_x(), d.lenses_y()));
  return lo;
}

// What a display shows of a file we wrote (source/copc_view.h, the still-file path): at a
// coarse tolerance fewer nodes and points than the file's, a picture close to the whole
// file's; and the root alone, the coarsest, is a grid sample: closer to the whole than as
// many points drawn at random.
TEST(CopcWrite, ADisplayReadsPartOfOurFileAndSeesTheWhole) {
  const std::string dir = temp_dir(), path = dir + "/survey.copc.laz";
  const PointCloud c = survey(200000, 3);
  CopcWritePlan plan;
  CopcWriteOptions fine_leaves;  // (a file of 200,000 points with the default's leaves has 9 nodes)
  fine_leaves.leaf_points = 4096;
  ASSERT_TRUE(write_copc(path, c, fine_leaves, &plan).ok());
  const Display d = paper_display();
  StatusOr<CopcShown> fine = read_copc_shown(read_bytes(path), path, d, FitMode::Auto, Axis::Z, 0.01);
  ASSERT_TRUE(fine.ok());
  EXPECT_EQ(fine.value().stats.nodes_read, plan.nodes);
  EXPECT_EQ(fine.value().stats.points_read, 200000u);

  const Shown whole = shown(path, d, std::nullopt), part = shown(path, d, 0.25), root = shown(path, d, 0.5);
  EXPECT_EQ(whole.points, 200000u);
  EXPECT_GT(part.nodes_read, 1u);
  EXPECT_LT(part.nodes_read, plan.nodes / 4);  // 9 of 71
  EXPECT_LT(part.points, 100000u);             // 70,489
  EXPECT_GE(ssim_min(whole, part, d), 0.99);   // 0.9954
  EXPECT_EQ(root.nodes_read, 1u);
  // As many points at random (the rest of the file's order kept), written as one node.
  PointCloud sub = c;
  std::vector<std::uint8_t> keep(c.size(), 0);
  std::mt19937 rng(5);
  for (std::size_t i = 0; i < keep.size(); ++i) keep[i] = rng() % c.size() < root.points;
  keep_points(sub, keep);
  CopcWriteOptions one;
  one.leaf_points = 1u << 30;
  ASSERT_TRUE(write_copc(dir + "/random.copc.laz", sub, one).ok());
  const Shown random = shown(dir + "/random.copc.laz", d, std::nullopt);
  EXPECT_NEAR(double(random.points), double(root.points), 0.05 * double(root.points));
  EXPECT_GT(ssim_min(whole, root, d), ssim_min(whole, random, d) + 0.01);  // 0.913 against 0.894
  std::filesystem::remove_all(dir);
}

TEST(CopcWrite, ErrorsAreOneLineAndNothingIsWritten) {
  const std::string dir = temp_dir();
  // An unwritable path.
  const PointCloud c = survey(1000);
  Status s = write_copc("/nonexistent-dir/out.copc.laz", c);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("/nonexistent-dir/out.copc.laz: cannot write"), std::string::npos) << s.message();
  EXPECT_EQ(s.message().find('\n'), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists("/nonexistent-dir/out.copc.laz"));
  // A coordinate outside LAS's int32 at the cloud's scale, and a cloud of no points.
  PointCloud far = survey(100);
  far.quantization = Quantization{{1e-6, 1e-6, 1e-6}, far.origin};
  far.x[7] = 5000.0f;
  s = write_copc(dir + "/far.copc.laz", far);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("far.copc.laz: point 7's x"), std::string::npos) << s.message();
  EXPECT_EQ(s.message().find('\n'), std::string::npos);
  s = write_copc(dir + "/empty.copc.laz", PointCloud{});
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("empty.copc.laz: the cloud has no points"), std::string::npos) << s.message();
  EXPECT_TRUE(std::filesystem::is_empty(dir)) << "no file, no temporary";
  std::filesystem::remove_all(dir);
}

// Variable LAZ chunks (encode_laz_variable): the chunk table lists each chunk's points and
// bytes, and the chunks decode to the records; sizes that do not add up are errors.
TEST(LazWriteVariable, ChunksOfTheSizesGivenDecodeToTheRecords) {
  LasWriteOptions o;
  o.las14 = true;
  StatusOr<LasRecords> r = las_records(survey(1000), o, "v");
  ASSERT_TRUE(r.ok());
  std::vector<std::uint64_t> sizes = {1, 500, 2};  // then 1 to 9 points each (so that the table's models adapt)
  for (std::uint64_t left = 497, i = 0; left > 0; ++i) {
    sizes.push_back(std::min<std::uint64_t>(left, 1 + (i * 5) % 9));
    left -= sizes.back();
  }
  const std::size_t offset = las_head(r.value(), o, {}).size() + laszip_vlr_bytes(r.value().plan.format, r.value().plan.record_length);
  StatusOr<LazOutput> z = encode_laz_variable(r.value().records, r.value().plan.format, r.value().plan.record_length, offset, sizes);
  ASSERT_TRUE(z.ok()) << z.status().message();
  std::vector<char> file = las_head(r.value(), o, z.value().vlr);
  ASSERT_EQ(file.size(), offset);
  file.insert(file.end(), z.value().points.begin(), z.value().points.end());
  const auto f = test::read_las_facts(file);
  StatusOr<LazDecoder> d = LazDecoder::open(file, *f, "v.laz");
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d.value().chunk_size(), 0xFFFFFFFFu);
  ASSERT_EQ(d.value().chunks().size(), sizes.size());
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    EXPECT_EQ(d.value().chunks()[i].points, sizes[i]);
    EXPECT_EQ(d.value().chunks()[i].bytes, z.value().chunk_bytes[i]);
  }
  EXPECT_TRUE(decoded_records(file) == r.value().records);
  const std::vector<std::uint64_t> short_sizes = {1, 500}, empty_chunk = {1000, 0};
  EXPECT_FALSE(encode_laz_variable(r.value().records, r.value().plan.format, r.value().plan.record_length, offset, short_sizes).ok());
  EXPECT_FALSE(encode_laz_variable(r.value().records, r.value().plan.format, r.value().plan.record_length, offset, empty_chunk).ok());
}

// POINT14's GPS time (items v3) when a time equals another sequence's last one: the encoder
// switches to that sequence and codes a zero difference (v3 has no "unchanged" symbol: its
// 511 starts a sequence). A COPC node's Morton order does this all the time.
TEST(LazWriteVariable, AGpsTimeThatReturnsToAnotherSequenceRoundTrips) {
  PointCloud c = survey(64);
  c.color16.clear(), c.color.clear(), c.has_file_color = false;  // format 6
  const double times[] = {1000.0, 1.0e12, 1000.0, 1000.0, 1.0e12, 1000.5, 1.0e12, 1000.5, 5.0, 1000.5, 1000.5, 5.0};
  for (std::size_t i = 0; i < c.size(); ++i) c.gps_time[i] = times[i % std::size(times)];
  LasWriteOptions o;
  o.compress = true;
  o.chunk_size = 40;
  StatusOr<std::vector<char>> laz = encode_las(c, o, "gps.laz");
  ASSERT_TRUE(laz.ok());
  StatusOr<PointCloud> back = parse_las(laz.value(), "gps.laz");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back.value().gps_time, c.gps_time);
}

// The streaming writer (CopcStreamWriter), on the synthetic terrain scan
// (support/terrain_scan.h: the 1 G-point benchmark's scene, here to level 2: 262 k points).

// `parallax info path`'s output.
std::string parallax_info(const std::string& path) {
  return test::command_output(std::string("'") + PX_PARALLAX + "' info '" + path + "' 2>&1");
}

// A streamed file read back: the nodes added, in the order added, each to the records the
// scan makes for its key; the header's counts, bounds, cube and spacing; our octree's rules
// (every parent present, every point in its cube, one point a cell in a node with children).
void expect_streamed(const std::string& path, const test::TerrainScan& scan, const test::TerrainWrite& w) {
  const std::vector<char> file = read_bytes(path);
  StatusOr<CopcReader> r = CopcReader::open(file, path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  StatusOr<std::vector<CopcNode>> nodes = r.value().nodes();
  ASSERT_TRUE(nodes.ok()) << nodes.status().message();
  ASSERT_EQ(nodes.value().size(), w.keys.size());
  EXPECT_EQ(r.value().header().count, w.points);
  EXPECT_EQ(r.value().header().format, 7);
  EXPECT_EQ(r.value().header().points_by_return[0] + r.value().header().points_by_return[1], w.points);
  const CopcStreamHeader h = scan.header();
  EXPECT_EQ(r.value().info().halfsize, h.halfsize);
  EXPECT_EQ(r.value().info().center, h.center);
  EXPECT_EQ(r.value().info().spacing, 2.0 * h.halfsize / kCopcGridCells);
  std::vector<char> all;  // the records in file order
  std::array<std::int64_t, 3> lo{}, hi{};
  lo.fill(std::numeric_limits<std::int64_t>::max()), hi.fill(std::numeric_limits<std::int64_t>::min());
  double t_lo = 1e300, t_hi = -1e300;
  for (std::size_t i = 0; i < w.keys.size(); ++i) {
    const CopcNode& n = nodes.value()[i];
    ASSERT_EQ(n.key, w.keys[i]) << i;
    std::vector<char> want;
    scan.node_records(n.key, want);
    ASSERT_EQ(std::size_t(n.points) * 36, want.size()) << key_name(n.key);
    std::vector<char> got(want.size());
    ASSERT_TRUE(r.value().decoder().decode(n.chunk(), got).ok());
    ASSERT_TRUE(got == want) << key_name(n.key) << ": the records added";
    all.insert(all.end(), want.begin(), want.end());
    for (std::size_t p = 0; p < n.points; ++p)
      for (std::size_t k = 0; k < 3; ++k) {
        const std::int64_t v = load<std::int32_t>(want.data() + 36 * p + 4 * k);
        lo[k] = std::min(lo[k], v), hi[k] = std::max(hi[k], v);
      }
    for (std::size_t p = 0; p < n.points; ++p) {
      const double t = load<double>(want.data() + 36 * p + 22);
      t_lo = std::min(t_lo, t), t_hi = std::max(t_hi, t);
    }
  }
  EXPECT_EQ(all.size(), std::size_t(w.points) * 36);
  for (std::size_t k = 0; k < 3; ++k) {
    const Quantization& q = r.value().header().quantization;
    EXPECT_DOUBLE_EQ(r.value().header().min[k], double(lo[k]) * q.scale[k] + q.offset[k]);
    EXPECT_DOUBLE_EQ(r.value().header().max[k], double(hi[k]) * q.scale[k] + q.offset[k]);
  }
  EXPECT_EQ(r.value().info().gps_min, t_lo);
  EXPECT_EQ(r.value().info().gps_max, t_hi);
  EXPECT_TRUE(decoded_records(file) == all) << "the plain LAZ decoder, through the chunk table";
  expect_octree(r.value(), nodes.value(), 1u << 20);
}

TEST(CopcStream, TheTerrainReadsBackToTheNodesAndRecordsAdded) {
  const std::string dir = temp_dir(), path = dir + "/terrain.copc.laz";
  const test::TerrainScan scan({});
  StatusOr<test::TerrainWrite> w = test::write_terrain_copc(scan, path, 2);
  ASSERT_TRUE(w.ok()) << w.status().message();
  EXPECT_GT(w.value().points, 250000u);  // of (128 x 4)^2 = 262,144 cells, those the walk reached
  EXPECT_LE(w.value().points, 262144u);
  EXPECT_EQ(w.value().plan.pages, 1u);
  EXPECT_EQ(w.value().plan.depth, 2);
  EXPECT_EQ(w.value().plan.nodes, w.value().keys.size());
  expect_streamed(path, scan, w.value());
  // `info` reads it through its hierarchy.
  const std::string info = parallax_info(path);
  EXPECT_NE(info.find("copc      " + std::to_string(w.value().keys.size()) + " nodes in 1 hierarchy pages, levels 0..2"),
            std::string::npos)
      << info;
  EXPECT_NE(info.find(std::to_string(w.value().points)), std::string::npos) << info;
  // Classes of a scan: ground, high vegetation and buildings, each a good share.
  std::vector<char> root;
  scan.node_records(CopcKey{}, root);
  std::size_t by_class[7] = {};
  for (std::size_t p = 0; p < root.size() / 36; ++p) ++by_class[std::min<std::size_t>(6, std::size_t(std::uint8_t(root[36 * p + 16])))];
  EXPECT_GT(by_class[2], root.size() / 36 / 4);
  EXPECT_GT(by_class[5], root.size() / 36 / 20);
  EXPECT_GT(by_class[6], root.size() / 36 / 50);
  std::filesystem::remove_all(dir);
}

// Pages: the same scan with pages of at most 8 entries lists the same nodes and the same
// chunk bytes; a walk of the root alone reads one page; `info` and copc.js find the pages,
// and both oracles (laz-perf as plain LAZ, copc.js through the hierarchy) read both files to
// our records.
TEST(CopcStream, PagesAndTheOraclesReadTheSameNodes) {
  const std::string node_path = std::getenv("NODE_PATH") ? std::getenv("NODE_PATH") : PX_LAZ_PERF_MODULES;
  ASSERT_EQ(std::system("node --version >/dev/null 2>&1"), 0) << "node is missing: tools/install-deps.sh installs it (with npm)";
  for (const char* package : {"laz-perf", "copc"})
    ASSERT_TRUE(std::filesystem::exists(node_path + "/" + package))
        << node_path << "/" << package << " is missing: run tools/fetch-data.sh (it installs npm laz-perf@0.0.7 and copc@0.0.8 there, test-only)";
  const std::string dir = temp_dir(), one = dir + "/one.copc.laz", paged = dir + "/paged.copc.laz";
  test::TerrainScanOptions o;
  o.seed = 5;
  const test::TerrainScan scan(o);
  StatusOr<test::TerrainWrite> w1 = test::write_terrain_copc(scan, one, 2);
  StatusOr<test::TerrainWrite> w2 = test::write_terrain_copc(scan, paged, 2, 8);
  ASSERT_TRUE(w1.ok() && w2.ok());
  EXPECT_EQ(w1.value().plan.pages, 1u);
  ASSERT_GT(w2.value().plan.pages, 2u);
  EXPECT_EQ(w2.value().plan.page_level, 1);
  expect_streamed(paged, scan, w2.value());
  const std::vector<char> f1 = read_bytes(one), f2 = read_bytes(paged);
  StatusOr<CopcReader> r = CopcReader::open(f2, "paged");
  ASSERT_TRUE(r.ok());
  StatusOr<std::vector<CopcNode>> root = r.value().select([](const CopcKey&) { return false; });
  ASSERT_TRUE(root.ok());
  EXPECT_EQ(root.value().size(), 1u);
  EXPECT_EQ(r.value().pages_read(), 1u) << "the root alone: the root page alone";
  ASSERT_TRUE(r.value().nodes().ok());
  EXPECT_EQ(r.value().pages_read(), w2.value().plan.pages);
  StatusOr<CopcReader> r1 = CopcReader::open(f1, "one");
  ASSERT_TRUE(r1.ok());
  const std::size_t data_end = std::size_t(r1.value().info().root_offset) - 60;
  ASSERT_LE(data_end, f2.size());
  EXPECT_TRUE(std::equal(f1.begin() + 500, f1.begin() + std::ptrdiff_t(data_end), f2.begin() + 500)) << "the same chunks";
  const std::string info = parallax_info(paged);
  EXPECT_NE(info.find(std::to_string(w2.value().keys.size()) + " nodes in " + std::to_string(w2.value().plan.pages) +
                      " hierarchy pages, levels 0..2"),
            std::string::npos)
      << info;
  for (const std::string& path : {one, paged}) {
    SCOPED_TRACE(path);
    const std::vector<char> records = decoded_records(read_bytes(path));
    test::Sha256 sha;
    sha.add(records.data(), records.size());
    const std::string hash = "\"sha256\":\"" + sha.hex() + "\"", n = "\"n\":" + std::to_string(w2.value().points) + ",";
    const std::string lp = run_node(node_path, PX_LAZ_ORACLE, path);
    EXPECT_NE(lp.find(hash), std::string::npos) << lp;
    EXPECT_NE(lp.find(n), std::string::npos) << lp;
    const std::string cj = run_node(node_path, PX_COPC_JS_READ, path);
    EXPECT_NE(cj.find(hash), std::string::npos) << cj;
    EXPECT_NE(cj.find("\"outside\":0,"), std::string::npos) << cj;
    EXPECT_NE(cj.find("\"nodes\":" + std::to_string(w2.value().keys.size()) + ","), std::string::npos) << cj;
    EXPECT_NE(cj.find("\"pages\":" + std::to_string(path == one ? 1 : w2.value().plan.pages) + ","), std::string::npos) << cj;
  }
  std::filesystem::remove_all(dir);
}

// A failing add or finish: one line naming the file and the node, no file, no temporary, and
// nothing more added after.
TEST(CopcStream, ABadNodeIsOneLineAndLeavesNoFile) {
  const std::string dir = temp_dir(), path = dir + "/bad.copc.laz";
  const test::TerrainScan scan({});
  std::vector<char> root, a, b;
  scan.node_records(CopcKey{}, root);
  scan.node_records(CopcKey{1, 0, 0, 0}, a);
  ASSERT_FALSE(root.empty());
  ASSERT_FALSE(a.empty());
  struct Case {
    const char* what;
    std::vector<std::pair<CopcKey, const std::vector<char>*>> adds;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"outside the cube", {{CopcKey{}, &root}, {CopcKey{1, 2, 0, 0}, &a}}, "bad.copc.laz: node 1-2-0-0: outside the cube"},
      {"a negative key", {{CopcKey{}, &root}, {CopcKey{1, 0, -1, 0}, &a}}, "bad.copc.laz: node 1-0--1-0: outside the cube"},
      {"added twice", {{CopcKey{}, &root}, {CopcKey{}, &root}}, "bad.copc.laz: node 0-0-0-0: added twice"},
      {"no parent", {{CopcKey{}, &root}, {CopcKey{2, 0, 0, 0}, &a}}, "bad.copc.laz: node 2-0-0-0: its parent 1-0-0-0 was not added"},
      {"no root", {{CopcKey{1, 0, 0, 0}, &a}}, "bad.copc.laz: node 1-0-0-0: its parent 0-0-0-0 was not added"},
      {"points outside", {{CopcKey{}, &root}, {CopcKey{1, 1, 0, 0}, &a}}, "bad.copc.laz: node 1-1-0-0: point 0's x"},
      {"no records", {{CopcKey{}, &b}}, "bad.copc.laz: node 0-0-0-0: 0 bytes are not whole records of 36"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    StatusOr<CopcStreamWriter> w = CopcStreamWriter::open(path, scan.header());
    ASSERT_TRUE(w.ok()) << w.status().message();
    Status s = ok_status();
    for (const auto& [key, records] : c.adds)
      if (s.ok()) s = w.value().add_node(key, *records);
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.message().find(c.message), std::string::npos) << s.message();
    EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
    EXPECT_TRUE(std::filesystem::is_empty(dir)) << "no file, no temporary, at once";
    EXPECT_FALSE(w.value().add_node(CopcKey{}, root).ok());
    StatusOr<CopcWritePlan> f = w.value().finish();
    ASSERT_FALSE(f.ok());
    EXPECT_NE(f.status().message().find("the COPC writer has failed"), std::string::npos) << f.status().message();
    EXPECT_TRUE(std::filesystem::is_empty(dir));
  }
  // Finishing with no nodes; a writer dropped unfinished; an unwritable path; a bad header.
  {
    StatusOr<CopcStreamWriter> w = CopcStreamWriter::open(path, scan.header());
    ASSERT_TRUE(w.ok());
    EXPECT_FALSE(std::filesystem::is_empty(dir)) << "the temporary, while writing";
    StatusOr<CopcWritePlan> f = w.value().finish();
    ASSERT_FALSE(f.ok());
    EXPECT_NE(f.status().message().find("bad.copc.laz: no nodes added"), std::string::npos) << f.status().message();
  }
  {
    StatusOr<CopcStreamWriter> w = CopcStreamWriter::open(path, scan.header());
    ASSERT_TRUE(w.ok());
    ASSERT_TRUE(w.value().add_node(CopcKey{}, root).ok());
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir)) << "dropped unfinished: no file";
  StatusOr<CopcStreamWriter> bad = CopcStreamWriter::open("/nonexistent-dir/out.copc.laz", scan.header());
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("/nonexistent-dir/out.copc.laz: cannot write"), std::string::npos);
  CopcStreamHeader h = scan.header();
  h.format = 3;
  StatusOr<CopcStreamWriter> format3 = CopcStreamWriter::open(path, h);
  ASSERT_FALSE(format3.ok());
  EXPECT_NE(format3.status().message().find("bad.copc.laz: COPC point format 3 (6, 7 or 8)"), std::string::npos);
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace px
