// Property tests over random scenes and displays (seeded; PX_HARD_CASES sets how many, default
// 60): whatever the display and the cloud, no value in any image or depth is NaN or infinite
// beyond the documented markers, every view round-trips through the EIA, the panel outside
// whole lenses stays background (hard::expect_sane), over two frames so hole filling also
// reads a previous frame. And a plane warps exactly: in the 1-D warp (integer shifts move a
// constant-depth line sample for sample), and whole frames (a uniform plane covers every
// warped view with its colour alone; a textured one matches MVR).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "hard/hard_support.h"
#include "scene/scene.h"
#include "support/fixtures.h"
#include "warp/warp.h"

namespace px {
namespace {

int cases(int fallback) {
  const char* env = std::getenv("PX_HARD_CASES");
  return env && std::atoi(env) > 0 ? std::atoi(env) : fallback;
}

double log_uniform(std::mt19937& rng, double lo, double hi) {
  return std::exp(std::uniform_real_distribution<double>(std::log(lo), std::log(hi))(rng));
}

// A random valid display: 2..15 x 2..10 lenses of 1..7 x 1..7 pixels, a partial lens row or
// column one time in three, fov 5..120 degrees, D infinite one time in four or 0.3..20 m,
// panel 1 cm..2 m wide.
Display random_display(std::mt19937& rng) {
  auto pick = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  Display d;
  d.lens_px_x = pick(1, 7);
  d.lens_px_y = pick(1, 7);
  d.panel_px_x = pick(2, 15) * d.lens_px_x + (pick(0, 2) == 0 ? pick(0, d.lens_px_x - 1) : 0);
  d.panel_px_y = pick(2, 10) * d.lens_px_y + (pick(0, 2) == 0 ? pick(0, d.lens_px_y - 1) : 0);
  d.fov_deg = std::uniform_real_distribution<double>(5, 120)(rng);
  d.viewing_distance_m = pick(0, 3) == 0 ? std::numeric_limits<double>::infinity() : log_uniform(rng, 0.3, 20);
  d.panel_width_m = log_uniform(rng, 0.01, 2.0);
  EXPECT_TRUE(validate(d).ok()) << display_to_json(d);
  return d;
}

// A random cloud: boxes, planes and scattered points of random size and place. Half the time
// fitted into the display, else in display metres reaching through the panel, sometimes past
// the near plane and behind the cameras (those points are culled). Radii 0..4% of the ZPP.
PointCloud random_cloud(std::mt19937& rng, const Display& d, double t) {
  std::uniform_real_distribution<double> u(-1, 1);
  const double W = d.zpp_width_m();
  const bool fit = rng() % 2;
  const double reach = d.infinite_distance() ? 2 * W : 1.2 * d.viewing_distance_m;
  PointCloud c;
  const int parts = 1 + int(rng() % 4);
  for (int k = 0; k < parts; ++k) {
    const double cx = u(rng) * W, cy = u(rng) * W, cz = u(rng) * (fit ? W : reach) + t * W * 0.05;
    const double sx = W * log_uniform(rng, 1e-3, 1), sy = W * log_uniform(rng, 1e-3, 1),
                 sz = rng() % 2 ? 0.0 : W * log_uniform(rng, 1e-4, 0.5);
    const int n = 100 + int(rng() % 1500);
    const double r = W * (rng() % 4 == 0 ? 0.0 : log_uniform(rng, 1e-4, 0.04));
    for (int i = 0; i < n; ++i) {
      c.push(float(cx + sx * u(rng)), float(cy + sy * u(rng)), float(cz + sz * u(rng)));
      c.color.push_back(pack_rgba(std::uint8_t(rng()), std::uint8_t(rng()), std::uint8_t(rng())));
      c.radius.push_back(float(r * (0.5 + 0.5 * (u(rng) + 1))));
    }
  }
  c.has_file_color = true;
  if (fit) fit_to_display(c, d, FitMode::Auto);
  return c;
}

TEST(Property, RandomScenesAndDisplaysGiveSaneImagesAndDepthsInEveryPath) {
  const Method methods[] = {Method::Mdibr, Method::MdibrNoHoles, Method::Dibr, Method::MdibrPaper};
  const int n = cases(60);
  for (int k = 0; k < n; ++k) {
    std::mt19937 rng(1000 + unsigned(k));
    const Display d = random_display(rng);
    hard::PathOptions o;
    o.supersample = 1 + int(rng() % 3);
    o.method = methods[rng() % 4];
    o.lod_view.tolerance_px = rng() % 2 ? 0.25 : 1.5;
    o.lod_view.budget = rng() % 3 == 0 ? 300 : 0;
    o.lod_method = std::array{LodMethod::Octree, LodMethod::Sort, LodMethod::Hash}[rng() % 3];
    const unsigned seed = unsigned(rng());
    std::mt19937 scene_rng(seed);
    const PointCloud f0 = random_cloud(scene_rng, d, 0.0);
    scene_rng.seed(seed);  // the same cloud, moved: the second frame fills holes from the first
    const PointCloud f1 = random_cloud(scene_rng, d, 1.0);
    const std::string what = "case " + std::to_string(k) + " " + display_to_json(d) + " method " + method_name(o.method) +
                             " lod " + lod_method_name(o.lod_method);
    const hard::Paths p0 = hard::render_paths(f0, d, o);
    hard::expect_sane(d, p0, what + " frame 0");
    o.stream = p0.stream;
    const hard::Paths p1 = hard::render_paths(f1, d, o);
    hard::expect_sane(d, p1, what + " frame 1");
    if (testing::Test::HasFatalFailure()) return;
  }
}

TEST(Property, AConstantDepthLineWarpsExactlyByAnIntegerShift) {
  // warp_lines, the core of both passes: a line of constant q (a fronto-parallel plane) whose
  // shift x q is an exact integer m (q a power of two) lands sample i on pixel i + m with its
  // colour and depth unchanged. Two sources that see the same target line from either side
  // (offsets -ma <= 0 <= mb) blend equal colours, which is exact too: the target line comes
  // back whole, bit for bit, for any blending weight.
  std::mt19937 rng(77);
  WarpScratch scratch;
  for (int k = 0; k < cases(60) * 10; ++k) {
    const int n = 16 + int(rng() % 200);  // longer than ma - mb: the two sources cover it
    const float q = std::ldexp(1.0f, -int(rng() % 12));
    const int ma = int(rng() % 8), mb = -int(rng() % 8);
    std::vector<Rgba8> target(static_cast<std::size_t>(n));
    for (Rgba8& c : target) c = pack_rgba(std::uint8_t(rng()), std::uint8_t(rng()), std::uint8_t(rng()));
    auto source = [&](int m) {  // a line that, moved by m pixels, is the target
      std::vector<Rgba8> s(static_cast<std::size_t>(n));
      for (int i = 0; i < n; ++i)
        s[std::size_t(i)] = i + m >= 0 && i + m < n ? target[std::size_t(i + m)] : pack_rgba(1, 2, 3);
      return s;
    };
    const std::vector<Rgba8> ca = source(ma), cb = source(mb);
    const std::vector<float> qs(std::size_t(n), q);
    const WarpSource a{qs.data(), ca.data(), float(ma) / q, false}, b{qs.data(), cb.data(), float(mb) / q, false};
    const float weight = std::uniform_real_distribution<float>(0, 1)(rng);
    std::vector<float> out_q(static_cast<std::size_t>(n));
    std::vector<Rgba8> out_c(static_cast<std::size_t>(n));
    warp_lines(a, b, weight, n, 0.01f, scratch, out_q.data(), out_c.data());
    for (int j = 0; j < n; ++j) {
      ASSERT_EQ(out_q[std::size_t(j)], q) << "case " << k << " pixel " << j;
      ASSERT_EQ(out_c[std::size_t(j)], target[std::size_t(j)]) << "case " << k << " pixel " << j << " ma " << ma << " mb " << mb;
    }
    // One source alone: exactly the shifted line, the uncovered end empty.
    warp_lines(a, WarpSource{}, 0.0f, n, 0.01f, scratch, out_q.data(), out_c.data());
    for (int j = 0; j < n; ++j) {
      if (j < ma) { ASSERT_EQ(out_q[std::size_t(j)], INFINITY); continue; }
      ASSERT_EQ(out_c[std::size_t(j)], target[std::size_t(j)]) << "case " << k << " pixel " << j;
    }
  }
}

TEST(Property, APlaneWarpsExactlyOnRandomDisplays) {
  // A fronto-parallel plane at a random parallax depth (up to 2 pixels of shift between the
  // corner views), larger than every view's frustum. Expected for MDIBR on every random
  // display: a uniform plane leaves no hole and no other colour in any warped view; a smoothly
  // textured one (periods of ~10 view pixels) matches MVR to a mean luma error under 3 levels
  // in every view: linear interpolation between reference samples against MVR's splats (the
  // worst over 2,000 random displays was 2.0, a 7 x 9-pixel view).
  const int n = std::max(1, cases(60) / 2);  // PX_HARD_CASES=1 still runs one
  for (int k = 0; k < n; ++k) {
    std::mt19937 rng(5000 + unsigned(k));
    const Display d = random_display(rng);
    const double ds = std::max(d.slope_x(d.views_x() - 1) - d.slope_x(0), d.slope_y(0) - d.slope_y(d.views_y() - 1));
    const double per_q = ds * std::max(d.lenses_x() / d.zpp_width_m(), d.lenses_y() / d.zpp_height_m());
    const double D = d.viewing_distance_m;
    // (Behind the panel q stays under D for a finite D: at most half of it here.)
    const double q = std::min(ds > 0 ? std::uniform_real_distribution<double>(-2, 2)(rng) / per_q : 0.0,
                              d.infinite_distance() ? INFINITY : 0.5 * D);
    const double Z = d.infinite_distance() ? -q : -q * D / (D - q);
    // Wide enough for the widest frustum: the ZPP plus the largest slope times |Z| each side.
    const double m = d.infinite_distance() ? 1.0 : D / (D - Z);
    const double sx = std::fabs(d.slope_x(0)), sy = std::fabs(d.slope_y(0));
    const double hx = (0.6 * d.zpp_width_m() + sx * std::fabs(q)) / m, hy = (0.6 * d.zpp_height_m() + sy * std::fabs(q)) / m;
    const int nx = 4 * d.lenses_x() * 3 + 20, ny = 4 * d.lenses_y() * 3 + 20;
    const std::string what = "case " + std::to_string(k) + " " + display_to_json(d) + " q " + std::to_string(q);
    const Rgba8 colour = pack_rgba(90, 180, 45);
    const hard::Paths u = hard::render_paths(hard::flat(-hx, hx, -hy, hy, Z, nx, ny, colour), d, {.lod = false});
    hard::expect_sane(d, u, what);
    EXPECT_EQ(u.warped.holes->holes, 0u) << what;
    for (Rgba8 c : u.warped.views.color) ASSERT_EQ(c, colour) << what;
    PointCloud tex = hard::flat(-hx, hx, -hy, hy, Z, nx, ny, colour);
    for (std::size_t i = 0; i < tex.size(); ++i) {
      // Periods of about 10 and 12 view pixels as seen (magnified m), whatever the view's size.
      const double a = m * tex.x[i] / d.zpp_width_m() * d.lenses_x() * 0.6, b = m * tex.y[i] / d.zpp_height_m() * d.lenses_y() * 0.5;
      tex.color[i] = pack_rgba(std::uint8_t(128 + 100 * std::sin(a)), std::uint8_t(128 + 100 * std::cos(b)), 90);
    }
    const hard::Paths t = hard::render_paths(tex, d, {.lod = false});
    for (int v = 0; v < d.view_count(); ++v) {
      const ViewId id = ViewId::at(std::size_t(v), d.views_x());
      const std::vector<float> x = luma(t.all.views.view(id)), y = luma(t.warped.views.view(id));
      double err = 0;
      for (std::size_t i = 0; i < x.size(); ++i) err += std::fabs(x[i] - y[i]);
      ASSERT_LT(err / double(x.size()), 3.0) << what << " view " << id.a << "," << id.b;
    }
  }
}

}  // namespace
}  // namespace px
