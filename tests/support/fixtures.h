// Small displays and synthetic clouds shared by the tests.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/point_cloud.h"
#include "display/display.h"
#include "render/frame_renderer.h"
#include "splat/view_points.h"

namespace px::test {

// A small display: panel (lenses_x * rx) x (lenses_y * ry), whole lenses, the paper's
// fov and distance, pixel pitch chosen so the ZPP is 0.1 m wide.
Display small_display(int lenses_x, int lenses_y, int rx, int ry, double distance_m = 2.0);

// A fronto-parallel rectangle at depth z, n_x x n_y grid points spanning [x0, x1] x [y0, y1],
// radius 0.8 spacing, colour from colour_at(i, j) or a checker pattern.
PointCloud plane(double x0, double x1, double y0, double y1, double z, int n_x, int n_y, bool checker = true);

// One frame through the frame renderer, its views kept.
struct RenderedFrame {
  ViewSet views;
  Image<Rgba8> eia;
  std::optional<HoleStats> holes;
};
RenderedFrame copy_frame(const FrameRenderer& r);
// The first frame of cloud by method m at supersample S, every point (no level of detail).
RenderedFrame render_frame(const PointCloud& cloud, const Display& d, Method m = Method::Mvr, int supersample = 4);
// Every view of the grid splatted by MVR from a prepared point selection.
ViewSet mvr_views(const ViewPoints& points, const Display& d);

// A file's bytes (empty when it cannot be read).
std::vector<char> read_bytes(const std::string& path);
// A fresh directory of this process under the system's temp directory: px_<name>_<pid>.
std::string scratch_dir(const std::string& name);
// What a shell command writes on stdout (its stderr too where it says 2>&1); "popen failed"
// when it cannot start.
std::string command_output(const std::string& command);

// Concatenates b onto a (both in the same frame, origin 0).
void append(PointCloud& a, const PointCloud& b);

// gtest expectations that b is a, exactly: origin, positions, colours and radii.
void expect_same_cloud(const PointCloud& a, const PointCloud& b);
// The same for every column a LAS or LAZ reader fills (floats bit for bit): origin,
// positions, intensity, the LiDAR columns, 16- and 8-bit colour, quantization, up axis.
void expect_same_lidar_cloud(const PointCloud& a, const PointCloud& b);

}  // namespace px::test
