#include "display/display.h"

#include <cmath>
#include <random>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include "support/fixtures.h"

namespace px {
namespace {

TEST(Display, PaperPresetIsTable1) {
  const Display d = paper_display();
  EXPECT_EQ(d.panel_px_x, 3840);
  EXPECT_EQ(d.panel_px_y, 2160);
  EXPECT_EQ(d.views_x(), 80);
  EXPECT_EQ(d.views_y(), 80);
  EXPECT_EQ(d.lenses_x(), 48);  // every view is 48 x 27 pixels
  EXPECT_EQ(d.lenses_y(), 27);
  EXPECT_DOUBLE_EQ(d.fov_deg, 40.0);
  EXPECT_DOUBLE_EQ(d.viewing_distance_m, 2.0);
  EXPECT_NEAR(d.zpp_width_m(), 0.3456, 1e-12);
  EXPECT_NEAR(d.zpp_height_m(), 0.1944, 1e-12);  // square 90 um pixels
  EXPECT_TRUE(validate(d).ok());
}

TEST(Display, CameraPositionsFollowTheGrid) {
  const Display d = paper_display();
  // t_x(a) = D tan(theta/2) (2 (a + 0.5) / nx - 1): symmetric, left camera first.
  const double t = std::tan(20.0 * M_PI / 180.0);
  EXPECT_NEAR(d.slope_x(0), t * (1.0 / 80 - 1), 1e-15);
  EXPECT_NEAR(d.slope_x(79), -d.slope_x(0), 1e-15);
  EXPECT_NEAR(d.slope_y(0), t * (1 - 1.0 / 80), 1e-15);  // top row is up (+Y)
  EXPECT_NEAR(d.slope_x(40) - d.slope_x(39), 2 * t / 80, 1e-15);
}

// x_s = X D / z + t_x (1 - D / z), u = (x_s / W + 0.5) L_x: written out with no shortcut.
void closed_form(const Display& d, ViewId v, double X, double Y, double Z, double& u, double& vv) {
  const double W = d.zpp_width_m(), H = d.zpp_height_m();
  double xs, ys;
  if (d.infinite_distance()) {
    xs = X - d.slope_x(v.a) * Z;  // parallel camera: shift -Z tan(alpha)
    ys = Y - d.slope_y(v.b) * Z;
  } else {
    const double D = d.viewing_distance_m, z = D - Z;
    const double tx = D * d.slope_x(v.a), ty = D * d.slope_y(v.b);
    xs = tx + (X - tx) * D / z;
    ys = ty + (Y - ty) * D / z;
  }
  u = (xs / W + 0.5) * d.lenses_x();
  vv = (0.5 - ys / H) * d.lenses_y();
}

TEST(Projection, MatrixAndClosedFormAgreeOnRandomPointsAndCameras) {
  std::mt19937 rng(1234);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int c = 0; c < 200; ++c) {
    Display d;
    d.lens_px_x = 1 + int(unit(rng) * 100);
    d.lens_px_y = 1 + int(unit(rng) * 100);
    d.panel_px_x = d.lens_px_x * (1 + int(unit(rng) * 60)) + int(unit(rng) * d.lens_px_x);
    d.panel_px_y = d.lens_px_y * (1 + int(unit(rng) * 60)) + int(unit(rng) * d.lens_px_y);
    d.fov_deg = 1.0 + unit(rng) * 150.0;
    d.viewing_distance_m = c % 5 == 0 ? std::numeric_limits<double>::infinity() : 0.3 + unit(rng) * 5.0;
    d.panel_width_m = 0.05 + unit(rng) * 1.0;
    ASSERT_TRUE(validate(d).ok());
    const ViewId v{int(unit(rng) * d.views_x()), int(unit(rng) * d.views_y())};
    // Finite D: distances from the camera plane; infinite D: the range of -Z.
    const double near_m = d.infinite_distance() ? -2.0 : 0.01, far_m = d.infinite_distance() ? 2.0 : 100.0;
    const glm::dmat4 M = view_projection(d, v, near_m, far_m);
    for (int p = 0; p < 50; ++p) {
      const double X = (unit(rng) - 0.5) * 2 * d.zpp_width_m(), Y = (unit(rng) - 0.5) * 2 * d.zpp_height_m();
      const double zmax = d.infinite_distance() ? 1.0 : d.viewing_distance_m - 2 * near_m;
      const double Z = -1.0 + unit(rng) * (zmax + 1.0);
      const glm::dvec4 clip = M * glm::dvec4(X, Y, Z, 1.0);
      const double u_m = (clip.x / clip.w + 1) / 2 * d.lenses_x(), v_m = (1 - clip.y / clip.w) / 2 * d.lenses_y();
      double u_c, v_c;
      closed_form(d, v, X, Y, Z, u_c, v_c);
      const Projection pr = project(d, v, X, Y, Z);
      ASSERT_TRUE(pr.visible);
      const double tol = 1e-9 * (1 + std::abs(u_c) + std::abs(v_c));
      EXPECT_NEAR(u_m, u_c, tol) << "case " << c;
      EXPECT_NEAR(v_m, v_c, tol) << "case " << c;
      EXPECT_NEAR(pr.u, u_c, tol) << "case " << c;
      EXPECT_NEAR(pr.v, v_c, tol) << "case " << c;
      // Depth stays inside the clip volume and orders like the distance to the camera plane.
      EXPECT_LE(std::abs(clip.z / clip.w), 1.0 + 1e-9);
    }
  }
}

TEST(Projection, OffAxisFrustumIsSymmetricFrustumTimesPaperShear) {
  // Paper eq. (1)-(2): M = P_sym * M_shear * T(-t), M_shear = [1 0 -t_x/z0 0; 0 1 -t_y/z0 0; ...]
  // with z0 = D (the ZPP) and P_sym the symmetric frustum whose near-plane width is W n / D.
  const Display d = paper_display();
  const double n = 0.05, f = 50.0, D = d.viewing_distance_m;
  for (ViewId v : {ViewId{0, 0}, ViewId{79, 0}, ViewId{13, 57}}) {
    const double tx = D * d.slope_x(v.a), ty = D * d.slope_y(v.b);
    glm::dmat4 shear(1.0);
    shear[2][0] = -tx / D;  // x' = x_e - (t_x / z0) z_e: column 2, row 0 (GLM is column-major)
    shear[2][1] = -ty / D;  // on the ZPP (z_e = -D) this is x_e + t_x: the frustum turns symmetric
    const double wn = d.zpp_width_m() * n / D, hn = d.zpp_height_m() * n / D;
    const glm::dmat4 sym = glm::frustum(-wn / 2, wn / 2, -hn / 2, hn / 2, n, f);
    const glm::dmat4 expected = sym * shear * glm::translate(glm::dmat4(1.0), glm::dvec3(-tx, -ty, -D));
    const glm::dmat4 got = view_projection(d, v, n, f);
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) EXPECT_NEAR(got[c][r], expected[c][r], 1e-12) << c << "," << r;
  }
}

TEST(Projection, ZeroParallaxPlaneIsTheSameInEveryView) {
  const Display d = paper_display();
  const Projection ref = project(d, {0, 0}, 0.05, -0.03, 0.0);
  for (int b = 0; b < d.views_y(); b += 7)
    for (int a = 0; a < d.views_x(); a += 3) {
      const Projection p = project(d, {a, b}, 0.05, -0.03, 0.0);
      EXPECT_DOUBLE_EQ(p.u, ref.u);
      EXPECT_DOUBLE_EQ(p.v, ref.v);
      EXPECT_DOUBLE_EQ(p.q, 0.0);
    }
  EXPECT_NEAR(ref.u, (0.05 / 0.3456 + 0.5) * 48, 1e-12);
}

TEST(Projection, PointAtKnownDepthMovesByTheFormula) {
  // Paper display, a point 0.1 m behind the panel: z = 2.1 m, q = 0.1 * 2 / 2.1 = 0.0952381 m.
  // Adjacent cameras differ in slope by 2 tan(20 deg) / 80 = 0.00909933, so the point moves
  // 0.00909933 * 0.0952381 * 48 / 0.3456 = 0.120361 px per view, 9.5085 px from view 0 to 79,
  // rightwards as the camera moves right (behind the panel, as through a window).
  const Display d = paper_display();
  const double per_view = 2 * std::tan(20 * M_PI / 180) / 80 * (0.1 * 2 / 2.1) * 48 / 0.3456;
  EXPECT_NEAR(per_view, 0.120361, 1e-6);
  const Projection p0 = project(d, {0, 40}, 0.0, 0.0, -0.1), p79 = project(d, {79, 40}, 0.0, 0.0, -0.1);
  EXPECT_NEAR(p79.u - p0.u, 79 * per_view, 1e-9);
  EXPECT_NEAR(p79.u - p0.u, 9.5085, 1e-4);
  EXPECT_DOUBLE_EQ(p79.v, p0.v);
  // In front of the panel the point moves the other way: Z = +0.1 m, q = -0.1 * 2 / 1.9.
  const Projection f0 = project(d, {0, 40}, 0.0, 0.0, 0.1), f79 = project(d, {79, 40}, 0.0, 0.0, 0.1);
  EXPECT_NEAR(f79.u - f0.u, -79 * 2 * std::tan(20 * M_PI / 180) / 80 * (0.1 * 2 / 1.9) * 48 / 0.3456, 1e-9);
  // Vertically: camera row b grows downwards (s_y falls), so a point behind the panel moves
  // down the image (v grows) by the same formula with L_y / H.
  const Projection r0 = project(d, {40, 0}, 0.0, 0.0, -0.1), r79 = project(d, {40, 79}, 0.0, 0.0, -0.1);
  EXPECT_NEAR(r79.v - r0.v, 79 * 2 * std::tan(20 * M_PI / 180) / 80 * (0.1 * 2 / 2.1) * 27 / 0.1944, 1e-9);
}

TEST(Projection, NearPlaneCulls) {
  const Display d = paper_display();
  EXPECT_FALSE(project(d, {0, 0}, 0, 0, 2.0).visible);                     // on the camera plane
  EXPECT_FALSE(project(d, {0, 0}, 0, 0, 3.0).visible);                     // behind the cameras
  EXPECT_FALSE(project(d, {0, 0}, 0, 0, 2.0 - kNearPlaneM / 2).visible);   // inside the near plane
  EXPECT_TRUE(project(d, {0, 0}, 0, 0, 2.0 - 2 * kNearPlaneM).visible);
}

TEST(DisplayJson, RoundTripsThroughReportFormat) {
  Display d = test::small_display(12, 9, 8, 6, 1.5);
  d.panel_px_x += 3;  // a partial lens column
  StatusOr<Display> back = parse_display_json(display_to_json(d), "mem");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back.value().panel_px_x, d.panel_px_x);
  EXPECT_EQ(back.value().lens_px_y, 6);
  EXPECT_DOUBLE_EQ(back.value().viewing_distance_m, 1.5);
  EXPECT_DOUBLE_EQ(back.value().panel_width_m, d.panel_width_m);
  d.viewing_distance_m = std::numeric_limits<double>::infinity();
  const std::string text = display_to_json(d);
  EXPECT_NE(text.find("\"viewing_distance_m\":null"), std::string::npos) << text;
  EXPECT_TRUE(parse_display_json(text, "mem").value().infinite_distance());
}

TEST(DisplayJson, ATileRoundTripsAndLiesInItsWall) {
  Display d = test::small_display(12, 9, 8, 6, 1.5);
  d.tile = {3, 2, 2, 1};  // the bottom right panel of a 3 x 2 wall
  StatusOr<Display> back = parse_display_json(display_to_json(d), "mem");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back.value().tile, d.tile);
  EXPECT_DOUBLE_EQ(d.wall_width_m(), 3 * d.zpp_width_m());
  EXPECT_DOUBLE_EQ(d.tile_x_m(), d.zpp_width_m());     // one panel right of the wall's centre
  EXPECT_DOUBLE_EQ(d.tile_y_m(), -0.5 * d.zpp_height_m());  // half a panel below it
  EXPECT_EQ(display_to_json(test::small_display(12, 9, 8, 6)).find("tile"), std::string::npos) << "a panel alone says nothing";
  // A point projects into a tile's view where the wall's view has it, less the tile's lenses.
  Display wall = test::small_display(36, 18, 8, 6, 1.5);
  wall.panel_width_m = 3 * 0.1;
  const ViewId v{5, 2};
  const Projection pw = project(wall, v, 0.07, -0.02, 0.01), pt = project(d, v, 0.07, -0.02, 0.01);
  EXPECT_NEAR(pt.u, pw.u - 2 * 12, 1e-9);
  EXPECT_NEAR(pt.v, pw.v - 9, 1e-9);
  const glm::dvec4 clip = view_projection(d, v, 0.01, 100) * glm::dvec4(0.07, -0.02, 0.01, 1);
  EXPECT_NEAR((clip.x / clip.w + 1) / 2 * d.lenses_x(), pt.u, 1e-9);
  EXPECT_NEAR((1 - clip.y / clip.w) / 2 * d.lenses_y(), pt.v, 1e-9);
}

// Bezels: a gap between the panels' lens arrays widens the wall and moves each panel's centre
// by its gaps; what falls in a gap is no panel's (FrameRenderer.ABezelHidesWhatFallsBehindIt).
TEST(DisplayJson, ATilesGapsWidenTheWallAndMoveItsPanels) {
  Display d = test::small_display(12, 9, 8, 6, 1.5);
  d.tile = {3, 2, 2, 1, 0.01, 0.02};
  StatusOr<Display> back = parse_display_json(display_to_json(d), "mem");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back.value().tile, d.tile);
  EXPECT_DOUBLE_EQ(d.wall_width_m(), 3 * d.zpp_width_m() + 2 * 0.01);
  EXPECT_DOUBLE_EQ(d.wall_height_m(), 2 * d.zpp_height_m() + 0.02);
  EXPECT_DOUBLE_EQ(d.tile_x_m(), d.zpp_width_m() + 0.01);             // a panel and a gap right of the centre
  EXPECT_DOUBLE_EQ(d.tile_y_m(), -0.5 * (d.zpp_height_m() + 0.02));   // half of both below it
  const std::string one = R"({"panel_px": [96, 54], "lens_px": [8, 6], "fov_deg": 40, "viewing_distance_m": 2,
      "panel_width_m": 0.1, "tile": {"of": [2, 2], "at": [0, 1], "gap_m": 0.004}})";
  StatusOr<Display> same = parse_display_json(one, "mem");
  ASSERT_TRUE(same.ok()) << same.status().message();
  EXPECT_EQ(same.value().tile.gap_x_m, 0.004);
  EXPECT_EQ(same.value().tile.gap_y_m, 0.004);
  EXPECT_EQ(display_to_json(test::small_display(12, 9, 8, 6)).find("gap_m"), std::string::npos);
}

TEST(DisplayJson, BadDescriptionsNameTheField) {
  const std::string good = R"("panel_px": [3840, 2160], "lens_px": [80, 80], "fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": 0.35)";
  EXPECT_TRUE(parse_display_json("{" + good + "}", "d.json").ok());
  struct Case { std::string json, expect; };
  const Case cases[] = {
      {"{", "not valid JSON"},
      {"[1, 2]", "expected a JSON object"},
      {R"({"lens_px": [80, 80], "fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": 0.35})", "missing \"panel_px\""},
      {R"({"panel_px": [0, 2160], "lens_px": [80, 80], "fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": 0.35})", "panel_px must be positive"},
      {R"({"panel_px": [3840, 2160], "lens_px": [-1, 80], "fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": 0.35})", "lens_px must be positive"},
      {R"({"panel_px": [3840, 2160], "lens_px": [80, 80], "fov_deg": 180, "viewing_distance_m": 2, "panel_width_m": 0.35})", "fov_deg"},
      {R"({"panel_px": [3840, 2160], "lens_px": [4000, 80], "fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": 0.35})", "larger than the panel"},
      {R"({"panel_px": [3840, 2160], "lens_px": [80, 80], "views": [90, 80], "fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": 0.35})", "\"views\" must equal"},
      {R"({"panel_px": [3840, 2160], "lens_px": [80, 80], "fov_deg": 40, "viewing_distance_m": -2, "panel_width_m": 0.35})", "viewing_distance_m"},
      {R"({"panel_px": [3840, 2160], "lens_px": [80, 80], "fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": 0})", "panel_width_m"},
      {R"({"panel_px": [3840.5, 2160], "lens_px": [80, 80], "fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": 0.35})", "two integers"},
      {R"({"panel_px": [3840, 2160], "lens_px": [80, 80], "fov_deg": "wide", "viewing_distance_m": 2, "panel_width_m": 0.35})", "\"fov_deg\" must be a number"},
      {R"({"panel_px": [3840, 2160], "lens_px": [80, 80], "fov": 40, "fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": 0.35})", "unknown key \"fov\""},
      {R"({"panel_px": [3840, 2160], "lens_px": [80, 80], "lenses": [40, 27], "fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": 0.35})", "\"lenses\" must be"},
      // A panel of a wall: at inside of, whole lenses, both pairs, nothing else.
      {"{" + good + R"(, "tile": {"of": [2, 1], "at": [2, 0]}})", "tile \"at\" [2, 0] is outside its 2 x 1 wall"},
      {"{" + good + R"(, "tile": {"of": [2, 2], "at": [0, -1]}})", "is outside its 2 x 2 wall"},
      {"{" + good + R"(, "tile": {"of": [0, 1], "at": [0, 0]}})", "tile \"of\" [0, 1] must be 1 to"},
      {"{" + good + R"(, "tile": {"of": [2, 1]}})", "missing \"at\""},
      {"{" + good + R"(, "tile": {"of": [2, 1], "at": [1, 0], "gap": 1}})", "unknown key \"tile.gap\""},
      {"{" + good + R"(, "tile": [2, 1]})", "\"tile\" must be an object"},
      {"{" + good + R"(, "tile": {"of": [2, 1], "at": [1, 0], "gap_m": -0.01}})", "tile \"gap_m\" -0.010000 must be 0 or more"},
      {"{" + good + R"(, "tile": {"of": [2, 1], "at": [1, 0], "gap_m": 50}})", "at most ten panels"},
      {"{" + good + R"(, "tile": {"of": [2, 1], "at": [1, 0], "gap_m": "1 cm"}})", "\"tile.gap_m\" must be a number or an array of two"},
      {R"({"panel_px": [3850, 2160], "lens_px": [80, 80], "fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": 0.35, "tile": {"of": [2, 1], "at": [1, 0]}})", "must hold whole lenses"},
  };
  for (const Case& c : cases) {
    StatusOr<Display> r = parse_display_json(c.json, "d.json");
    ASSERT_FALSE(r.ok()) << c.json;
    EXPECT_NE(r.status().message().find("d.json: "), std::string::npos) << r.status().message();
    EXPECT_NE(r.status().message().find(c.expect), std::string::npos) << r.status().message();
  }
  EXPECT_FALSE(load_display("/nonexistent/display.json").ok());
  EXPECT_TRUE(load_display("paper").ok());
}

}  // namespace
}  // namespace px

namespace px {
namespace {

TEST(Display, IndexTypesAndTheCornerOrder) {
  Display d;
  d.panel_px_x = 6;
  d.panel_px_y = 6;
  d.lens_px_x = 3;
  d.lens_px_y = 3;  // 2 x 2 lenses of 3 x 3 pixels (interleave.h's example)
  // Views are stored row after row.
  EXPECT_EQ((ViewId{2, 1}).index(3), 5u);
  EXPECT_EQ(ViewId::at(5, 3), (ViewId{2, 1}));
  for (std::size_t i = 0; i < 9; ++i) EXPECT_EQ(ViewId::at(i, 3).index(3), i);
  // A lens inverts its image: under lens (1, 0), pixel i = 3 shows view a = 2, i = 5 view a = 0.
  EXPECT_EQ(d.eia_pixel({1, 0}, {2, 2}).x, 3);
  EXPECT_EQ(d.eia_pixel({1, 0}, {0, 2}).x, 5);
  EXPECT_EQ(d.eia_pixel({0, 1}, {0, 0}).y, 5);
  EXPECT_EQ(d.eia_pixel({0, 1}, {0, 2}).y, 3);
  // The corners MDIBR splats, in the order a frame stores them.
  EXPECT_EQ(d.corner(Corner::TopLeft), (ViewId{0, 0}));
  EXPECT_EQ(d.corner(Corner::TopRight), (ViewId{2, 0}));
  EXPECT_EQ(d.corner(Corner::BottomLeft), (ViewId{0, 2}));
  EXPECT_EQ(d.corner(Corner::BottomRight), (ViewId{2, 2}));
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(index_of(kCorners[i]), i);
  EXPECT_EQ(all_views(d).size(), 9u);
  EXPECT_EQ(all_views(d)[4], (ViewId{1, 1}));
}

}  // namespace
}  // namespace px
