// Degenerate clouds: one point, all points identical, all on the zero-parallax plane,
// collinear, and an extent ratio of 1e8 between the smallest detail and the scene. Each goes
// the way `parallax render` takes a file: complete_attributes (radii from the k-NN spacing,
// colour from the shape when the file has none), fit_to_display (Auto), then every path.
#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "hard/hard_support.h"
#include "lod/lod.h"
#include "scene/scene.h"
#include "support/fixtures.h"

namespace px {
namespace {

const Rgba8 kWhite = pack_rgba(255, 255, 255), kBlack = pack_rgba(0, 0, 0), kRed = pack_rgba(250, 20, 20);
const Display kDisplay = test::small_display(16, 9, 5, 5);

PointCloud prepared(PointCloud c, const Display& d = kDisplay) {
  complete_attributes(c);
  fit_to_display(c, d, FitMode::Auto);
  return c;
}

// Every path gives the same views.
void expect_paths_agree(const hard::Paths& p, const std::string& what) {
  EXPECT_EQ(p.lod.views.color, p.all.views.color) << what << " (lod)";
  EXPECT_EQ(p.warped.views.color, p.all.views.color) << what << " (mdibr)";
}

TEST(Degenerate, OnePoint) {
  // One point, no extent: the fit centres it on the ZPP and keeps scale 1; its radius is 0
  // (no neighbour), a one-subsample splat. Expected: in every view of every path, pixel (8, 4)
  // (the ZPP centre u = 8, v = 4.5 falls in subsample (32, 18) at S = 4) is white / 16 and
  // every other pixel black.
  PointCloud c;
  c.push(3.7f, -1.2f, 8.0f);
  c.color = {kWhite};
  c.has_file_color = true;
  const PointCloud p = prepared(c);
  EXPECT_EQ(p.x[0], 0.0f);
  EXPECT_EQ(p.z[0], 0.0f);
  EXPECT_EQ(p.radius[0], 0.0f);
  const hard::Paths r = hard::render_paths(p, kDisplay, {.supersample = 4});
  hard::expect_sane(kDisplay, r, "one point");
  expect_paths_agree(r, "one point");
  const std::uint8_t v = (255 + 8) / 16;
  for (int k = 0; k < kDisplay.view_count(); ++k)
    for (int y = 0; y < 9; ++y)
      for (int x = 0; x < 16; ++x)
        ASSERT_EQ(hard::at(r.all.views, {k % 5, k / 5}, x, y), x == 8 && y == 4 ? pack_rgba(v, v, v) : kBlack);
}

TEST(Degenerate, AllPointsIdentical) {
  // 1000 points at one position, random colours: spacing 0 everywhere, so radius 0; they tie
  // in depth, and a tie goes to the smallest colour value. Expected: the same single lit
  // pixel as one point of that colour, in every path, whatever the point order.
  std::mt19937 rng(3);
  PointCloud c;
  for (int i = 0; i < 1000; ++i) {
    c.push(12.5f, 7.0f, -3.0f);
    c.color.push_back(pack_rgba(std::uint8_t(rng()), std::uint8_t(rng()), std::uint8_t(rng())));
  }
  c.has_file_color = true;
  const Rgba8 smallest = *std::min_element(c.color.begin(), c.color.end());
  const PointCloud p = prepared(c);
  const hard::Paths r = hard::render_paths(p, kDisplay, {.supersample = 1});
  hard::expect_sane(kDisplay, r, "identical");
  EXPECT_EQ(r.all.views.color, r.warped.views.color);
  for (int k = 0; k < kDisplay.view_count(); ++k)
    EXPECT_EQ(hard::at(r.all.views, {k % 5, k / 5}, 8, 4), smallest);
  PointCloud reversed = p;
  std::reverse(reversed.color.begin(), reversed.color.end());
  EXPECT_EQ(hard::render_paths(reversed, kDisplay, {.supersample = 1, .lod = false}).all.views.color, r.all.views.color);
  // The LOD merges them into one point of the mean colour (level 1) or keeps them (level 0):
  // one lit pixel either way.
  for (int k = 0; k < kDisplay.view_count(); ++k)
    EXPECT_NE(hard::at(r.lod.views, {k % 5, k / 5}, 8, 4), kBlack);
}

TEST(Degenerate, AllPointsOnTheZeroParallaxPlane) {
  // A flat random cloud (file z = 5 for all; no colour: shaded from PCA normals). The fit puts
  // it exactly on the ZPP (z - centre = 0 in double). Expected: every view identical in every
  // path, and MDIBR (zero shifts) equal to MVR.
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  PointCloud c;
  for (int i = 0; i < 20000; ++i) c.push(2.0f * u(rng), u(rng), 5.0f);
  const PointCloud p = prepared(c);
  for (float z : p.z) ASSERT_EQ(z, 0.0f);
  const hard::Paths r = hard::render_paths(p, kDisplay);
  hard::expect_sane(kDisplay, r, "zpp");
  EXPECT_EQ(hard::views_unlike_first(r.all.views), 0u);
  EXPECT_EQ(hard::views_unlike_first(r.lod.views), 0u);
  EXPECT_EQ(r.warped.views.color, r.all.views.color);
}

TEST(Degenerate, CollinearAlongX) {
  // 500 points on a line along x (no colour; the PCA normal of a line is any perpendicular,
  // shading stays finite). Expected: on the ZPP, so every view is the same; lit pixels only in
  // row 4 (the line's v = 4.5), and columns 1..14 (80% of 16 pixels, centred).
  PointCloud c;
  for (int i = 0; i < 500; ++i) c.push(0.01f * float(i), 2.0f, 3.0f);
  const PointCloud p = prepared(c);
  const hard::Paths r = hard::render_paths(p, kDisplay);
  hard::expect_sane(kDisplay, r, "line x");
  expect_paths_agree(r, "line x");
  EXPECT_EQ(hard::views_unlike_first(r.all.views), 0u);
  for (int y = 0; y < 9; ++y)
    for (int x = 0; x < 16; ++x) {
      const bool lit = hard::at(r.all.views, {0, 0}, x, y) != kBlack;
      EXPECT_EQ(lit, y == 4 && x >= 1 && x <= 14) << x << "," << y;
    }
}

TEST(Degenerate, CollinearDiagonalAndAlongTheViewAxis) {
  // A 3-D diagonal (with depth, so views differ), and a line along z, seen end-on. The fit
  // scales by the x or y extent; a cloud with neither (the z line) is scaled by its depth to
  // fill 80% of the ZPP's smaller side, so it stays in the display volume (at scale 1 a 10 m
  // line would reach through the near plane and be half culled).
  PointCloud diag, along_z;
  for (int i = 0; i < 500; ++i) {
    diag.push(0.01f * float(i), 0.01f * float(i), 0.01f * float(i));
    along_z.push(1.0f, 2.0f, 0.02f * float(i));
  }
  const hard::Paths a = hard::render_paths(prepared(diag), kDisplay);
  hard::expect_sane(kDisplay, a, "diagonal");
  EXPECT_GT(hard::views_unlike_first(a.all.views), 0u);
  const PointCloud z = prepared(along_z);
  const auto [lo, hi] = std::minmax_element(z.z.begin(), z.z.end());
  EXPECT_NEAR(*hi - *lo, 0.8 * kDisplay.zpp_height_m(), 1e-6);
  const hard::Paths b = hard::render_paths(z, kDisplay);
  hard::expect_sane(kDisplay, b, "along z");
  EXPECT_EQ(b.culled, 0u);
  // The centre camera (view 2, 2, slope 0) looks along the line: one lit pixel, the centre.
  for (int y = 0; y < 9; ++y)
    for (int x = 0; x < 16; ++x)
      EXPECT_EQ(hard::at(b.all.views, {2, 2}, x, y) != kBlack, x == 8 && y == 4) << x << "," << y;
  EXPECT_GT(hard::views_unlike_first(b.all.views), 0u);
}

// A scene 1e4 m across (a sparse backdrop) with a 1 cm detail sampled every 1e-4 m, 100 m in
// front of it: an extent ratio of 1e8. detail_first: the detail's first point is the cloud's
// origin (as a reader makes it when the file starts there).
PointCloud extreme_scene(bool detail_first) {
  PointCloud detail, backdrop;
  for (int j = 0; j < 100; ++j)
    for (int i = 0; i < 100; ++i) detail.push(1e-4f * float(i), 1e-4f * float(j), 100.0f);
  detail.color.assign(detail.size(), kRed);
  for (int j = 0; j < 80; ++j)
    for (int i = 0; i < 80; ++i) {
      backdrop.push(-5000.0f + 125.0f * float(i) + 62.5f, -5000.0f + 125.0f * float(j) + 62.5f, 0.0f);
      backdrop.color.push_back((i + j) % 2 ? pack_rgba(100, 100, 100) : pack_rgba(160, 160, 160));  // grey: r = g
    }
  const PointCloud& first = detail_first ? detail : backdrop;
  const PointCloud& second = detail_first ? backdrop : detail;
  // Store as a reader would: offsets from the first point, in double then float.
  PointCloud c;
  c.origin = {first.x[0], first.y[0], first.z[0]};
  for (const PointCloud* part : {&first, &second})
    for (std::size_t i = 0; i < part->size(); ++i)
      c.push(float(double(part->x[i]) - c.origin[0]), float(double(part->y[i]) - c.origin[1]),
             float(double(part->z[i]) - c.origin[2]));
  c.color = first.color;
  c.color.insert(c.color.end(), second.color.begin(), second.color.end());
  c.has_file_color = true;
  return c;
}

TEST(Degenerate, ExtentRatioOfOneHundredMillion) {
  // Expected: the detail is representable in the cloud (offsets within 1 cm of the origin
  // carry float steps of 1e-9 m: its 100 x positions stay distinct, 1e-4 m apart), and still
  // after placement (scale 4.5e-6: 4.5e-10 m apart near the ZPP's centre, float steps there
  // under 4e-15 m). The LOD builds: 2 x the median radius (the detail's spacing) asks for depth
  // log2(1e4 / 2.4e-4) = 26, clamped to kMaxDepth = 21 (cells of 4.8 mm), so the voxel levels
  // merge the detail into a few cells while level 0 keeps every point. On the display the
  // detail is 4.5e-8 m across, far under a subsample (1.6 mm): it draws one subsample of red
  // in every view. Nothing is NaN or infinite; the LOD's image is the full one's to within the
  // detail's pixel.
  const PointCloud file = extreme_scene(true);
  std::set<float> xs;
  for (std::size_t i = 0; i < 10000; ++i) xs.insert(file.x[i]);
  EXPECT_EQ(xs.size(), 100u);
  const PointCloud p = prepared(file);
  std::set<float> placed_x;
  for (std::size_t i = 0; i < 10000; ++i) placed_x.insert(p.x[i]);
  EXPECT_EQ(placed_x.size(), 100u);
  for (float r : p.radius) ASSERT_TRUE(std::isfinite(r) && r >= 0.0f);

  LodBuildOptions sort;
  sort.method = LodMethod::Sort;
  const Lod lod = build_lod(p, sort);
  EXPECT_EQ(lod.depth, kMaxDepth);
  EXPECT_EQ(lod.levels.front().size(), p.size());
  for (const LodLevel& l : lod.levels)
    for (std::size_t i = 0; i < l.size(); ++i)
      ASSERT_TRUE(std::isfinite(l.points.x[i]) && std::isfinite(l.points.z[i]) && std::isfinite(l.points.radius[i]));

  const hard::Paths r = hard::render_paths(p, kDisplay, {.supersample = 4});
  hard::expect_sane(kDisplay, r, "1e8");
  EXPECT_GT(hard::min_view_ssim(r.lod.views, r.all.views), 0.9);
  for (int k = 0; k < kDisplay.view_count(); ++k) {
    const ViewId v{k % 5, k / 5};
    const Projection pr = project(kDisplay, v, p.x[0], p.y[0], p.z[0]);
    const Rgba8 px = hard::at(r.all.views, v, int(pr.u), int(pr.v));
    EXPECT_GT(int(red(px)) - int(green(px)), 8) << "the detail tints its grey pixel, view " << v.a << "," << v.b;
  }
}

TEST(Degenerate, ADetailFarFromTheOriginKeepsOnlyTheFloatStepThere) {
  // Documented limit: offsets are floats, 24 bits. With the backdrop's corner as the origin,
  // the detail lies 7 km from it, where a float's step is 4.9e-4 m: its 100 x positions 1e-4 m
  // apart collapse onto about 1 cm / 4.9e-4 m = 21 values. (A ratio of 1e8 needs 27 bits: a
  // detail is exact only within ~100 m of the origin.) Rendering is unaffected at any
  // display's resolution: still finite and sane.
  const PointCloud file = extreme_scene(false);
  std::set<float> xs;
  for (std::size_t i = 6400; i < file.size(); ++i) xs.insert(file.x[i]);
  EXPECT_LE(xs.size(), 22u);
  EXPECT_GE(xs.size(), 20u);
  const hard::Paths r = hard::render_paths(prepared(file), kDisplay);
  hard::expect_sane(kDisplay, r, "far detail");
}

}  // namespace
}  // namespace px
