// Frame sources and their placement: what `render`, `bench` and `eval` read frames from.
#include "source/frame_source.h"

#include "lod/lod_view.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include <gtest/gtest.h>

#include "io/cloud_io.h"
#include "support/fixtures.h"

namespace px {
namespace {

namespace fs = std::filesystem;

// A fresh directory under the test's temporary folder.
fs::path scratch_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("px_source_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// A small cloud shifted by dx along x: frame k of a sequence.
PointCloud frame_cloud(float dx) {
  PointCloud c = test::plane(-0.02, 0.02, -0.01, 0.01, 0.0, 20, 10);
  for (float& x : c.x) x += dx;
  c.z[0] = 0.01f;  // some depth, so the fit has three extents
  return c;
}

TEST(FrameSource, ASequenceListsTheFilesIoReadsInNameOrder) {
  const fs::path dir = scratch_dir("seq");
  ASSERT_TRUE(write_cloud((dir / "b.ply").string(), frame_cloud(0.01f)).ok());
  ASSERT_TRUE(write_cloud((dir / "a.drc").string(), frame_cloud(0.0f)).ok());
  ASSERT_TRUE(write_cloud((dir / "c.PLY").string(), frame_cloud(0.02f)).ok());  // any case, as io detects it
  std::ofstream(dir / "notes.txt") << "not a cloud\n";
  StatusOr<std::unique_ptr<FrameSource>> s = open_frame_source(dir.string());
  ASSERT_TRUE(s.ok()) << s.status().message();
  FrameSource& src = *s.value();
  EXPECT_EQ(src.frame_count(), 3u);
  EXPECT_TRUE(src.animated());
  EXPECT_EQ(src.describe(), "3 files from " + (dir / "a.drc").string());
  // Frames in name order, looping past the last.
  StageTimer t;
  // (world x of one point: readers keep a double origin and float offsets)
  const auto world_x = [&](std::size_t f) {
    const PointCloud c = src.load(f, t).value();
    return c.origin[0] + double(c.x[5]);
  };
  const double x0 = world_x(0), x1 = world_x(1), x3 = world_x(3);
  EXPECT_NEAR(x1 - x0, 0.01, 1e-4);
  EXPECT_EQ(x3, x0);
  EXPECT_GT(t.ms("load"), 0.0);
  // A glob picks the same way.
  StatusOr<std::unique_ptr<FrameSource>> g = open_frame_source((dir / "*.ply").string());
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g.value()->frame_count(), 1u);  // b.ply (the glob is case-sensitive, as the shell's)
  fs::remove_all(dir);
}

TEST(FrameSource, AScanKeepsItsClassesByThePolicyAndFreesTheColumns) {
  // autzen_trim.laz (../shared/data/laz): 26,107 ground points (class 2) of 110,000.
  ColorPolicy p;
  p.mode = ColorMode::Classification;
  p.classes = {2};
  StatusOr<std::unique_ptr<FrameSource>> s =
      open_frame_source(std::string(PX_LAZ_DATA_DIR) + "/PDAL/test/data/laz/autzen_trim.laz", 0, p);
  ASSERT_TRUE(s.ok()) << s.status().message();
  StageTimer t;
  StatusOr<PointCloud> c = s.value()->load(0, t);
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c.value().size(), 26107u);
  EXPECT_TRUE(c.value().categorical_color);
  for (const Rgba8 col : c.value().color) ASSERT_EQ(col, class_color(2));
  // Used by the policy, then freed: a frame's consumers read position, colour and radius.
  EXPECT_EQ(c.value().classification.capacity(), 0u);
  EXPECT_EQ(c.value().gps_time.capacity(), 0u);
  EXPECT_EQ(c.value().color16.capacity(), 0u);
  EXPECT_EQ(s.value()->color_use().mode, ColorMode::Classification);
}

TEST(FrameSource, ErrorsNameTheInputAndWhatIsWrong) {
  const fs::path dir = scratch_dir("empty");
  std::ofstream(dir / "readme.md") << "#\n";
  StatusOr<std::unique_ptr<FrameSource>> s = open_frame_source(dir.string());
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().message(), dir.string() + ": the directory holds no point-cloud files (.ply, .drc, .pcd, .las, .laz, .vdb)");
  s = open_frame_source((dir / "*.las").string());
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("no file matches the pattern"), std::string::npos);
  s = open_frame_source("scan.ply", 5000);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().message(), "a point count is for the default scene only, not for scan.ply");
  // A file that does not exist is opened lazily: its first frame is the error.
  s = open_frame_source((dir / "missing.ply").string());
  ASSERT_TRUE(s.ok());
  StageTimer t;
  StatusOr<PointCloud> c = s.value()->load(0, t);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("missing.ply"), std::string::npos);
  fs::remove_all(dir);
}

TEST(FramePlacer, EveryFrameIsPlacedByFrameZeroWhicheverComesFirst) {
  const fs::path dir = scratch_dir("place");
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(write_cloud((dir / ("f" + std::to_string(k) + ".ply")).string(), frame_cloud(0.01f * k)).ok());
  const Display d = test::small_display(24, 14, 5, 5);
  auto source = open_frame_source(dir.string()).value();
  // Started at frame 2 (render --first-frame 2): placed as frame 0 places it.
  FramePlacer late(*source, d, FitMode::Auto);
  const PointCloud f2 = *late.frame(2).value()->cloud;
  FramePlacer early(*source, d, FitMode::Auto);
  early.frame(0).value();
  const PlacedFrame* again = early.frame(2).value();
  ASSERT_EQ(f2.size(), again->cloud->size());
  EXPECT_EQ(f2.x, again->cloud->x);
  EXPECT_EQ(late.placement().scale, early.placement().scale);
  EXPECT_TRUE(again->changed);
  // Frame 2 is not centred: the motion since frame 0 shows.
  StageTimer t;
  PointCloud own = source->load(2, t).value();
  const Placement p2 = compute_placement(own, d, FitMode::Auto);
  EXPECT_NE(p2.centre[0], late.placement().centre[0]);
  fs::remove_all(dir);
}

TEST(FramePlacer, AStillFileIsLoadedOnceAndTurnsWhenAsked) {
  const fs::path dir = scratch_dir("still");
  const std::string file = (dir / "one.ply").string();
  ASSERT_TRUE(write_cloud(file, frame_cloud(0.0f)).ok());
  const Display d = test::small_display(24, 14, 5, 5);
  auto source = open_frame_source(file).value();
  EXPECT_FALSE(source->animated());
  EXPECT_EQ(source->frame_count(), 0u);
  FramePlacer still(*source, d, FitMode::Auto);
  EXPECT_FALSE(still.animated());
  const PlacedFrame* f0 = still.frame(0).value();
  EXPECT_TRUE(f0->changed);
  EXPECT_GT(f0->stages.ms("load"), 0.0);
  const PointCloud first = *f0->cloud;
  const PlacedFrame* f1 = still.frame(1).value();
  EXPECT_FALSE(f1->changed);
  EXPECT_TRUE(f1->stages.stages().empty());  // nothing loaded, nothing placed
  EXPECT_EQ(f1->cloud->x, first.x);
  // Turning: frame f is the placed cloud turned by f x 3 degrees about the vertical axis.
  FramePlacer turning(*source, d, FitMode::Auto, 3.0);
  EXPECT_TRUE(turning.animated());
  const PlacedFrame* t2 = turning.frame(2).value();
  EXPECT_TRUE(t2->changed);
  const float c = float(std::cos(6.0 * M_PI / 180.0)), s = float(std::sin(6.0 * M_PI / 180.0));
  for (std::size_t i : {std::size_t(0), std::size_t(17), first.size() - 1}) {
    EXPECT_FLOAT_EQ(t2->cloud->x[i], c * first.x[i] + s * first.z[i]);
    EXPECT_FLOAT_EQ(t2->cloud->z[i], -s * first.x[i] + c * first.z[i]);
    EXPECT_EQ(t2->cloud->y[i], first.y[i]);
  }
  fs::remove_all(dir);
}

TEST(FramePlacer, DeferredRadiiAreEstimatedOnlyForASparseCloud) {
  // --radii auto: a cloud dense for the display keeps no radii (the level of detail makes
  // them from its cells); one so sparse that views would splat its points gets exact k-NN
  // radii, as without deferral.
  const fs::path dir = scratch_dir("radii");
  const Display d = paper_display();
  for (const int n : {600, 24}) {  // n x n points over the same square: dense, then sparse
    PointCloud c = test::plane(-0.1, 0.1, -0.1, 0.1, 0.0, n, n);
    c.radius.clear();
    const std::string file = (dir / ("p" + std::to_string(n) + ".ply")).string();
    ASSERT_TRUE(write_cloud(file, c).ok());
    auto source = open_frame_source(file).value();
    FramePlacer placer(*source, d, FitMode::Auto);
    placer.defer_radii(kLodTolerancePx);
    const PlacedFrame* f = placer.frame(0).value();
    EXPECT_GE(f->stages.ms("radii"), 0.0);
    EXPECT_EQ(f->stages.stages().front().first, "load");
    if (n == 600) {
      EXPECT_TRUE(f->cloud->radius.empty());
      EXPECT_TRUE(placer.radii_deferred());
    } else {
      ASSERT_EQ(f->cloud->radius.size(), f->cloud->size());
      EXPECT_FALSE(placer.radii_deferred());
      EXPECT_GT(f->cloud->radius[0], 0.0f);
    }
  }
  fs::remove_all(dir);
}

TEST(FramePlacer, FramesOfTheDefaultSceneDifferWhereItMoves) {
  const Display d = test::small_display(24, 14, 5, 5);
  auto source = open_frame_source("", 20000).value();
  EXPECT_EQ(source->describe(), "default scene, scaled to 20000 points");
  FramePlacer placer(*source, d, FitMode::Auto);
  const PointCloud f0 = *placer.frame(0).value()->cloud;
  const PointCloud f1 = *placer.frame(1).value()->cloud;
  ASSERT_EQ(f0.size(), f1.size());
  std::size_t moved = 0;
  for (std::size_t i = 0; i < f0.size(); ++i) moved += f0.x[i] != f1.x[i] || f0.z[i] != f1.z[i];
  // The sphere, torus and cubes move; the backdrop does not.
  EXPECT_GT(moved, f0.size() / 10);
  EXPECT_LT(moved, f0.size());
}

TEST(FramePlacer, EachFrameOfTheDefaultSceneIsItselfThoughMadeInTheLastOnesBuffers) {
  const Display d = test::small_display(24, 14, 5, 5);
  auto source = open_frame_source("", 20000).value();
  FramePlacer placer(*source, d, FitMode::Auto);
  for (std::size_t f : {0, 3, 1, 5, 5}) {
    SCOPED_TRACE(f);
    const PointCloud& got = *placer.frame(f).value()->cloud;  // placed in place, then handed back
    auto alone_source = open_frame_source("", 20000).value();
    FramePlacer alone(*alone_source, d, FitMode::Auto);
    const PointCloud& want = *alone.frame(f).value()->cloud;
    EXPECT_EQ(got.x, want.x);
    EXPECT_EQ(got.y, want.y);
    EXPECT_EQ(got.z, want.z);
    EXPECT_EQ(got.color, want.color);
    EXPECT_EQ(got.radius, want.radius);
  }
}

}  // namespace
}  // namespace px
