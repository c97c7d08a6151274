// The colour and up-axis policy (scene/color.h).
#include "scene/color.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <gtest/gtest.h>

#include "scene/scene.h"
#include "support/fixtures.h"

namespace px {
namespace {

// A terrain patch in LAS axes: x east, y north, z elevation rising with x only (a ramp), so an
// elevation colour along z depends on x and not on y.
PointCloud terrain(int n = 30) {
  PointCloud c;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) c.push(float(i) / float(n), float(j) / float(n), 0.3f * float(i) / float(n));
  c.up = Axis::Z;
  return c;
}

TEST(ColorPolicy, ConstantChannelsCountAsNone) {
  PointCloud c = terrain(4);
  EXPECT_EQ(color_channel(c), Channel::None);
  EXPECT_EQ(intensity_channel(c), Channel::None);
  EXPECT_EQ(describe_color_channel(c), "none");
  c.color.assign(c.size(), pack_rgba(0, 0, 0));
  c.intensity.assign(c.size(), 0.0f);
  EXPECT_EQ(color_channel(c), Channel::Constant);
  EXPECT_EQ(intensity_channel(c), Channel::Constant);
  EXPECT_EQ(describe_color_channel(c), "constant (0,0,0): ignored");
  EXPECT_EQ(describe_intensity_channel(c), "constant 0: ignored");
  // Alpha is not colour.
  c.color[3] = pack_rgba(0, 0, 0, 7);
  EXPECT_EQ(color_channel(c), Channel::Constant);
  c.color[3] = pack_rgba(0, 0, 1);
  c.intensity[2] = 12.0f;
  EXPECT_EQ(color_channel(c), Channel::Varies);
  EXPECT_EQ(intensity_channel(c), Channel::Varies);
  EXPECT_EQ(describe_intensity_channel(c), "varies (0..12)");
  // One point has nothing to be constant over.
  PointCloud one;
  one.push(0, 0, 0);
  one.color = {pack_rgba(9, 9, 9)};
  EXPECT_EQ(color_channel(one), Channel::Varies);
}

TEST(ColorPolicy, AutoChoosesRgbThenIntensityThenElevation) {
  PointCloud c = terrain(4);
  auto autos = [&] { return choose_color(c, ColorMode::Auto).value(); };
  EXPECT_EQ(autos(), ColorMode::Elevation);  // nothing
  c.intensity.assign(c.size(), 0.0f);
  EXPECT_EQ(autos(), ColorMode::Elevation);  // LAS format 0 with zero intensity
  c.intensity[5] = 300.0f;
  EXPECT_EQ(autos(), ColorMode::Intensity);
  c.color.assign(c.size(), pack_rgba(0, 0, 0));
  EXPECT_EQ(autos(), ColorMode::Intensity);  // all-black RGB falls through
  c.color[1] = pack_rgba(200, 10, 10);
  EXPECT_EQ(autos(), ColorMode::Rgb);
  // Named modes are kept; rgb and intensity need their channel.
  EXPECT_EQ(choose_color(c, ColorMode::Normal).value(), ColorMode::Normal);
  EXPECT_EQ(choose_color(c, ColorMode::Elevation).value(), ColorMode::Elevation);
  c.color.assign(c.size(), pack_rgba(0, 0, 0));
  StatusOr<ColorMode> rgb = choose_color(c, ColorMode::Rgb);
  ASSERT_FALSE(rgb.ok());
  EXPECT_EQ(rgb.status().message(),
            "colour mode rgb needs colour, and the cloud's colour is constant (0,0,0): ignored (auto would colour it by intensity)");
  c.intensity.clear();
  StatusOr<ColorMode> in = choose_color(c, ColorMode::Intensity);
  ASSERT_FALSE(in.ok());
  EXPECT_NE(in.status().message().find("intensity is none"), std::string::npos) << in.status().message();
  // complete_attributes keeps real colour under auto and rgb, replaces it under elevation.
  PointCloud d = terrain(6);
  d.color.resize(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) d.color[i] = pack_rgba(std::uint8_t(i), 1, 2);
  const std::vector<Rgba8> own = d.color;
  EXPECT_EQ(complete_attributes(d, ColorMode::Auto).value(), ColorMode::Rgb);
  EXPECT_EQ(d.color, own);
  EXPECT_EQ(d.radius.size(), d.size());
  EXPECT_EQ(complete_attributes(d, ColorMode::Elevation).value(), ColorMode::Elevation);
  EXPECT_NE(d.color, own);
}

// The image of each basis vector under orient_up: rows are where x, y, z go.
std::array<std::array<float, 3>, 3> basis_images(Axis up) {
  PointCloud c;
  c.push(1, 0, 0);
  c.push(0, 1, 0);
  c.push(0, 0, 1);
  orient_up(c, up);
  std::array<std::array<float, 3>, 3> m{};
  for (std::size_t i = 0; i < 3; ++i) m[i] = {c.x[i], c.y[i], c.z[i]};
  return m;
}

// A terrain with LiDAR's columns: class 2 (ground) on the left half, 5 (high vegetation) and
// 7 (noise) on the right; returns single on the left, first/intermediate/last on the right.
PointCloud classified_terrain() {
  PointCloud c = terrain(10);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const bool left = c.x[i] < 0.5f;
    c.classification.push_back(left ? 2 : i % 2 ? 5 : 7);
    c.return_number.push_back(left ? 1 : std::uint8_t(i % 3 + 1));
    c.return_count.push_back(left ? 1 : 3);
    c.gps_time.push_back(double(i));
    c.intensity.push_back(float(i));
  }
  return c;
}

TEST(ColorPolicy, ClassesInPotreesColours) {
  EXPECT_EQ(class_color(2), pack_rgba(161, 82, 46));   // ground: Potree's (0.63, 0.32, 0.18)
  EXPECT_EQ(class_color(3), pack_rgba(0, 255, 0));     // low vegetation
  EXPECT_EQ(class_color(5), pack_rgba(0, 153, 0));     // high vegetation (0.6)
  EXPECT_EQ(class_color(6), pack_rgba(255, 168, 0));   // building (1, 0.66, 0)
  EXPECT_EQ(class_color(9), pack_rgba(0, 0, 255));     // water
  EXPECT_EQ(class_color(1), pack_rgba(128, 128, 128)); // unclassified
  EXPECT_EQ(class_color(8), pack_rgba(77, 153, 153));  // reserved: Potree's default (0.3, 0.6, 0.6)
  EXPECT_EQ(class_color(200), pack_rgba(77, 153, 153));
  PointCloud c = classified_terrain();
  const StatusOr<ColorMode> m = complete_attributes(c, ColorMode::Classification);
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_EQ(m.value(), ColorMode::Classification);
  EXPECT_TRUE(c.categorical_color);
  for (std::size_t i = 0; i < c.size(); ++i) EXPECT_EQ(c.color[i], class_color(c.classification[i])) << i;
  // Another mode leaves the palette behind.
  ASSERT_TRUE(complete_attributes(c, ColorMode::Intensity).ok());
  EXPECT_FALSE(c.categorical_color);
  // Auto does not pick classes (rgb, then intensity, then elevation, as before).
  EXPECT_EQ(choose_color(classified_terrain(), ColorMode::Auto).value(), ColorMode::Intensity);
  PointCloud plain = terrain(4);
  EXPECT_EQ(choose_color(plain, ColorMode::Classification).status().message(),
            "colour mode classification needs LAS classes, and the cloud has none (auto would colour it by elevation)");
  EXPECT_EQ(choose_color(plain, ColorMode::Return).status().message(),
            "colour mode return needs LAS return numbers, and the cloud has none (auto would colour it by elevation)");
}

TEST(ColorPolicy, ReturnsInFourColours) {
  EXPECT_EQ(return_kind(1, 1), ReturnKind::Single);
  EXPECT_EQ(return_kind(1, 3), ReturnKind::First);
  EXPECT_EQ(return_kind(2, 3), ReturnKind::Intermediate);
  EXPECT_EQ(return_kind(3, 3), ReturnKind::Last);
  EXPECT_EQ(return_kind(0, 0), ReturnKind::Unset);
  EXPECT_EQ(return_kind(4, 3), ReturnKind::Unset);
  const Rgba8 kinds[4] = {return_color(ReturnKind::Single), return_color(ReturnKind::First),
                          return_color(ReturnKind::Intermediate), return_color(ReturnKind::Last)};
  for (int a = 0; a < 4; ++a)
    for (int b = a + 1; b < 4; ++b) EXPECT_NE(kinds[a], kinds[b]);
  PointCloud c = classified_terrain();
  ASSERT_TRUE(complete_attributes(c, ColorMode::Return).ok());
  EXPECT_TRUE(c.categorical_color);
  for (std::size_t i = 0; i < c.size(); ++i)
    EXPECT_EQ(c.color[i], return_color(return_kind(c.return_number[i], c.return_count[i]))) << i;
}

TEST(ColorPolicy, ClassesKeptAndDroppedInEveryColumn) {
  PointCloud c = classified_terrain();
  const std::size_t n = c.size();
  ColorPolicy p;
  p.mode = ColorMode::Classification;
  p.drop_classes = {7, 18};
  PointCloud dropped = c;
  ASSERT_TRUE(apply_color_policy(dropped, p).ok());
  std::size_t noise = 0;
  for (const std::uint8_t k : c.classification) noise += k == 7;
  ASSERT_GT(noise, 0u);
  EXPECT_EQ(dropped.size(), n - noise);
  for (auto* v : {&dropped.classification, &dropped.return_number, &dropped.return_count})
    EXPECT_EQ(v->size(), dropped.size());
  EXPECT_EQ(dropped.gps_time.size(), dropped.size());
  EXPECT_EQ(dropped.intensity.size(), dropped.size());
  EXPECT_EQ(std::count(dropped.classification.begin(), dropped.classification.end(), 7), 0);
  // The points kept are the ones they were: gps_time numbered them.
  for (std::size_t i = 0; i < dropped.size(); ++i) EXPECT_NE(c.classification[std::size_t(dropped.gps_time[i])], 7) << i;
  p.drop_classes.clear();
  p.classes = {2, 6};
  PointCloud kept = c;
  ASSERT_TRUE(apply_color_policy(kept, p).ok());
  EXPECT_EQ(std::count(kept.classification.begin(), kept.classification.end(), 2), std::ptrdiff_t(kept.size()));
  EXPECT_EQ(kept.size(), n / 2);
  for (const Rgba8 col : kept.color) EXPECT_EQ(col, class_color(2));
  p.classes = {6};
  PointCloud none = c;
  EXPECT_EQ(apply_color_policy(none, p).status().message(), "no point is left of the classes kept (the cloud's classes: 2, 5, 7)");
  PointCloud plain = terrain(4);
  EXPECT_EQ(apply_color_policy(plain, p).status().message(),
            "classes are kept or dropped by the LAS classification, and the cloud has none");
}

TEST(ColorPolicy, UpRotationIsRightHandedAndPutsUpOnY) {
  for (Axis up : {Axis::X, Axis::Y, Axis::Z}) {
    SCOPED_TRACE(axis_name(up));
    const auto m = basis_images(up);
    // The up axis lands on +y.
    const auto& u = m[std::size_t(up)];
    EXPECT_EQ(u, (std::array<float, 3>{0, 1, 0}));
    // A rotation: image(x) x image(y) = image(z) (right-handed, determinant +1).
    const auto& a = m[0];
    const auto& b = m[1];
    const std::array<float, 3> cross = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    EXPECT_EQ(cross, m[2]);
  }
  // Z up keeps east on x and sends north away from the viewer (-z).
  EXPECT_EQ(basis_images(Axis::Z)[0], (std::array<float, 3>{1, 0, 0}));
  EXPECT_EQ(basis_images(Axis::Z)[1], (std::array<float, 3>{0, 0, -1}));
  // The origin turns with the offsets: world coordinates are rotated exactly.
  PointCloud g;
  g.origin = {500000.0, 4000000.0, 120.0};
  g.push(1.5f, -2.0f, 3.0f);
  orient_up(g, Axis::Z);
  EXPECT_EQ(g.origin, (std::array<double, 3>{500000.0, 120.0, -4000000.0}));
  EXPECT_EQ(g.origin[1] + g.y[0], 123.0);
  EXPECT_EQ(g.origin[2] + g.z[0], -3999998.0);
}

TEST(ColorPolicy, YUpLeavesTheDefaultSceneAsItWas) {
  PointCloud before = default_scene(0.0, 20000);
  complete_attributes(before);  // what the frame source did before the policy
  PointCloud after = default_scene(0.0, 20000);
  const StatusOr<ColorUse> use = apply_color_policy(after, {});
  ASSERT_TRUE(use.ok()) << use.status().message();
  EXPECT_EQ(use.value().mode, ColorMode::Rgb);
  EXPECT_EQ(use.value().up, Axis::Y);
  test::expect_same_cloud(after, before);
}

TEST(ColorPolicy, ElevationRunsAlongTheChosenUpAxis) {
  const int n = 30;
  auto at = [&](int i, int j) { return std::size_t(i * n + j); };
  // The format's up (z): the colour follows the elevation, the same along each northing row.
  PointCloud c = terrain(n);
  const StatusOr<ColorUse> use = apply_color_policy(c, {});
  ASSERT_TRUE(use.ok()) << use.status().message();
  EXPECT_EQ(use.value().up, Axis::Z);
  EXPECT_EQ(use.value().mode, ColorMode::Elevation);
  // (A plane: its normals, facing up, agree to a rounding of the estimate.)
  auto close = [](Rgba8 a, Rgba8 b) {
    return std::abs(red(a) - red(b)) <= 1 && std::abs(green(a) - green(b)) <= 1 && std::abs(blue(a) - blue(b)) <= 1;
  };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) EXPECT_TRUE(close(c.color[at(i, j)], c.color[at(i, n / 2)])) << i << "," << j;
  // Lit from above: the ramp facing up is not in the 0.2 shadow floor (yellow's green 231).
  EXPECT_GT(green(c.color[at(n - 1, 15)]), 0.5 * 231);
  // Low end of the ramp (purple: blue over green), high end (yellow: green over blue).
  EXPECT_GT(blue(c.color[at(0, 15)]), green(c.color[at(0, 15)]));
  EXPECT_GT(green(c.color[at(n - 1, 15)]), blue(c.color[at(n - 1, 15)]));
  // The display's vertical is now the elevation; the terrain lies in x and depth.
  const Bounds b = bounds(c);
  EXPECT_NEAR(b.extent()[1], 0.3f * float(n - 1) / float(n), 1e-6);
  // --up y on the same file: the ramp follows the northing instead (colour changes along j).
  PointCloud y = terrain(n);
  ASSERT_TRUE(apply_color_policy(y, {ColorMode::Auto, Axis::Y}).ok());
  EXPECT_NE(y.color[at(15, 0)], y.color[at(15, n - 1)]);
  EXPECT_GT(green(y.color[at(15, n - 1)]), blue(y.color[at(15, n - 1)]));
}

TEST(ColorPolicy, IntensityIsGreyOverTheRobustRange) {
  PointCloud c;
  for (int i = 0; i < 100; ++i) {
    c.push(float(i % 10), float(i / 10), 0.0f);
    c.intensity.push_back(float(i));
  }
  c.push(20, 20, 0);
  c.intensity.push_back(10000.0f);  // one outlier must not darken the rest
  ASSERT_EQ(complete_attributes(c, ColorMode::Auto).value(), ColorMode::Intensity);
  // 1st percentile 1, 99th 99: 50 is mid grey, 0 black, the outlier white.
  EXPECT_EQ(c.color[50], pack_rgba(128, 128, 128));
  EXPECT_EQ(c.color[0], pack_rgba(0, 0, 0));
  EXPECT_EQ(c.color[99], pack_rgba(255, 255, 255));
  EXPECT_EQ(c.color[100], pack_rgba(255, 255, 255));
  // Mostly one value: the whole range instead of an empty one.
  PointCloud m = terrain(10);
  m.intensity.assign(m.size(), 5.0f);
  m.intensity[0] = 1.0f;
  shade_by_intensity(m);
  EXPECT_EQ(m.color[0], pack_rgba(0, 0, 0));
  EXPECT_EQ(m.color[1], pack_rgba(255, 255, 255));
}

TEST(ColorPolicy, NormalModeColoursByTheEstimatedNormal) {
  PointCloud c = test::plane(-0.5, 0.5, -0.5, 0.5, 0.0, 20, 20);
  ASSERT_EQ(complete_attributes(c, ColorMode::Normal).value(), ColorMode::Normal);
  // A plane facing the viewer: n = (0, 0, 1), (n + 1) / 2 = (0.5, 0.5, 1).
  EXPECT_EQ(c.color[210], pack_rgba(128, 128, 255));
}

}  // namespace
}  // namespace px
