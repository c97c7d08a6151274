// Frames rendered live for a window (no GL needed): the newest frame is what the stream
// renders, the pose moves the cloud, and a colour key reloads the source.
#include "window/live_renderer.h"

#include <chrono>
#include <filesystem>
#include <thread>

#include <gtest/gtest.h>
#include <unistd.h>

#include "io/cloud_io.h"
#include "support/fixtures.h"

namespace px {
namespace {

// Waits (at most 60 s) for a frame newer than `after`, and returns it.
LiveFrame wait_for(const LiveRenderer& live, std::size_t after) {
  LiveFrame f;
  f.serial = after;
  const auto t0 = std::chrono::steady_clock::now();
  while (!live.newest(f) && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  return f;
}

RenderSettings mdibr() {
  RenderSettings s;
  s.method = Method::Mdibr;
  return s;
}

TEST(LiveRenderer, RendersWhatTheFrameRendererRendersAndStops) {
  const Display d = test::small_display(24, 14, 5, 5);
  auto source = open_frame_source("", 20000).value();
  LiveRenderer live(*source, d, FitMode::Auto, mdibr(), 3);
  while (!live.finished()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  LiveFrame last = wait_for(live, 0);
  ASSERT_EQ(last.serial, 3u);
  ASSERT_TRUE(live.error().ok());
  // The same three frames through a FramePlacer and a FrameRenderer directly.
  auto again = open_frame_source("", 20000).value();
  FramePlacer placer(*again, d, FitMode::Auto);
  FrameRenderer r(d, mdibr());
  for (std::size_t f = 0; f < 3; ++f) {
    PlacedFrame* p = placer.frame(f).value();
    r.render(*p->cloud, p->changed);
  }
  EXPECT_EQ(last.eia.data, r.eia().data);
  EXPECT_EQ(last.references.size(), 4u);
}

// The backend factory runs on the renderer's thread for every new stream: its error stops the
// renderer with that error, and a factory that gives the CPU renders as without one.
TEST(LiveRenderer, ABackendFactorysErrorStopsItAndTheCpuRendersAsWithout) {
  const Display d = test::small_display(24, 14, 5, 5);
  auto source = open_frame_source("", 20000).value();
  std::thread::id made_on;
  LiveRenderer failing(*source, d, FitMode::Auto, mdibr(), 3, [&](const RenderSettings& s) -> StatusOr<std::unique_ptr<FrameBackend>> {
    made_on = std::this_thread::get_id();
    return Status::error(std::string("no backend for ") + method_name(s.method));
  });
  while (!failing.finished()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_EQ(failing.error().message(), "no backend for mdibr");
  EXPECT_NE(made_on, std::this_thread::get_id());
  EXPECT_NE(made_on, std::thread::id());
  LiveFrame none;
  EXPECT_FALSE(failing.newest(none));

  auto again = open_frame_source("", 20000).value();
  int made = 0;
  LiveRenderer cpu(*again, d, FitMode::Auto, mdibr(), 2, [&](const RenderSettings&) -> StatusOr<std::unique_ptr<FrameBackend>> {
    ++made;
    return std::unique_ptr<FrameBackend>();
  });
  while (!cpu.finished()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_TRUE(cpu.error().ok());
  EXPECT_EQ(made, 1);  // once per stream, not per frame
  auto plain_source = open_frame_source("", 20000).value();
  LiveRenderer plain(*plain_source, d, FitMode::Auto, mdibr(), 2);
  while (!plain.finished()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_EQ(wait_for(cpu, 0).eia.data, wait_for(plain, 0).eia.data);
}

TEST(LiveRenderer, APoseMovesTheCloudAndAColourKeyReloadsTheSource) {
  const Display d = test::small_display(24, 14, 5, 5);
  const std::string file = (std::filesystem::temp_directory_path() / ("px_live_" + std::to_string(::getpid()) + ".ply")).string();
  PointCloud c = test::plane(-0.02, 0.02, -0.01, 0.01, 0.0, 60, 30);
  for (std::size_t i = 0; i < c.size(); ++i) c.z[i] = 0.004f * std::sin(200.0f * c.x[i]);  // relief to shade
  c.color.clear();  // no colour in the file: auto colours by elevation
  ASSERT_TRUE(write_cloud(file, c).ok());
  auto source = open_frame_source(file).value();
  LiveRenderer live(*source, d, FitMode::Auto, mdibr());
  const LiveFrame first = wait_for(live, 0);
  ViewPose turned;
  turned.yaw_deg = 30;
  live.set_pose(turned);
  LiveFrame moved = wait_for(live, first.serial);
  moved = wait_for(live, moved.serial);  // certainly rendered with the pose
  EXPECT_NE(moved.eia.data, first.eia.data);
  live.set_pose(ViewPose{});
  live.set_color_mode(ColorMode::Normal);
  LiveFrame normal = wait_for(live, moved.serial);
  normal = wait_for(live, normal.serial);
  EXPECT_EQ(live.color_mode(), ColorMode::Normal);
  EXPECT_NE(normal.eia.data, first.eia.data);
  // rgb: the file has no colour; the last colouring stays, and the renderer says why.
  live.set_color_mode(ColorMode::Rgb);
  std::string notice;
  const auto t0 = std::chrono::steady_clock::now();
  while (notice.empty() && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60)) {
    notice = live.take_notice();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_NE(notice.find("colour stays normal"), std::string::npos) << notice;
  EXPECT_EQ(live.color_mode(), ColorMode::Normal);
  EXPECT_TRUE(live.error().ok());
  live.stop();
  std::filesystem::remove(file);
}

TEST(LiveRenderer, ApplyPoseTurnsAboutTheCentreAndScalesSplats) {
  PointCloud c = test::plane(-0.02, 0.02, -0.01, 0.01, 0.0, 5, 3);
  PointCloud out;
  ViewPose p;
  p.yaw_deg = 90;
  p.offset = {0.0, 0.0, 0.01};
  p.splat_scale = 2.0;
  apply_pose(c, p, out);
  // x -> -z about the centre (0, 0, 0), then 1 cm towards the viewer.
  EXPECT_NEAR(out.z[0], -c.x[0] + 0.01f, 1e-6f);
  EXPECT_NEAR(out.x[0], 0.0f, 1e-6f);
  EXPECT_EQ(out.y[0], c.y[0]);
  EXPECT_EQ(out.radius[0], 2.0f * c.radius[0]);
}

}  // namespace
}  // namespace px
