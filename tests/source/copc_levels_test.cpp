// lod_from_copc (source/copc_levels.h): a COPC file's level of detail made from the nodes read
// through FramePlacer (PlacerSettings::copc_levels), on the COPC files of ../shared/data/laz:
// each level the union of the nodes down to its depth, grouped by chunk; radii by the rule;
// and the picture against our level of detail built over the same points.
#include "source/copc_levels.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "io/cloud_io.h"
#include "io/copc_writer.h"
#include "render/frame_renderer.h"
#include "source/frame_source.h"
#include "support/fixtures.h"

namespace px {
namespace {

const std::string kData = PX_LAZ_DATA_DIR;
const std::string kSparse = kData + "/PDAL/test/data/copc/1.2-with-color.copc.laz";  // 1,065 points in 65 nodes over 4.6 km
const std::string kEllipsoid = kData + "/copc.js/src/test/data/ellipsoid.copc.laz";  // 100,000 points: a root of 66,272, four children

// The survey of ../shared/data/laz (697,721 points, format 8) as our COPC writer writes it, as
// `parallax convert` does (66 nodes to level 3): dense on the paper display, where its deepest
// level is finer than the display shows.
std::string survey_file() {
  StatusOr<LoadedCloud> in = read_cloud(kData + "/PDAL/test/data/laz/las_with_several_extra_byte_bloc.laz");
  EXPECT_TRUE(in.ok());
  if (!in.ok()) return {};
  const std::string path = test::scratch_dir("copc_levels") + "/survey.copc.laz";
  const Status s = write_copc(path, in.value().cloud);
  EXPECT_TRUE(s.ok()) << s.message();
  return path;
}

using Point = std::tuple<float, float, float, std::uint32_t>;
Point point_of(const PointCloud& c, std::size_t i) {
  return {c.x[i], c.y[i], c.z[i], std::uint32_t(c.color[i])};
}

struct Placed {
  std::unique_ptr<FrameSource> source;
  std::unique_ptr<FramePlacer> placer;
  PlacedFrame* frame = nullptr;
};

// The file read for what display d shows at the default tolerance and placed; radii deferred
// (--radii auto) or k-NN for every point (--radii knn); its levels from the nodes or none.
Placed place(const std::string& path, const Display& d, bool defer_radii, bool copc_levels) {
  Placed p;
  StatusOr<std::unique_ptr<FrameSource>> s = open_frame_source(path);
  EXPECT_TRUE(s.ok());
  p.source = std::move(s).value();
  PlacerSettings ps;
  ps.show_tolerance_px = kLodTolerancePx;
  if (defer_radii) ps.defer_radii_px = kLodTolerancePx;
  ps.copc_levels = copc_levels ? CopcLevelsUse::File : CopcLevelsUse::Build;
  p.placer = std::make_unique<FramePlacer>(*p.source, d, ps);
  StatusOr<PlacedFrame*> f = p.placer->frame(0);
  EXPECT_TRUE(f.ok()) << f.status().message();
  p.frame = f.ok() ? f.value() : nullptr;
  return p;
}

// The placed cube's chunk (its cell at kChunkDepth) of a display point, as a Morton code.
std::uint32_t chunk_code(const CopcNodesRead& read, const Placement& pl, float x, float y, float z) {
  const double h = read.info.halfsize;
  const auto [tlo, thi] = turned_bounds({read.info.center[0] - h, read.info.center[1] - h, read.info.center[2] - h},
                                        {read.info.center[0] + h, read.info.center[1] + h, read.info.center[2] + h}, read.up);
  const double edge = 2 * h * pl.scale, v[3] = {x, y, z};
  std::uint32_t code = 0;
  for (int a = 0; a < 3; ++a) {
    const double lo = (tlo[std::size_t(a)] - pl.centre[std::size_t(a)]) * pl.scale;
    const auto k = std::uint32_t(std::clamp(std::floor((v[a] - lo) / edge * 16), 0.0, 15.0));
    for (int b = 0; b < 4; ++b) code |= ((k >> b) & 1u) << (3 * b + 2 - a);
  }
  return code;
}

TEST(CopcLevels, AutoMakesThemWhereThePointsComeWithRadii) {
  // Auto (--copc-levels auto): from the nodes where the points read get k-NN radii, built
  // where the level of detail makes the radii of a dense sample.
  for (const auto& [path, levels] : {std::pair{kEllipsoid, true}, std::pair{kSparse, true}, std::pair{survey_file(), false}}) {
    SCOPED_TRACE(path);
    StatusOr<std::unique_ptr<FrameSource>> s = open_frame_source(path);
    ASSERT_TRUE(s.ok());
    PlacerSettings ps;
    ps.show_tolerance_px = ps.defer_radii_px = kLodTolerancePx;
    ps.copc_levels = CopcLevelsUse::Auto;
    FramePlacer placer(*s.value(), paper_display(), ps);
    StatusOr<PlacedFrame*> f = placer.frame(0);
    ASSERT_TRUE(f.ok());
    EXPECT_EQ(f.value()->lod != nullptr, levels);
    EXPECT_EQ(f.value()->cloud->radius.empty(), !levels);
  }
}

// radii: whether the points come with their radii (k-NN), else the nodes' spacing gives them.
void expect_levels_are_the_nodes(const std::string& path, const Display& d, bool defer_radii, std::size_t nodes, int depth,
                                 bool radii) {
  SCOPED_TRACE(defer_radii);
  SCOPED_TRACE(path);
  const Placed p = place(path, d, defer_radii, true);
  ASSERT_TRUE(p.frame && p.frame->lod);
  const Lod& lod = *p.frame->lod;
  const PointCloud& placed = *p.frame->cloud;
  const CopcNodesRead& read = *p.source->copc_nodes();
  if (nodes > 0) {
    EXPECT_EQ(read.nodes.size(), nodes);
  }
  EXPECT_EQ(lod.method, LodMethod::Copc);
  EXPECT_EQ(lod.depth, depth);
  ASSERT_EQ(lod.levels.size(), std::size_t(depth) + 1);
  const bool has_radius = placed.radius.size() == placed.size();
  EXPECT_EQ(has_radius, radii);
  // Each point's node level, in the cloud's order.
  std::vector<int> level_of;
  for (const CopcNode& n : read.nodes) level_of.insert(level_of.end(), n.points, n.key.level);
  ASSERT_EQ(level_of.size(), placed.size());
  // The radius rule's bounds: a node's spacing is COPC's at its depth, or the occupancy of the
  // points in its cube down to its depth, at least kSpacingCellPoints and at most all read.
  const double e0 = 2 * read.info.halfsize, scale = p.placer->placement().scale;
  const double s_min = std::min(std::ldexp(read.info.spacing, -depth), kOccupancySpacing * std::ldexp(e0, -depth) / std::sqrt(double(placed.size())));
  const double s_max = std::max(read.info.spacing, kOccupancySpacing * e0 / std::sqrt(double(kSpacingCellPoints)));
  const float r_min = float(kLodRadiusPerCell * s_min * scale) * 0.999f, r_max = float(kLodRadiusPerCell * s_max * scale) * 1.001f;
  for (std::size_t j = 0; j < lod.levels.size(); ++j) {
    SCOPED_TRACE(j);
    const int L = depth - int(j);
    const LodLevel& lv = lod.levels[j];
    // Complete: exactly the points of the nodes at depth <= L.
    std::vector<Point> want, got;
    for (std::size_t i = 0; i < placed.size(); ++i)
      if (level_of[i] <= L) want.push_back(point_of(placed, i));
    for (std::size_t i = 0; i < lv.size(); ++i) got.push_back(point_of(lv.points, i));
    std::sort(want.begin(), want.end());
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, want);
    if (j == 0) {
      EXPECT_EQ(lv.size(), placed.size());
    }
    EXPECT_GT(lv.cell, 0.0f);
    if (j > 0) {
      EXPECT_GE(lv.cell, lod.levels[j - 1].cell);
    }
    // Each chunk's range: its points in its cell, inside its bounds; chunks in Morton order.
    ASSERT_EQ(lv.chunk_begin.size(), lod.chunk_count() + 1);
    ASSERT_EQ(lv.chunk_max_radius.size(), lod.chunk_count());
    EXPECT_EQ(lv.chunk_begin.front(), 0u);
    EXPECT_EQ(lv.chunk_begin.back(), lv.size());
    std::uint32_t last_code = 0;
    for (std::size_t c = 0; c < lod.chunk_count(); ++c) {
      const std::uint32_t b = lv.chunk_begin[c], e = lv.chunk_begin[c + 1];
      ASSERT_LE(b, e);
      if (j == 0) {
        ASSERT_LT(b, e);  // every chunk holds points at the finest level
      }
      const Bounds& bb = lod.chunk_bounds[c];
      float r_chunk = 0;
      for (std::uint32_t i = b; i < e; ++i) {
        const float v[3] = {lv.points.x[i], lv.points.y[i], lv.points.z[i]};
        for (int k = 0; k < 3; ++k) {
          EXPECT_GE(v[k], bb.min[std::size_t(k)]);
          EXPECT_LE(v[k], bb.max[std::size_t(k)]);
        }
        const std::uint32_t code = chunk_code(read, p.placer->placement(), v[0], v[1], v[2]);
        if (i == b && c > 0) {
          EXPECT_GT(code, last_code);
        } else if (i > b) {
          EXPECT_EQ(code, last_code) << "a chunk's points in one cell";
        }
        last_code = code;
        const float r = lv.points.radius[i];
        r_chunk = std::max(r_chunk, r);
        if (!has_radius) {
          EXPECT_GE(r, r_min);
          EXPECT_LE(r, r_max);
        }
      }
      EXPECT_EQ(lv.chunk_max_radius[c], r_chunk);
      if (j == 0) {  // tight
        const std::vector<float>* axes[3] = {&lv.points.x, &lv.points.y, &lv.points.z};
        for (int k = 0; k < 3; ++k) {
          const auto [lo, hi] = std::minmax_element(axes[k]->begin() + b, axes[k]->begin() + e);
          EXPECT_EQ(bb.min[std::size_t(k)], *lo);
          EXPECT_EQ(bb.max[std::size_t(k)], *hi);
        }
      }
    }
    // Radii given with the points: theirs on the finest level, at least theirs above it.
    if (has_radius) {
      std::vector<std::pair<Point, float>> in, out;
      for (std::size_t i = 0; i < placed.size(); ++i)
        if (level_of[i] <= L) in.emplace_back(point_of(placed, i), placed.radius[i]);
      for (std::size_t i = 0; i < lv.size(); ++i) out.emplace_back(point_of(lv.points, i), lv.points.radius[i]);
      std::sort(in.begin(), in.end());
      std::sort(out.begin(), out.end());
      ASSERT_EQ(in.size(), out.size());
      for (std::size_t i = 0; i < in.size(); ++i) {
        if (j == 0) {
          ASSERT_EQ(out[i].second, in[i].second);
        } else {
          ASSERT_GE(out[i].second, in[i].second);
        }
      }
    }
    for (float r : lv.points.radius) ASSERT_GT(r, 0.0f);
  }
}

TEST(CopcLevels, EachLevelIsTheUnionOfTheNodesDownToItsDepthGroupedByChunk) {
  // --radii auto on a dense file: radii from the nodes' spacing.
  expect_levels_are_the_nodes(survey_file(), paper_display(), true, 26, 2, false);
  // Sparse for the paper display: k-NN radii (the placer's, as --radii knn gives them every point) kept.
  expect_levels_are_the_nodes(kEllipsoid, paper_display(), true, 5, 1, true);
  expect_levels_are_the_nodes(kEllipsoid, paper_display(), false, 5, 1, true);
  expect_levels_are_the_nodes(kSparse, paper_display(), true, 65, 3, true);
}

TEST(CopcLevels, PointsThatDoNotAddUpToTheNodesAreAnError) {
  const Placed p = place(kEllipsoid, paper_display(), true, false);
  ASSERT_TRUE(p.frame);
  EXPECT_EQ(p.frame->lod, nullptr);  // (--copc-levels build: none made)
  CopcNodesRead read = *p.source->copc_nodes();
  read.nodes.back().points -= 1;
  const StatusOr<Lod> lod = lod_from_copc(*p.frame->cloud, read, p.placer->placement());
  ASSERT_FALSE(lod.ok());
  EXPECT_EQ(lod.status().message(), "COPC levels: the nodes read hold 99999 points, the cloud 100000");
}

// SSIM of the EIA through the file's levels against the EIA through our level of detail built
// over the same points (the renderer's build).
double ssim_against_built(const std::string& path, bool defer_radii, const Display& d = test::small_display(96, 54, 5, 5),
                          Method method = Method::Mvr) {
  const Placed built = place(path, d, defer_radii, false), file = place(path, d, defer_radii, true);
  EXPECT_TRUE(built.frame && file.frame && file.frame->lod);
  if (!built.frame || !file.frame || !file.frame->lod) return 0;
  RenderSettings s;
  s.method = method;
  FrameRenderer a(d, s), b(d, s);
  a.render(*built.frame->cloud);
  EXPECT_EQ(a.report().lod->method, built.frame->cloud->radius.empty() ? LodMethod::Sort : LodMethod::Octree);
  b.render(*file.frame->lod, file.frame->cloud->size());
  EXPECT_EQ(b.report().lod->method, LodMethod::Copc);
  const std::vector<float> ya = luma(a.eia().data), yb = luma(b.eia().data);
  const double v = ssim(ya, yb, a.eia().width, a.eia().height);
  double lit = 0;
  for (float y : ya) lit += y > 0 ? 1 : 0;
  std::printf("%s (radii %s): SSIM %.6f, %.0f of %zu pixels lit, psnr %.2f\n", path.c_str(), defer_radii ? "auto" : "knn", v, lit, ya.size(), psnr(ya, yb));
  return v;
}

TEST(CopcLevels, ARenderThroughTheFilesLevelsIsTheBuiltLevelsPicture) {
  // Points with k-NN radii: the views splat the finest level, the points read, either way
  // (measured: the same EIA, SSIM 1.000000, PSNR 100 dB).
  EXPECT_GT(ssim_against_built(kEllipsoid, true), 0.9999);
  EXPECT_GT(ssim_against_built(kEllipsoid, false), 0.9999);
  EXPECT_GT(ssim_against_built(kSparse, true), 0.9999);
  EXPECT_GT(ssim_against_built(kEllipsoid, false, paper_display(), Method::Prr), 0.9999);
  // Dense on the paper display: radii from the nodes' spacing (prr: 6,400 views; measured 0.9932,
  // the build's cells averaging what the finest level splats point by point).
  EXPECT_GT(ssim_against_built(survey_file(), true, paper_display(), Method::Prr), 0.99);
}

}  // namespace
}  // namespace px
