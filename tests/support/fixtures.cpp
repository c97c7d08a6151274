#include "support/fixtures.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace px::test {

Display small_display(int lenses_x, int lenses_y, int rx, int ry, double distance_m) {
  Display d;
  d.panel_px_x = lenses_x * rx;
  d.panel_px_y = lenses_y * ry;
  d.lens_px_x = rx;
  d.lens_px_y = ry;
  d.fov_deg = 40.0;
  d.viewing_distance_m = distance_m;
  d.panel_width_m = 0.1;
  return d;
}

PointCloud plane(double x0, double x1, double y0, double y1, double z, int n_x, int n_y, bool checker) {
  PointCloud c;
  const double hx = (x1 - x0) / n_x, hy = (y1 - y0) / n_y;
  for (int j = 0; j < n_y; ++j)
    for (int i = 0; i < n_x; ++i) {
      c.push(float(x0 + (i + 0.5) * hx), float(y0 + (j + 0.5) * hy), float(z));
      const bool dark = checker && ((i * 8 / n_x) + (j * 8 / n_y)) % 2;
      c.color.push_back(dark ? pack_rgba(40, 60, 200) : pack_rgba(230, 200, 40));
      c.radius.push_back(float(0.8 * std::max(hx, hy)));
    }
  c.has_file_color = true;
  return c;
}

void append(PointCloud& a, const PointCloud& b) {
  a.x.insert(a.x.end(), b.x.begin(), b.x.end());
  a.y.insert(a.y.end(), b.y.begin(), b.y.end());
  a.z.insert(a.z.end(), b.z.begin(), b.z.end());
  a.color.insert(a.color.end(), b.color.begin(), b.color.end());
  a.radius.insert(a.radius.end(), b.radius.begin(), b.radius.end());
}

RenderedFrame copy_frame(const FrameRenderer& r) { return {r.views(), r.eia(), r.report().holes}; }

RenderedFrame render_frame(const PointCloud& cloud, const Display& d, Method m, int supersample) {
  RenderSettings s;
  s.method = m;
  s.supersample = supersample;
  s.lod.enabled = false;
  FrameRenderer r(d, s, true);
  r.render(cloud);
  return copy_frame(r);
}

ViewSet mvr_views(const ViewPoints& points, const Display& d) {
  RenderSettings s;
  s.supersample = points.supersample();
  ViewSet views(d);
  render_mvr_views(points, d, s, all_views(d), [&](ViewId v, std::span<const Rgba8> c) {
    std::copy(c.begin(), c.end(), views.view(v).begin());
  });
  return views;
}

void expect_same_cloud(const PointCloud& a, const PointCloud& b) {
  EXPECT_EQ(a.origin, b.origin);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.z, b.z);
  EXPECT_EQ(a.color, b.color);
  EXPECT_EQ(a.radius, b.radius);
}

void expect_same_lidar_cloud(const PointCloud& a, const PointCloud& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.origin, b.origin);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.z, b.z);
  EXPECT_EQ(a.intensity, b.intensity);
  EXPECT_EQ(a.classification, b.classification);
  EXPECT_EQ(a.class_flags, b.class_flags);
  EXPECT_EQ(a.return_number, b.return_number);
  EXPECT_EQ(a.return_count, b.return_count);
  EXPECT_EQ(a.scan_angle, b.scan_angle);
  EXPECT_EQ(a.gps_time, b.gps_time);
  EXPECT_EQ(a.color16, b.color16);
  EXPECT_EQ(a.color, b.color);
  EXPECT_EQ(a.quantization, b.quantization);
  EXPECT_EQ(a.has_file_color, b.has_file_color);
  EXPECT_EQ(a.up, b.up);
}

std::vector<char> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string scratch_dir(const std::string& name) {
  const std::string d = std::filesystem::temp_directory_path().string() + "/px_" + name + "_" + std::to_string(::getpid());
  std::filesystem::create_directories(d);
  return d;
}

std::string command_output(const std::string& command) {
  std::FILE* p = ::popen(command.c_str(), "r");
  if (!p) return "popen failed";
  std::string got;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) got += buf;
  ::pclose(p);
  return got;
}

}  // namespace px::test
