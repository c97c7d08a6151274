#include "source/large_scan.h"

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "io/ply.h"
#include "lod/lod_view.h"
#include "source/large_scan_internal.h"
#include "support/fixtures.h"

namespace px {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("px_large_scan_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// A terrain-like sheet of n points over 40 x 30 m (z up, as a LAS tile), coloured, far from
// the origin (georeferenced), written as binary PLY.
PointCloud terrain(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  PointCloud c;
  c.origin = {500000.0, 4000000.0, 100.0};
  for (std::size_t i = 0; i < n; ++i) {
    const double x = 40.0 * u(rng), y = 30.0 * u(rng);
    c.push(float(x), float(y), float(2.0 * std::sin(x / 5.0) * std::cos(y / 4.0)));
    c.color.push_back(pack_rgba(std::uint8_t(100 + 100 * u(rng)), 150, std::uint8_t(x * 6)));
  }
  c.has_file_color = true;
  return c;
}

LargeScanOptions options(const fs::path& cache) {
  LargeScanOptions o;
  o.cache_dir = cache.string();
  o.policy.up = Axis::Z;
  o.block_points = 4096;  // many blocks
  o.tolerance_px = 0.5;     // cells coarse enough for a few hundred thousand points
  return o;
}

void expect_same_lod(const Lod& a, const Lod& b) {
  EXPECT_EQ(a.depth, b.depth);
  ASSERT_EQ(a.levels.size(), b.levels.size());
  for (std::size_t l = 0; l < a.levels.size(); ++l) {
    EXPECT_EQ(a.levels[l].cell, b.levels[l].cell);
    EXPECT_EQ(a.levels[l].chunk_begin, b.levels[l].chunk_begin);
    EXPECT_EQ(a.levels[l].points.x, b.levels[l].points.x);
    EXPECT_EQ(a.levels[l].points.color, b.levels[l].points.color);
    EXPECT_EQ(a.levels[l].points.radius, b.levels[l].points.radius);
  }
}

TEST(LargeScan, OutOfCoreBuildsTheLevelsOfTheWholeCloudInMemory) {
  // Blocks of 4,096 points, three passes over the file: the levels the in-memory path builds
  // from the whole placed cloud without radii (the same cells; means equal to float rounding).
  const fs::path dir = scratch("levels");
  const PointCloud c = terrain(200000, 1);
  ASSERT_TRUE(write_ply((dir / "t.ply").string(), c).ok());
  const Display d = paper_display();
  const LargeScanOptions opt = options(dir / "cache");
  StatusOr<LargeScan> scan = open_large_scan((dir / "t.ply").string(), d, opt);
  ASSERT_TRUE(scan.ok()) << scan.status().message();
  EXPECT_FALSE(scan.value().from_cache);
  EXPECT_EQ(scan.value().points, c.size());

  PointCloud placed = read_ply((dir / "t.ply").string()).value();
  orient_up(placed, Axis::Z);
  apply_placement(placed, scan.value().placement);
  LodBuildOptions o;
  o.method = LodMethod::Hash;
  o.keep_input = false;
  o.finest_cell = finest_useful_cell(placed, d, opt.tolerance_px);
  const Lod ref = build_lod(placed, o);
  const Lod& lod = scan.value().lod;
  ASSERT_EQ(lod.levels.size(), ref.levels.size());
  for (std::size_t l = 0; l < ref.levels.size(); ++l) {
    // Equal cell for cell (measured: 15,669, 4,044, 1,016 and 251 cells at both): the
    // out-of-core grid's bounds, placed in double from the blocks', round to the placed
    // cloud's float bounds. A grid 5e-8 m off in x alone moves points across cell edges: 5
    // cells fewer at level 0, 1 more at levels 1 and 2.
    EXPECT_EQ(lod.levels[l].size(), ref.levels[l].size()) << l;
  }
  EXPECT_GT(lod.levels.front().cell, 0.0f);  // no level 0
}

TEST(LargeScan, TheSecondRunReadsTheCacheAndAChangedFileRebuildsIt) {
  const fs::path dir = scratch("cache");
  const std::string file = (dir / "t.ply").string();
  ASSERT_TRUE(write_ply(file, terrain(200000, 2)).ok());
  const Display d = paper_display();
  const LargeScanOptions o = options(dir / "cache");
  StatusOr<LargeScan> first = open_large_scan(file, d, o);
  ASSERT_TRUE(first.ok()) << first.status().message();
  ASSERT_TRUE(fs::exists(first.value().cache_path));
  StatusOr<LargeScan> second = open_large_scan(file, d, o);
  ASSERT_TRUE(second.ok());
  EXPECT_TRUE(second.value().from_cache);
  EXPECT_EQ(second.value().cache_note, "");
  expect_same_lod(first.value().lod, second.value().lod);
  EXPECT_EQ(second.value().placement.scale, first.value().placement.scale);
  EXPECT_EQ(second.value().points, first.value().points);

  // Another display: another cache file.
  Display other = d;
  other.viewing_distance_m = 3.0;
  StatusOr<LargeScan> third = open_large_scan(file, other, o);
  ASSERT_TRUE(third.ok());
  EXPECT_FALSE(third.value().from_cache);
  EXPECT_NE(third.value().cache_path, first.value().cache_path);

  // Each stamp on its own rebuilds it, and says so; the rebuilt cache is then read.
  const auto rebuilt = [&](const char* what, std::size_t points) {
    StatusOr<LargeScan> changed = open_large_scan(file, d, o);
    ASSERT_TRUE(changed.ok()) << what;
    EXPECT_FALSE(changed.value().from_cache) << what;
    EXPECT_NE(changed.value().cache_note.find("changed"), std::string::npos) << what << ": " << changed.value().cache_note;
    EXPECT_EQ(changed.value().points, points) << what;
    StatusOr<LargeScan> again = open_large_scan(file, d, o);
    ASSERT_TRUE(again.ok()) << what;
    EXPECT_TRUE(again.value().from_cache) << what;
  };
  // The same bytes, a new modification time (touched, or copied over with the same size).
  const auto size = fs::file_size(file);
  fs::last_write_time(file, fs::last_write_time(file) + std::chrono::seconds(1));
  rebuilt("a new modification time", 200000);
  // Another size, the old modification time (rewritten within the file system's clock tick,
  // or its time set back).
  const fs::file_time_type time = fs::last_write_time(file);
  ASSERT_TRUE(write_ply(file, terrain(200001, 3)).ok());
  fs::last_write_time(file, time);
  ASSERT_NE(fs::file_size(file), size);
  ASSERT_EQ(fs::last_write_time(file), time);
  rebuilt("a new size", 200001);
}

TEST(LargeScan, ADamagedCacheIsRebuiltNeverTrusted) {
  const fs::path dir = scratch("damaged");
  const std::string file = (dir / "t.ply").string();
  ASSERT_TRUE(write_ply(file, terrain(200000, 4)).ok());
  const Display d = paper_display();
  const LargeScanOptions o = options(dir / "cache");
  StatusOr<LargeScan> first = open_large_scan(file, d, o);
  ASSERT_TRUE(first.ok());
  const std::string cache = first.value().cache_path;
  const auto size = fs::file_size(cache);
  for (const std::uintmax_t at : {std::uintmax_t(3), size / 2, size - 1}) {  // magic, levels, checksum
    {
      std::fstream f(cache, std::ios::in | std::ios::out | std::ios::binary);
      f.seekg(std::streamoff(at));
      char b = 0;
      f.read(&b, 1);
      b = char(b ^ 0x5a);
      f.seekp(std::streamoff(at));
      f.write(&b, 1);
    }
    StatusOr<LargeScan> s = open_large_scan(file, d, o);
    ASSERT_TRUE(s.ok()) << at;
    EXPECT_FALSE(s.value().from_cache) << at;
    EXPECT_NE(s.value().cache_note.find(cache), std::string::npos) << s.value().cache_note;
    expect_same_lod(first.value().lod, s.value().lod);
  }
  fs::resize_file(cache, size / 3);  // truncated
  StatusOr<LargeScan> s = open_large_scan(file, d, o);
  ASSERT_TRUE(s.ok());
  EXPECT_FALSE(s.value().from_cache);
  EXPECT_EQ(fs::file_size(cache), size);
}

TEST(LargeScan, ErrorsNameTheFileAndWhatIsWrong) {
  const fs::path dir = scratch("errors");
  const Display d = paper_display();
  const LargeScanOptions o = options(dir / "cache");
  auto error_of = [&](const std::string& file, const LargeScanOptions& opt) {
    StatusOr<LargeScan> s = open_large_scan(file, d, opt);
    return s.ok() ? std::string("ok") : s.status().message();
  };
  EXPECT_NE(error_of((dir / "missing.ply").string(), o).find("missing.ply"), std::string::npos);
  {  // ASCII
    std::ofstream f(dir / "a.ply");
    f << "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n";
  }
  EXPECT_NE(error_of((dir / "a.ply").string(), o).find("ASCII"), std::string::npos);
  PointCloud grey = terrain(20000, 5);
  grey.color.clear();
  grey.has_file_color = false;
  ASSERT_TRUE(write_ply((dir / "grey.ply").string(), grey).ok());
  EXPECT_NE(error_of((dir / "grey.ply").string(), o).find("colour is missing"), std::string::npos);
  PointCloud sparse = terrain(500, 6);  // 500 points over 40 x 30 m at the paper display
  ASSERT_TRUE(write_ply((dir / "sparse.ply").string(), sparse).ok());
  EXPECT_NE(error_of((dir / "sparse.ply").string(), o).find("too sparsely"), std::string::npos);
  LargeScanOptions bad = o;
  bad.cache_dir = (dir / "sparse.ply").string();  // a file, not a folder
  EXPECT_NE(error_of((dir / "sparse.ply").string(), bad).find("cache folder"), std::string::npos);
  LargeScanOptions intensity = o;
  intensity.policy.mode = ColorMode::Intensity;
  EXPECT_NE(error_of((dir / "sparse.ply").string(), intensity).find("not by intensity"), std::string::npos);
}

// fuzz_pxlod's first finding (docs/fuzzing.md): an array of no elements in a cache (a level
// without points, a level of detail without chunks) was copied with memcpy from a null
// data(), which is undefined (UBSan: null pointer passed as argument 1). Such a cache reads
// back, and its views find nothing to draw.
TEST(LargeScan, ACacheWithEmptyArraysReadsBack) {
  Lod lod;
  lod.depth = kChunkDepth;
  lod.levels.resize(1);
  lod.levels[0].cell = 0.5f;
  lod.levels[0].chunk_begin = {0};
  large_scan_detail::CacheHead h;
  h.stamp = {10, 20};
  const std::vector<char> bytes = large_scan_detail::cache_bytes("key", h, lod);
  large_scan_detail::CacheHead got;
  std::string note;
  const std::optional<Lod> read = large_scan_detail::parse_cache(bytes, "empty.pxlod", "key", h.stamp, got, note);
  ASSERT_TRUE(read.has_value()) << note;
  EXPECT_EQ(read->chunk_count(), 0u);
  ASSERT_EQ(read->levels.size(), 1u);
  EXPECT_EQ(read->levels[0].size(), 0u);
  EXPECT_EQ(read->levels[0].chunk_begin, std::vector<std::uint32_t>{0});
  const LodViewPoints views(*read, test::small_display(8, 6, 4, 4), 1, LodSelection{});
  EXPECT_EQ(views.choose(0.0, 0.0).points, 0u);
}

}  // namespace
}  // namespace px
