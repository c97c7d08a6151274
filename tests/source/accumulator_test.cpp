// --accumulate: what recent frames saw, kept in a voxel grid (source/accumulator.h).
#include "source/accumulator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <random>
#include <set>
#include <tuple>

#include <unistd.h>

#include <gtest/gtest.h>

#include "io/cloud_io.h"
#include "lod/lod.h"
#include "source/frame_source.h"
#include "support/fixtures.h"

namespace px {
namespace {

namespace fs = std::filesystem;

// n points of one colour in the box [x0, x0 + w] x [0, 1] x [0, 1], radius 0.001.
PointCloud box(float x0, float w, std::size_t n, Rgba8 color, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  PointCloud c;
  for (std::size_t i = 0; i < n; ++i) {
    c.push(x0 + w * u(rng), u(rng), u(rng));
    c.color.push_back(color);
    c.radius.push_back(0.001f);
  }
  return c;
}

std::size_t count_color(const PointCloud& c, Rgba8 color) {
  return std::size_t(std::count(c.color.begin(), c.color.end(), color));
}

const Rgba8 kRed = pack_rgba(255, 0, 0), kBlue = pack_rgba(0, 0, 255), kGreen = pack_rgba(0, 255, 0);

TEST(VoxelAccumulator, TwoSweepsOfTwoHalvesMakeTheWholeUntilTheOldOneExpires) {
  VoxelAccumulator acc(0.1f, /*seconds=*/1.0, 1 << 20);
  PointCloud out;
  acc.add(box(0.0f, 1.0f, 20000, kRed, 1), 0.0);   // the left half: 10 x 10 x 10 cells
  acc.add(box(1.0f, 1.0f, 20000, kBlue, 2), 0.5);  // the right half, half a second later
  acc.extract(out);
  EXPECT_EQ(count_color(out, kRed), 1000u);
  EXPECT_EQ(count_color(out, kBlue), 1000u);
  EXPECT_EQ(acc.stats().voxels, 2000u);
  // One point per voxel, at the mean of its points: inside its cell.
  for (std::size_t i = 0; i < out.size(); ++i) {
    ASSERT_GE(out.x[i], 0.0f);
    ASSERT_LT(out.x[i], 2.0f);
    ASSERT_FLOAT_EQ(out.radius[i], kLodRadiusPerCell * 0.1f);  // the cell's, larger than the points'
  }
  // 1.2 s after the left half was seen it is gone; the right half (0.7 s old) stays.
  acc.add(PointCloud{}, 1.2);
  acc.extract(out);
  EXPECT_EQ(count_color(out, kRed), 0u);
  EXPECT_EQ(count_color(out, kBlue), 1000u);
  EXPECT_EQ(acc.stats().expired, 1000u);
}

TEST(VoxelAccumulator, TheNewestFrameToSeeAVoxelReplacesWhatOlderOnesPutThere) {
  VoxelAccumulator acc(0.5f, 10.0, 1 << 20);
  acc.add(box(0.0f, 1.0f, 4000, kRed, 3), 0.0);
  acc.add(box(0.0f, 0.5f, 4000, kGreen, 4), 0.1);  // sees the left column of cells again
  PointCloud out;
  acc.extract(out);
  ASSERT_EQ(out.size(), 8u);  // 2 x 2 x 2 cells
  EXPECT_EQ(count_color(out, kGreen), 4u);
  EXPECT_EQ(count_color(out, kRed), 4u);
  for (std::size_t i = 0; i < out.size(); ++i) EXPECT_EQ(out.color[i] == kGreen, out.x[i] < 0.5f) << out.x[i];
}

TEST(VoxelAccumulator, MemoryStaysBoundedHoweverLongItRuns) {
  // Sweeps that each see a new 1 m slab of a corridor, seen for ever (a long decay): only the
  // newest max_voxels stay, and the grid's memory stops growing once it is full.
  const std::size_t max_voxels = 5000;
  VoxelAccumulator acc(0.1f, 1e9, max_voxels);
  std::size_t memory_at_50 = 0;
  for (int f = 0; f < 400; ++f) {
    acc.add(box(float(f), 1.0f, 3000, kRed, unsigned(f)), f / 30.0);
    ASSERT_LE(acc.stats().voxels, max_voxels);
    if (f == 50) memory_at_50 = acc.stats().memory_bytes;
  }
  const AccumulatorStats s = acc.stats();
  EXPECT_EQ(s.voxels, max_voxels);
  EXPECT_GT(s.evicted, 0u);
  EXPECT_LE(s.memory_bytes, memory_at_50 * 11 / 10) << memory_at_50;
  // What stays is the newest: the last slabs of the corridor.
  PointCloud out;
  acc.extract(out);
  EXPECT_GE(*std::min_element(out.x.begin(), out.x.end()), 394.0f);
}

TEST(FramePlacer, AnAccumulatingSequenceShowsWhatItsRecentFramesSaw) {
  const fs::path dir = fs::temp_directory_path() / ("px_accumulate_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  // Four sweeps, each of one quarter of a scene, at 30 frames a second.
  for (int k = 0; k < 4; ++k) {
    PointCloud c = box(float(k), 1.0f, 5000, 0, unsigned(k));
    for (std::size_t i = 0; i < c.size(); ++i) c.color[i] = pack_rgba(std::uint8_t(i), std::uint8_t(i >> 8), 0);
    c.radius.clear();
    ASSERT_TRUE(write_cloud((dir / ("sweep_" + std::to_string(k) + ".ply")).string(), c).ok());
  }
  StatusOr<std::unique_ptr<FrameSource>> source = open_frame_source(dir.string());
  ASSERT_TRUE(source.ok()) << source.status().message();
  AccumulateOptions a;
  a.seconds = 0.05;  // a frame and a half
  source.value()->set_accumulation(a);
  const Display d = test::small_display(16, 9, 8, 8);
  FramePlacer placer(*source.value(), d, FitMode::None);
  std::vector<std::size_t> sizes;
  std::vector<float> xs;
  for (std::size_t f = 0; f < 4; ++f) {
    StatusOr<PlacedFrame*> p = placer.frame(f);
    ASSERT_TRUE(p.ok()) << p.status().message();
    sizes.push_back(p.value()->cloud->size());
    xs = p.value()->cloud->x;
    const auto& stages = p.value()->stages.stages();
    EXPECT_TRUE(std::any_of(stages.begin(), stages.end(), [](const auto& st) { return st.first == "accumulate"; }));
  }
  // Frame 3 shows sweeps 2 and 3 (sweep 1 is 2 frames, 0.067 s, old): x from 2 to 4 m, both
  // quarters of it.
  ASSERT_FALSE(xs.empty());
  EXPECT_GE(*std::min_element(xs.begin(), xs.end()), 1.99f);
  EXPECT_LE(*std::max_element(xs.begin(), xs.end()), 4.0f);
  // Every cell sweeps 2 and 3 saw, one voxel each, the cells they share (at x = 3) showing
  // sweep 3's points, the newest; nothing of sweep 1. Measured: 3,257 voxels left of x = 3
  // (the cells only sweep 2 saw, of its 3,296) and 3,279 right (all of sweep 3's), at cells of
  // 57.3 mm: the cells are counted here from the same points.
  const double inv = 1.0 / double(placer.accumulation_stats()->cell);  // cells as the grid keys them
  std::set<std::array<long, 3>> third, either;  // the cells sweep 3 saw, and those either saw
  for (int k = 2; k <= 3; ++k) {
    const PointCloud sweep = box(float(k), 1.0f, 5000, 0, unsigned(k));  // as written above
    for (std::size_t i = 0; i < sweep.size(); ++i) {
      const std::array<long, 3> key{long(std::floor(sweep.x[i] * inv)), long(std::floor(sweep.y[i] * inv)),
                                    long(std::floor(sweep.z[i] * inv))};
      if (k == 3) third.insert(key);
      either.insert(key);
    }
  }
  EXPECT_EQ(xs.size(), either.size());
  EXPECT_EQ(std::size_t(std::count_if(xs.begin(), xs.end(), [](float x) { return x < 3.0f; })), either.size() - third.size());
  EXPECT_EQ(std::size_t(std::count_if(xs.begin(), xs.end(), [](float x) { return x > 3.0f; })), third.size());
  EXPECT_GT(sizes[1], sizes[0] * 3 / 2);
  const std::optional<AccumulatorStats> s = placer.accumulation_stats();
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->frames, 4u);
  EXPECT_GT(s->expired, 0u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace px
