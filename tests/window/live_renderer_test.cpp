// Frames rendered live for a window (no GL needed): the newest frame is what the stream
// renders, the pose moves the camera, a colour key reloads the source, and the settings keys
// (M, [ and ]) start a new stream.
#include "window/live_renderer.h"

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <limits>
#include <mutex>
#include <optional>
#include <random>
#include <thread>
#include <vector>

#include <GLFW/glfw3.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "io/cloud_io.h"
#include "io/copc_writer.h"
#include "lod/lod_view.h"
#include "source/copc_levels.h"
#include "source/copc_loader.h"
#include "support/fixtures.h"
#include "window/keys.h"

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
  LiveRenderer failing(*source, d, FitMode::Auto, mdibr(), 3,
                       [&](const RenderSettings& s) -> StatusOr<std::unique_ptr<FrameBackend>> {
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
  // The pose moved the camera, not the points: the still file's level of detail was built once.
  ASSERT_GT(first.report.stages.ms("lod"), 0.0);
  EXPECT_EQ(moved.report.stages.ms("lod"), 0.0);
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

// The default scene of 20,000 points, each frame loaded only once the test allows it. When
// load(f) is waiting, the renderer has taken its settings for frame f: a setting changed then
// reaches frame f + 1 on, so the test knows which frames each setting rendered.
class SteppedScene final : public FrameSource {
 public:
  SteppedScene() : FrameSource(ColorPolicy{}), scene_(open_frame_source("", 20000).value()) {}
  std::size_t frame_count() const override { return 0; }
  bool animated() const override { return true; }
  std::string describe() const override { return "the default scene, stepped"; }
  StatusOr<PointCloud> load(std::size_t f, StageTimer& timer) override {
    {
      std::unique_lock lock(mutex_);
      waiting_ = f;
      changed_.notify_all();
      changed_.wait(lock, [&] { return f < allowed_; });
      waiting_.reset();
    }
    return scene_->load(f, timer);
  }
  void recycle(PointCloud&& spent) override { scene_->recycle(std::move(spent)); }
  // Waits (at most 60 s) until load(f) waits; true if it does.
  bool wait_asked(std::size_t f) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, std::chrono::seconds(60), [&] { return waiting_ == f; });
  }
  void allow(std::size_t f) {  // frames up to f
    std::lock_guard lock(mutex_);
    allowed_ = std::max(allowed_, f + 1);
    changed_.notify_all();
  }

 private:
  std::unique_ptr<FrameSource> scene_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::optional<std::size_t> waiting_;
  std::size_t allowed_ = 0;
};

// The EIAs of frames first..last of the default scene (20,000 points) by one FrameRenderer
// made with settings at frame first, as the live renderer renders a stream.
std::vector<std::vector<Rgba8>> rendered(const Display& d, const RenderSettings& settings, std::size_t first, std::size_t last) {
  auto source = open_frame_source("", 20000).value();
  FramePlacer placer(*source, d, FitMode::Auto);
  FrameRenderer r(d, settings);
  std::vector<std::vector<Rgba8>> out;
  for (std::size_t f = first; f <= last; ++f) {
    PlacedFrame* p = placer.frame(f).value();
    r.render(*p->cloud, p->changed);
    out.push_back(r.eia().data);
  }
  return out;
}

TEST(LiveRenderer, TheSettingsKeysStartANewStreamFromTheNextFrame) {
  const Display d = test::small_display(24, 14, 5, 5);
  SteppedScene source;
  LiveRenderer live(source, d, FitMode::Auto, mdibr(), 8);
  struct OpenOnExit {  // before live's destructor joins its thread, whatever failed
    SteppedScene& s;
    ~OpenOnExit() { s.allow(std::numeric_limits<std::size_t>::max() - 1); }
  } open{source};
  std::vector<LiveFrame> frames;  // frames[f]: frame f
  const auto step = [&](std::size_t f) {
    source.allow(f);
    frames.push_back(wait_for(live, f));
    return frames.back().serial == f + 1;
  };
  const auto key = [&](int k) {  // what the window's key does
    const std::optional<RenderSettings> s = settings_after_key(live.settings(), k);
    ASSERT_TRUE(s.has_value());
    live.set_settings(*s);
  };
  ASSERT_TRUE(step(0) && step(1));
  ASSERT_TRUE(source.wait_asked(2));
  key(GLFW_KEY_M);  // mdibr -> mdibr-noholes, from frame 3
  ASSERT_TRUE(step(2) && step(3) && step(4));
  ASSERT_TRUE(source.wait_asked(5));
  key(GLFW_KEY_RIGHT_BRACKET);  // the tolerance doubled, from frame 6
  ASSERT_TRUE(step(5) && step(6) && step(7));
  live.stop();
  ASSERT_TRUE(live.error().ok()) << live.error().message();

  RenderSettings noholes = mdibr();
  noholes.method = Method::MdibrNoHoles;
  RenderSettings coarser = noholes;
  coarser.lod.view.tolerance_px = 2 * mdibr().lod.view.tolerance_px;
  EXPECT_EQ(live.settings().method, Method::MdibrNoHoles);
  EXPECT_EQ(live.settings().lod.view.tolerance_px, coarser.lod.view.tolerance_px);
  // Frames 0-2: the first stream; 3-5: a renderer made at frame 3 with the new method; 6-7:
  // one made at frame 6 with the new tolerance.
  const std::vector<std::vector<Rgba8>> first = rendered(d, mdibr(), 0, 2), second = rendered(d, noholes, 3, 5),
                                        third = rendered(d, coarser, 6, 7);
  for (std::size_t f = 0; f < 8; ++f) {
    const std::vector<Rgba8>& want = f < 3 ? first[f] : f < 6 ? second[f - 3] : third[f - 6];
    EXPECT_TRUE(frames[f].eia.data == want) << "frame " << f;  // (not EXPECT_EQ: it would print every pixel)
    EXPECT_EQ(frames[f].method, f < 3 ? Method::Mdibr : Method::MdibrNoHoles) << "frame " << f;
  }
  // Each change shows: the old settings would have rendered other frames.
  EXPECT_FALSE(rendered(d, mdibr(), 0, 3).back() == frames[3].eia.data);
  EXPECT_FALSE(rendered(d, noholes, 3, 6).back() == frames[6].eia.data);
}

TEST(LiveRenderer, SettingsKeysCycleTheMethodAndScaleTheTolerance) {
  RenderSettings s;
  s.lod.enabled = false;
  s.lod.view.tolerance_px = 0.5;
  std::vector<Method> seen;
  for (std::size_t i = 0; i < std::size(kMethods); ++i) {
    s = settings_after_key(s, GLFW_KEY_M).value();
    seen.push_back(s.method);
  }
  EXPECT_EQ(seen, (std::vector<Method>{Method::Mdibr, Method::MdibrNoHoles, Method::Dibr, Method::MdibrPaper, Method::Prr,
                                       Method::Mvr}));
  EXPECT_FALSE(s.lod.enabled);  // M leaves the level of detail alone
  s = settings_after_key(s, GLFW_KEY_RIGHT_BRACKET).value();
  EXPECT_TRUE(s.lod.enabled);  // [ and ] turn it on
  EXPECT_EQ(s.lod.view.tolerance_px, 1.0);
  s = settings_after_key(settings_after_key(s, GLFW_KEY_LEFT_BRACKET).value(), GLFW_KEY_LEFT_BRACKET).value();
  EXPECT_EQ(s.lod.view.tolerance_px, 0.25);
  EXPECT_EQ(s.method, Method::Mvr);
  for (int i = 0; i < 20; ++i) s = settings_after_key(s, GLFW_KEY_LEFT_BRACKET).value();
  EXPECT_EQ(s.lod.view.tolerance_px, 1.0 / 64);
  for (int i = 0; i < 20; ++i) s = settings_after_key(s, GLFW_KEY_RIGHT_BRACKET).value();
  EXPECT_EQ(s.lod.view.tolerance_px, 64.0);
  for (const int other : {GLFW_KEY_C, GLFW_KEY_1, GLFW_KEY_R, GLFW_KEY_EQUAL})
    EXPECT_FALSE(settings_after_key(s, other).has_value()) << other;
}

TEST(LiveRenderer, APoseTurnsAboutTheCentreThenMovesAndScalesSplats) {
  const std::array<double, 3> centre{0.01, 0.0, 0.0};
  ViewPose p;
  p.yaw_deg = 90;
  p.offset = {0.0, 0.0, 0.01};
  p.splat_scale = 2.0;
  const PointPose yaw = point_pose(p, centre);
  // 1 cm right of the centre: x -> -z about the centre, then 1 cm towards the viewer.
  const std::array<double, 3> a = yaw.apply(0.02, 0.005, 0.0);
  EXPECT_NEAR(a[0], 0.01, 1e-12);
  EXPECT_NEAR(a[1], 0.005, 1e-12);
  EXPECT_NEAR(a[2], 0.0, 1e-12);
  EXPECT_EQ(yaw.splat_scale, 2.0);
  // Pitch tips the top towards the viewer: y -> z about the centre.
  ViewPose tip;
  tip.pitch_deg = 90;
  const std::array<double, 3> b = point_pose(tip, centre).apply(0.01, 0.01, 0.0);
  EXPECT_NEAR(b[0], 0.01, 1e-12);
  EXPECT_NEAR(b[1], 0.0, 1e-12);
  EXPECT_NEAR(b[2], 0.01, 1e-12);
  EXPECT_TRUE(point_pose(ViewPose{}, centre).identity());  // the unposed frames' pixels, exactly
}

// A still cloud completed and placed as a file's (FrameSource::complete, placed by the given
// bounds): a COPC set read by the rule under a pose that render has no option for.
class CloudSource final : public FrameSource {
 public:
  CloudSource(PointCloud cloud, std::pair<std::array<double, 3>, std::array<double, 3>> bounds)
      : FrameSource(ColorPolicy{}), cloud_(std::move(cloud)), bounds_(bounds) {}
  std::size_t frame_count() const override { return 0; }
  bool animated() const override { return false; }
  std::string describe() const override { return "a COPC set"; }
  StatusOr<PointCloud> load(std::size_t, StageTimer& timer) override {
    PointCloud c = cloud_;
    PX_RETURN_IF_ERROR(complete(c, "a COPC set", timer));
    return c;
  }
  std::optional<std::pair<std::array<double, 3>, std::array<double, 3>>> placement_bounds() const override { return bounds_; }

 private:
  PointCloud cloud_;
  std::pair<std::array<double, 3>, std::array<double, 3>> bounds_;
};

// A terrain of 250,000 points, 200 x 150 m, as our writer makes COPC files of many nodes.
std::string terrain_copc(const std::string& dir) {
  PointCloud c;
  c.origin = {523000.0, 4180000.0, 80.0};
  c.quantization = Quantization{{0.001, 0.001, 0.001}, c.origin};
  c.up = Axis::Z;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int i = 0; i < 250000; ++i) {
    const float x = 200.0f * u(rng), y = 150.0f * u(rng);
    c.push(x, y, 6.0f * std::sin(x * 0.05f) * std::cos(y * 0.07f));
    c.intensity.push_back(float(std::uint16_t(rng())));
  }
  CopcWriteOptions wo;
  wo.leaf_points = 4096;
  const std::string path = dir + "/terrain.copc.laz";
  EXPECT_TRUE(write_copc(path, c, wo).ok());
  return path;
}

// The COPC tests' start: the terrain above written into a scratch folder (removed at the
// end), a display of 3 x 3 views, MVR with the level of detail at tolerance tol (0.25: the
// root's grid 0.4 view pixels apart, level 1's 0.2, so levels 0 and 1 at the identity pose,
// level 2 nearer), the points placed with --radii auto as view places them, and open(): the
// file's loader at the same tolerance, as the window's source.
struct CopcLive {
  double tol = 0.25;
  std::string dir, path;
  Display d = test::small_display(64, 36, 3, 3);
  RenderSettings s;
  PlacerSettings ps{FitMode::Auto, std::nullopt, tol, std::nullopt, std::nullopt};
  std::unique_ptr<CopcLiveSource> source;

  explicit CopcLive(const std::string& name) : dir(test::scratch_dir(name)), path(terrain_copc(dir)) {
    s.method = Method::Mvr;
    s.lod = lod_policy(LodSelection{tol, 0}, std::nullopt, false);
  }
  ~CopcLive() {
    source.reset();  // (its loader's thread first)
    std::filesystem::remove_all(dir);
  }
  ::testing::AssertionResult open() {
    CopcLoaderOptions o;
    o.tolerance_px = tol;
    StatusOr<std::unique_ptr<CopcLoader>> loader = CopcLoader::open(path, d, o);
    if (!loader.ok() || !loader.value()) return ::testing::AssertionFailure() << path << ": " << loader.status().message();
    source = std::make_unique<CopcLiveSource>(std::move(loader).value(), ColorPolicy{});
    return ::testing::AssertionSuccess();
  }
};

// A COPC file in the window (view --input F.copc.laz): the first frame is render's picture of
// it; zoomed in, the loader's finer nodes are swapped in while frames go on, and the frame
// after is the picture of those nodes, read by copc_view.h's rule under that pose, placed,
// given radii and a level of detail as render gives them, seen under the pose.
TEST(LiveRenderer, ACopcFileLoadsFinerNodesAsThePoseZoomsInAndRendersThemAsRenderWould) {
  CopcLive c("live_copc");
  ASSERT_TRUE(c.open());
  auto& [tol, dir, path, d, s, ps, source_ptr] = c;
  CopcLiveSource& source = *source_ptr;
  LiveRenderer live(source, d, ps, s);
  const LiveFrame first = wait_for(live, 0);
  ASSERT_EQ(first.serial, 1u);
  ASSERT_TRUE(first.copc);

  // render's picture: the file read for what the display shows (FrameSource::show_on).
  std::unique_ptr<FrameSource> file = open_frame_source(path).value();
  PlacerSettings rps = ps;
  rps.show_tolerance_px = tol;
  FramePlacer placer(*file, d, rps);
  FrameRenderer r(d, s);
  PlacedFrame* p = placer.frame(0).value();
  r.render(*p->cloud, true);
  EXPECT_EQ(first.copc->nodes_read, file->copc_read()->nodes_read);
  EXPECT_EQ(first.eia.data, r.eia().data) << "the first frame is render's";

  // Nearer the viewer: finer nodes.
  ViewPose pose;
  pose.offset[2] = 0.4 * d.viewing_distance_m;
  live.set_pose(pose);
  LiveFrame f = first;
  const auto t0 = std::chrono::steady_clock::now();
  while (f.copc->nodes_read == first.copc->nodes_read && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    f = wait_for(live, f.serial);
  ASSERT_GT(f.copc->nodes_read, first.copc->nodes_read);
  EXPECT_GT(f.copc->points_read, first.copc->points_read);
  ASSERT_TRUE(source.loaded());
  // The same nodes by the rule under the posed camera, turned about the file's centre.
  const CopcLoader& l = source.loader();
  const auto [lo, hi] = l.placement_bounds();
  std::array<double, 3> centre{};
  for (std::size_t k = 0; k < 3; ++k) centre[k] = (0.5 * (lo[k] + hi[k]) - l.placement().centre[k]) * l.placement().scale;
  const PointPose posed = point_pose(pose, centre);
  const std::vector<char> bytes = test::read_bytes(path);
  CopcReader reader = CopcReader::open(bytes, path).value();
  std::vector<CopcNode> nodes;
  const std::vector<CopcShownNode> shown = select_copc_shown(reader, d, l.placement(), Axis::Z, tol, posed).value();
  for (const CopcShownNode& n : shown) nodes.push_back(n.node);
  EXPECT_EQ(nodes.size(), f.copc->nodes_read);
  CloudSource set(reader.read(nodes).value(), l.placement_bounds());
  FramePlacer set_placer(set, d, ps);
  FrameRenderer r2(d, s);
  r2.render(*set_placer.frame(0).value()->cloud, true, nullptr, posed);
  EXPECT_EQ(f.eia.data, r2.eia().data) << "the frame after the load is render's picture of those nodes under the pose";
  live.stop();
  EXPECT_TRUE(live.error().ok());
}

// The frame that takes a new set only swaps it in: the loader's thread has placed it and
// made its radii and level of detail (PlacerSettings::lod, FrameSource::prepare_ahead), and it
// renders as the same nodes placed and built on the frame's thread do, byte for byte.
TEST(LiveRenderer, ACopcSetIsMadeReadyOnTheLoadersThreadAndTheFrameOnlySwapsItIn) {
  CopcLive c("live_copc_ready");
  ASSERT_TRUE(c.open());
  auto& [tol, dir, path, d, s, ps, source_ptr] = c;
  CopcLiveSource& source = *source_ptr;
  const PlacerSettings plain = ps;  // --radii auto
  ps.lod = s.lod;
  FramePlacer placer(source, d, ps);
  FrameRenderer r(d, s);
  const PlacedFrame* p = placer.frame(0).value();
  EXPECT_EQ(p->lod, nullptr) << "the first set: loaded and built by the frame, as render builds it";
  r.render(*p->cloud, true);
  // Nearer: the loader reads the finer nodes and makes them ready.
  const PointPose posed = point_pose(ViewPose{0, 0, {0, 0, 0.4 * d.viewing_distance_m}, 1.0}, {0, 0, 0});
  placer.posed(posed);
  ASSERT_TRUE(source.loader().wait_idle(120));
  ASSERT_TRUE(source.updated());
  const std::shared_ptr<const CopcSet> set = source.loader().newest();
  ASSERT_TRUE(set->ready) << "the set made ready on the loader's thread";
  ASSERT_TRUE(set->ready->lod);
  EXPECT_GT(set->ready->stages.ms("lod"), 0.0);
  p = placer.frame(1).value();
  EXPECT_TRUE(p->changed);
  EXPECT_EQ(p->lod, &*set->ready->lod) << "the loader's level of detail, handed over built";
  EXPECT_EQ(p->cloud, &set->ready->cloud);
  ASSERT_EQ(p->stages.stages().size(), 1u) << "the swap frame only swaps: no load, fit, radii";
  EXPECT_EQ(p->stages.stages()[0].first, "swap");
  EXPECT_FALSE(source.updated());
  EXPECT_EQ(source.copc_read()->nodes_read, set->keys.size());
  const FrameReport& rep = r.render(*p->lod, p->cloud->size(), &p->stages, posed);
  for (const auto& [name, ms] : rep.stages.stages()) EXPECT_NE(name, "lod") << "no level of detail built by the frame";
  // The same nodes placed, given radii and a level of detail here.
  CloudSource same(set->cloud, source.loader().placement_bounds());
  FramePlacer same_placer(same, d, plain);
  FrameRenderer r2(d, s);
  r2.render(*same_placer.frame(0).value()->cloud, true, nullptr, posed);
  EXPECT_EQ(r.eia().data, r2.eia().data) << "the swapped-in set's picture is render's of those nodes";
  // The next frame keeps it.
  p = placer.frame(2).value();
  EXPECT_FALSE(p->changed);
  EXPECT_EQ(p->lod, &*set->ready->lod);
}

// With the levels made from the nodes (--copc-levels file, or auto where the points get k-NN
// radii), the window makes them as render does: the first set's by the placer, each later
// set's on the loader's thread from that set's nodes (no build on either), the levels those
// nodes make placed where the frame places them.
TEST(LiveRenderer, ACopcSetsLevelsAreMadeFromItsNodesAsRenderMakesThem) {
  CopcLive c("live_copc_levels");
  ASSERT_TRUE(c.open());
  auto& [tol, dir, path, d, s, ps, source_ptr] = c;
  CopcLiveSource& source = *source_ptr;
  ps.lod = s.lod;
  ps.copc_levels = CopcLevelsUse::File;
  FramePlacer placer(source, d, ps);
  const PlacedFrame* p = placer.frame(0).value();
  ASSERT_NE(p->lod, nullptr) << "the first set's levels, made by the placer from its nodes";
  ASSERT_NE(source.copc_nodes(), nullptr);
  const auto levels_equal = [](const Lod& a, const Lod& b) {
    if (a.levels.size() != b.levels.size() || a.chunk_count() != b.chunk_count()) return false;
    for (std::size_t l = 0; l < a.levels.size(); ++l)
      if (a.levels[l].points.x != b.levels[l].points.x || a.levels[l].points.radius != b.levels[l].points.radius ||
          a.levels[l].chunk_begin != b.levels[l].chunk_begin)
        return false;
    return true;
  };
  const StatusOr<Lod> first = lod_from_copc(*p->cloud, *source.copc_nodes(), placer.placement());
  ASSERT_TRUE(first.ok()) << first.status().message();
  EXPECT_TRUE(levels_equal(*p->lod, first.value()));
  const std::size_t first_nodes = source.copc_nodes()->nodes.size();
  // Nearer: finer nodes, made ready with their levels on the loader's thread.
  placer.posed(point_pose(ViewPose{0, 0, {0, 0, 0.4 * d.viewing_distance_m}, 1.0}, {0, 0, 0}));
  ASSERT_TRUE(source.loader().wait_idle(120));
  const std::shared_ptr<const CopcSet> set = source.loader().newest();
  ASSERT_TRUE(set->ready && set->ready->lod);
  ASSERT_EQ(set->read.nodes.size(), set->keys.size());
  const StatusOr<Lod> want = lod_from_copc(set->ready->cloud, set->read, placer.placement());
  ASSERT_TRUE(want.ok()) << want.status().message();
  EXPECT_TRUE(levels_equal(*set->ready->lod, want.value())) << "the ready set's levels: its nodes', not a build";
  EXPECT_GT(set->read.nodes.size(), first_nodes) << "the finer nodes read";
  const Lod built = build_lod(set->ready->cloud, lod_build_options(set->ready->cloud, d, s.lod));
  EXPECT_FALSE(levels_equal(*set->ready->lod, built)) << "(the check above tells the two apart)";
  p = placer.frame(1).value();
  EXPECT_EQ(p->lod, &*set->ready->lod);
}

// The [ and ] keys in the window: the loader follows the renderer's tolerance, so a finer one
// reads the finer nodes copc_view.h's rule chooses at it and a coarser the coarser (before,
// the loader kept the tolerance it started with).
TEST(LiveRenderer, TheToleranceKeysChangeTheCopcNodesRead) {
  CopcLive c("live_copc_keys");
  ASSERT_TRUE(c.open());
  auto& [tol, dir, path, d, s, ps, source_ptr] = c;
  CopcLiveSource& source = *source_ptr;
  LiveRenderer live(source, d, ps, s);
  const LiveFrame first = wait_for(live, 0);
  ASSERT_TRUE(first.copc);
  const std::vector<char> bytes = test::read_bytes(path);
  CopcReader reader = CopcReader::open(bytes, path).value();
  const auto rule = [&](double t) {
    return select_copc_shown(reader, d, source.loader().placement(), Axis::Z, t, PointPose{}).value().size();
  };
  ASSERT_EQ(first.copc->nodes_read, rule(tol));
  // Frames until the nodes read differ from `from` (60 s at most).
  const auto until_changed = [&](const LiveFrame& from) {
    LiveFrame f = from;
    const auto t0 = std::chrono::steady_clock::now();
    while (f.copc->nodes_read == from.copc->nodes_read && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
      f = wait_for(live, f.serial);
    return f;
  };
  live.set_settings(settings_after_key(live.settings(), GLFW_KEY_LEFT_BRACKET).value());  // [: 0.125
  const LiveFrame finer = until_changed(first);
  EXPECT_EQ(finer.copc->nodes_read, rule(tol / 2));
  EXPECT_GT(finer.copc->nodes_read, first.copc->nodes_read);
  live.set_settings(
      settings_after_key(settings_after_key(live.settings(), GLFW_KEY_RIGHT_BRACKET).value(), GLFW_KEY_RIGHT_BRACKET).value());
  const LiveFrame coarser = until_changed(finer);  // ] ]: 0.5
  EXPECT_EQ(coarser.copc->nodes_read, rule(tol * 2));
  EXPECT_LT(coarser.copc->nodes_read, first.copc->nodes_read);
  live.stop();
  EXPECT_TRUE(live.error().ok());
}

}  // namespace
}  // namespace px
