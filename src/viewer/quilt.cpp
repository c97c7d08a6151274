#include "viewer/quilt.h"

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "render/frame_renderer.h"

namespace px {

StatusOr<QuiltLayout> quilt_layout(int views, int columns, int view_w, int view_h) {
  if (views < 1) return Status::error("views " + std::to_string(views) + ": must be at least 1");
  if (columns < 1) return Status::error("columns " + std::to_string(columns) + ": must be at least 1");
  if (columns > views)
    return Status::error("columns " + std::to_string(columns) + ": more columns than views (" + std::to_string(views) + ")");
  if (view_w < 1 || view_h < 1)
    return Status::error("view size " + std::to_string(view_w) + "x" + std::to_string(view_h) + ": must be positive");
  QuiltLayout q;
  q.views = views;
  q.columns = columns;
  q.rows = (views + columns - 1) / columns;
  q.view_w = view_w;
  q.view_h = view_h;
  return q;
}

StatusOr<Display> quilt_display(const QuiltLayout& q, double cone_deg, double viewing_distance_m, double zpp_width_m) {
  if (std::int64_t(q.view_w) * q.views > kMaxPanelSide || std::int64_t(q.view_h) * q.views > kMaxPanelSide)
    return Status::error("views x view size = " + std::to_string(std::int64_t(q.view_w) * q.views) + "x" +
                         std::to_string(std::int64_t(q.view_h) * q.views) + " pixels: the cameras' panel may be at most " +
                         std::to_string(kMaxPanelSide) + " per side");
  Display d;
  d.lens_px_x = q.views;
  d.lens_px_y = q.views;
  d.panel_px_x = q.view_w * q.views;
  d.panel_px_y = q.view_h * q.views;
  d.fov_deg = cone_deg;
  d.viewing_distance_m = viewing_distance_m;
  d.panel_width_m = zpp_width_m;
  // Validated as one row of it: the same fov, distance, pitch and lens checks, without the
  // total pixel count (nothing the size of its panel is ever allocated).
  Display row = d;
  row.lens_px_y = 1;
  row.panel_px_y = q.view_h;
  PX_RETURN_IF_ERROR(validate(row));
  return d;
}

int quilt_row(const QuiltLayout& q) { return q.views / 2; }

Image<Rgba8> render_quilt(const QuiltLayout& q, const Display& d, const PointCloud& cloud, const RenderSettings& settings,
                          const Lod* levels) {
  ViewSet cameras;
  cameras.view_w = q.view_w;
  cameras.view_h = q.view_h;
  cameras.nx = q.views;
  cameras.ny = 1;
  cameras.color.resize(cameras.view_pixels() * std::size_t(q.views));
  std::vector<ViewId> row;
  for (int a = 0; a < q.views; ++a) row.push_back({a, quilt_row(q)});
  FrameRenderer renderer(d, settings);
  const auto keep = [&](ViewId v, std::span<const Rgba8> c) { std::copy(c.begin(), c.end(), cameras.view({v.a, 0}).begin()); };
  if (levels && settings.lod.enabled)
    renderer.render_views(*levels, cloud.size(), row, keep);
  else
    renderer.render_views(cloud, row, keep);
  return tile_quilt(q, cameras);
}

TileOrigin tile_origin(const QuiltLayout& q, int view) {
  const int column = view % q.columns, row_from_bottom = view / q.columns;
  return {column * q.view_w, (q.rows - 1 - row_from_bottom) * q.view_h};
}

Image<Rgba8> tile_quilt(const QuiltLayout& q, const ViewSet& views) {
  PX_ASSERT(views.nx == q.views && views.ny == 1 && views.view_w == q.view_w && views.view_h == q.view_h);
  Image<Rgba8> quilt(q.width(), q.height(), pack_rgba(0, 0, 0));
  for (int i = 0; i < q.views; ++i) {
    const TileOrigin o = tile_origin(q, i);
    const std::span<const Rgba8> v = views.view({i, 0});
    for (int y = 0; y < q.view_h; ++y)
      for (int x = 0; x < q.view_w; ++x) quilt.at(o.x + x, o.y + y) = v[std::size_t(y) * q.view_w + x];
  }
  return quilt;
}

std::string quilt_file_name(const std::string& name, const QuiltLayout& q) {
  char aspect[32];
  std::snprintf(aspect, sizeof aspect, "%.4f", q.aspect());
  std::string a = aspect;
  while (a.back() == '0') a.pop_back();
  if (a.back() == '.') a.pop_back();
  return name + "_qs" + std::to_string(q.columns) + "x" + std::to_string(q.rows) + "a" + a + ".png";
}

}  // namespace px
