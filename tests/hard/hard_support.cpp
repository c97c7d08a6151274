#include "hard/hard_support.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "io/png_io.h"
#include "support/fixtures.h"

namespace px::hard {

namespace {

PathFrame copy_out(const FrameRenderer& r) {
  PathFrame f;
  f.views = r.views();
  f.eia = r.eia();
  f.holes = r.report().holes;
  f.depth.assign(r.view_depths().begin(), r.view_depths().end());
  f.refs.assign(r.references().begin(), r.references().end());
  return f;
}

}  // namespace

Paths render_paths(const PointCloud& cloud, const Display& d, const PathOptions& o) {
  Paths p;
  RenderSettings rs;
  rs.supersample = o.supersample;
  rs.lod.enabled = false;
  const SplatPoints pts = prepare_splat_points(cloud, d, o.supersample);
  p.culled = pts.culled;
  std::tie(p.q_min, p.q_max) = AllPoints(pts).depth_range();
  {
    FrameRenderer all(d, rs, true);
    all.render(cloud);
    p.all = copy_out(all);
  }
  if (o.lod && cloud.size() > 0) {
    RenderSettings lr = rs;
    lr.lod = LodPolicy{true, o.lod_view, o.lod_method, false};
    FrameRenderer lod(d, lr, true);
    lod.render(cloud);
    p.lod = copy_out(lod);
  }
  RenderSettings ws = rs;
  ws.method = o.method;
  p.stream = o.stream ? o.stream : std::make_shared<FrameRenderer>(d, ws, true);
  p.stream->render(cloud);
  p.warped = copy_out(*p.stream);
  // Every splat value finite (culled points are not stored).
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const float v[] = {pts.u0[i], pts.v0[i], pts.du[i], pts.dv[i], pts.rx[i], pts.ry[i], pts.q[i]};
    for (float x : v) {
      if (!std::isfinite(x)) {
        ADD_FAILURE() << "splat point " << i << " has a non-finite value " << x;
        return p;
      }
    }
  }
  return p;
}

void expect_round_trip(const Display& d, const Image<Rgba8>& eia, const ViewSet& views, const std::string& what) {
  ASSERT_EQ(eia.width, d.panel_px_x) << what;
  ASSERT_EQ(eia.height, d.panel_px_y) << what;
  std::vector<Rgba8> back(views.view_pixels());
  for (int b = 0; b < d.views_y(); ++b)
    for (int a = 0; a < d.views_x(); ++a) {
      extract_view(d, eia, {a, b}, back);
      const auto v = views.view({a, b});
      ASSERT_TRUE(std::equal(back.begin(), back.end(), v.begin())) << what << ": view " << a << "," << b;
    }
  // Columns right of / rows below the last whole lens: background (black, opaque).
  const int x_end = d.lenses_x() * d.lens_px_x, y_end = d.lenses_y() * d.lens_px_y;
  for (int y = 0; y < eia.height; ++y)
    for (int x = (y < y_end ? x_end : 0); x < eia.width; ++x)
      ASSERT_EQ(eia.at(x, y), pack_rgba(0, 0, 0)) << what << ": partial-lens pixel " << x << "," << y;
}

void expect_sane(const Display& d, const Paths& p, const std::string& what) {
  expect_round_trip(d, p.all.eia, p.all.views, what + " (mvr)");
  if (!p.lod.views.color.empty()) expect_round_trip(d, p.lod.eia, p.lod.views, what + " (lod)");
  expect_round_trip(d, p.warped.eia, p.warped.views, what + " (warped)");
  for (const ReferenceView& r : p.warped.refs)
    for (float q : r.image.q) ASSERT_TRUE(std::isfinite(q)) << what << ": reference depth " << q;
  std::size_t nan = 0;
  for (float q : p.warped.depth) {
    if (std::isnan(q)) ++nan;
    else ASSERT_TRUE(std::isfinite(q) || q == INFINITY) << what << ": view depth " << q;
  }
  // A view pixel is marked NaN only when one of its subpixels was a filled hole.
  ASSERT_TRUE(p.warped.holes.has_value()) << what;
  EXPECT_LE(nan, p.warped.holes->holes) << what;
  for (const ViewSet* s : {&p.all.views, &p.lod.views, &p.warped.views})
    for (Rgba8 c : s->color) ASSERT_EQ(c >> 24, 255u) << what << ": a pixel that is not opaque";
}

std::size_t differing_pixels(const ViewSet& a, const ViewSet& b) {
  EXPECT_EQ(a.color.size(), b.color.size());
  std::size_t n = 0;
  for (std::size_t i = 0; i < std::min(a.color.size(), b.color.size()); ++i) n += a.color[i] != b.color[i];
  return n;
}

double min_view_ssim(const ViewSet& a, const ViewSet& b) {
  double worst = 1.0;
  for (int v = 0; v < a.nx * a.ny; ++v) {
    const ViewId id = ViewId::at(std::size_t(v), a.nx);
    worst = std::min(worst, ssim(luma(a.view(id)), luma(b.view(id)), a.view_w, a.view_h));
  }
  return worst;
}

std::size_t views_unlike_first(const ViewSet& s) {
  std::size_t n = 0;
  const auto first = s.view({0, 0});
  for (int v = 1; v < s.nx * s.ny; ++v) {
    const auto x = s.view(ViewId::at(std::size_t(v), s.nx));
    n += !std::equal(x.begin(), x.end(), first.begin());
  }
  return n;
}

void save_for_docs(const std::string& name, const Paths& p, std::initializer_list<ViewId> views) {
  const char* dir = std::getenv("PX_ROBUSTNESS_FIGURES");
  if (!dir || !*dir) return;
  std::filesystem::create_directories(dir);
  for (const auto& [set, path] : {std::pair{&p.all.views, "mvr"}, std::pair{&p.lod.views, "lod"}, std::pair{&p.warped.views, "mdibr"}}) {
    if (set->color.empty()) continue;
    for (ViewId v : views) {
      const std::string file = std::string(dir) + "/" + name + "_" + path + "_" + std::to_string(v.a) + "_" + std::to_string(v.b) + ".png";
      const Status s = write_png(file, set->view(v), set->view_w, set->view_h);
      EXPECT_TRUE(s.ok()) << s.message();
    }
  }
}

PointCloud flat(double x0, double x1, double y0, double y1, double z, int n_x, int n_y, Rgba8 c) {
  PointCloud p = test::plane(x0, x1, y0, y1, z, n_x, n_y, false);
  std::fill(p.color.begin(), p.color.end(), c);
  return p;
}

}  // namespace px::hard
