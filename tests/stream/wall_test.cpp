// A wall of panels on one stream (docs/streaming.md "A wall of panels"): each panel drops the
// version 3 chunks that no view of its tile can show (stream/chunk_cull.h), and renders what
// it renders without dropping them. Real ZeroMQ on loopback, real zstd, the real renderer.
#include <algorithm>
#include <atomic>
#include <thread>

#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "render/frame_renderer.h"
#include "render/method.h"
#include "scene/scene.h"
#include "source/frame_source.h"
#include "stream/chunk_cull.h"
#include "stream/frame_codec.h"
#include "stream/loopback.h"
#include "stream/stream_source.h"
#include "support/fixtures.h"

namespace px {
namespace {

using namespace loopback;
using namespace std::chrono_literals;

// The wall: two small panels side by side (24 x 14 lenses of 5 x 5 views each, 0.1 m wide).
Display wall_display() {
  Display d = test::small_display(2 * 24, 14, 5, 5);
  d.panel_width_m = 0.2;
  return d;
}
Display tile_display(int at) {
  Display d = test::small_display(24, 14, 5, 5);
  d.tile = {2, 1, at, 0};
  return d;
}

// A chunk's header with this box (display metres, origin 0) and reach, in a frame of these bounds.
FrameHeader chunk_at(const Bounds& frame, const Bounds& box, float reach) {
  FrameHeader h;
  h.version = kChunkVersion;
  h.bounds = frame;
  h.chunk_bounds = box;
  h.chunk_reach = reach;
  return h;
}

Bounds box(float x0, float x1, float y0, float y1, float z0, float z1) {
  Bounds b;
  b.min = {x0, y0, z0};
  b.max = {x1, y1, z1};
  return b;
}

// A box on the ZPP (q = 0: the same place in every view) is kept by the tile it lies in and
// dropped by the other, unless its reach (a splat's radius) or the guard band (for a warping
// method's references) takes it across;
// a box behind every camera is dropped, a chunk without a box (version 2) never.
TEST(ChunkCuller, KeepsWhatSomeViewOfItsTileCanShow) {
  const Bounds frame = box(-0.1f, 0.1f, -0.03f, 0.03f, -0.05f, 0.05f);
  const Placement none;  // display metres as they are
  const ChunkCuller left(tile_display(0), none), right(tile_display(1), none);
  const FrameHeader on_left = chunk_at(frame, box(-0.08f, -0.06f, -0.01f, 0.01f, 0, 0), 0.0005f);
  EXPECT_TRUE(left.keep(on_left));
  EXPECT_FALSE(right.keep(on_left));
  const FrameHeader on_right = chunk_at(frame, box(0.06f, 0.08f, -0.01f, 0.01f, 0, 0), 0.0005f);
  EXPECT_FALSE(left.keep(on_right));
  EXPECT_TRUE(right.keep(on_right));
  // Just inside the left tile's edge (x = 0): both keep it (the right tile's guard band).
  EXPECT_TRUE(right.keep(chunk_at(frame, box(-0.002f, -0.001f, 0, 0.001f, 0, 0), 0.0001f)));
  // 2.4 to 2.9 view pixels left of the right tile: within the guard band of MDIBR's references
  // (6 pixels: the frame's depth of 5 cm across the grid), beyond MVR's views.
  const FrameHeader near_edge = chunk_at(frame, box(-0.012f, -0.010f, 0, 0.001f, 0, 0), 0.0001f);
  EXPECT_TRUE(right.keep(near_edge));
  EXPECT_FALSE(ChunkCuller(tile_display(1), none, /*guard_band=*/false).keep(near_edge));
  // Out of the right tile's reach, but a splat as wide as the tile reaches it.
  const FrameHeader wide = chunk_at(frame, box(-0.08f, -0.06f, -0.01f, 0.01f, 0, 0), 0.05f);
  EXPECT_TRUE(right.keep(wide));
  // Above the wall (the tiles are 0.1 x 0.058 m): no view of either shows it.
  const FrameHeader above = chunk_at(frame, box(-0.08f, 0.08f, 0.08f, 0.09f, 0, 0), 0.0005f);
  EXPECT_FALSE(left.keep(above));
  EXPECT_FALSE(right.keep(above));
  // Deep behind the ZPP, the views' slopes spread a box across them: the left half's far
  // chunk shows in the right tile's views that look left.
  EXPECT_TRUE(right.keep(chunk_at(frame, box(-0.03f, -0.02f, -0.01f, 0.01f, -1.5f, -1.4f), 0.0005f)));
  FrameHeader v2 = on_left;
  v2.version = kChunkVersion2;
  EXPECT_TRUE(right.keep(v2)) << "no box: decoded";
  // Behind the cameras (D = 2 m).
  EXPECT_FALSE(left.keep(chunk_at(frame, box(-0.08f, -0.06f, -0.01f, 0.01f, 2.5f, 3.0f), 0.0005f)));
}

// One `serve` and four panels on loopback: the wall's two tiles, each twice (dropping the
// chunks outside its tile's views, and decoding every chunk). The scene spans the wall; the
// frames are the same points every time (a still scene re-sent), so every panel renders the
// same frame whichever it gets. Each dropping panel skips chunks and renders its tile's EIA
// as the panel that decodes every chunk does.
TEST(WallStream, EachPanelDropsChunksOutsideItsTileAndRendersTheSame) {
  const Display wall = wall_display();
  // A scene as wide as the wall: a backdrop, a strip before it and a post in front, placed on
  // the wall as serve --display wall places it.
  PointCloud frame = test::plane(-1.0, 1.0, -0.3, 0.3, -0.2, 240, 72);
  test::append(frame, test::plane(-0.9, 0.9, -0.1, 0.05, 0.1, 200, 18, false));
  test::append(frame, test::plane(0.3, 0.4, -0.25, 0.25, 0.25, 12, 60, false));
  frame.has_file_color = true;
  fit_to_display(frame, wall, FitMode::Auto);
  FrameEncoding e;
  e.chunk_points = 1000;  // many chunks: about 25
  const FrameChunks chunks = split_frame(frame, e.chunk_points);
  ASSERT_GE(chunks.size(), 16u);
  std::unique_ptr<Publisher> pub = publisher();
  ASSERT_TRUE(pub);
  std::atomic<bool> stop{false};
  std::thread sender([&] {
    for (std::uint64_t s = 0; !stop; ++s) {
      const FrameMessages messages = encode_chunks(chunks, s, e).value();
      for (const std::vector<char>& m : messages) (void)pub->send(m);
      std::this_thread::sleep_for(20ms);
    }
  });
  RenderSettings settings;  // a stream's, as render --connect makes them: MVR, the per-frame level of detail
  settings.lod = lod_policy(LodSelection{}, std::nullopt, true);
  // Per tile: a panel that decodes every chunk (rendering both methods), one dropping for MVR
  // (no guard band) and one for MDIBR (its references' guard band).
  struct Panel {
    int at;
    bool drop;
    Method method;  // dropping for it
    Image<Rgba8> mvr, mdibr;
    StreamStats stats;
    std::size_t points = 0;  // in the frame rendered
  };
  std::vector<Panel> panels;
  for (int at : {0, 1})
    for (const auto& [drop, method] : {std::pair{false, Method::Mvr}, {true, Method::Mvr}, {true, Method::Mdibr}})
      panels.push_back({at, drop, method, {}, {}, {}, 0});
  for (Panel& p : panels) {
    const Display tile = tile_display(p.at);
    StatusOr<std::unique_ptr<StreamSource>> opened = open_stream_source(source_options(pub->endpoint()));
    ASSERT_TRUE(opened.ok()) << opened.status().message();
    StreamSource& source = *opened.value();
    FramePlacer placer(source, tile, FitMode::Auto);
    if (p.drop) source.drop_chunks_outside(tile, FitMode::Auto, warps(p.method));
    // Frames until one decoded with the chunk filter (the first places the stream, whole; a
    // frame begun before the filter was set is decoded whole too) and counted so in the
    // source's stats (a stalled stream's last frame, decoded again by the source with the
    // filter, counts there too: AStalledFramesDropsAreCounted).
    const PointCloud* cloud = nullptr;
    for (std::size_t f = 0; f < 200; ++f) {
      StatusOr<PlacedFrame*> got = placer.frame(f);
      ASSERT_TRUE(got.ok()) << got.status().message();
      cloud = got.value()->cloud;
      if (f >= 2 && (!p.drop || (cloud->size() < frame.size() && source.stats().chunks_skipped > 0))) break;
    }
    for (const Method m : {Method::Mvr, Method::Mdibr}) {
      if (p.drop && m != p.method) continue;
      RenderSettings s = settings;
      s.method = m;
      FrameRenderer renderer(tile, s);
      renderer.render(*cloud);
      (m == Method::Mvr ? p.mvr : p.mdibr) = renderer.eia();
    }
    p.points = cloud->size();
    p.stats = source.stats();
    EXPECT_EQ(source.dropping(), p.drop);
  }
  stop = true;
  sender.join();
  for (const Panel& drop : panels) {
    if (!drop.drop) continue;
    const Panel& all = panels[std::size_t(3 * drop.at)];
    const std::string which = "tile " + std::to_string(drop.at) + " dropping for " + method_name(drop.method);
    EXPECT_GT(drop.stats.chunks_skipped, 0u) << which;
    EXPECT_LT(drop.points, frame.size()) << which << ": the frame rendered was dropped in part";
    EXPECT_GT(drop.points, frame.size() / 4) << which << ": the tile's half of the scene is kept";
    EXPECT_EQ(all.stats.chunks_skipped, 0u) << which;
    EXPECT_EQ(all.points, frame.size()) << which;
    // Frames with chunks dropped count as decoded, complete (chunks_skipped sums over them;
    // `incomplete` counts only a frame the panel joined halfway through, or one ZeroMQ cut).
    EXPECT_GE(drop.stats.decoded, 2u) << which;
    EXPECT_EQ(drop.stats.corrupt, 0u) << which;
    EXPECT_EQ(drop.stats.points_decoded + drop.stats.points_skipped, drop.stats.points) << which;
    // The EIA, byte for byte (measured; the level of detail's grid spans the points it is
    // given, which differ, but its cells here are finer than the points), and the SSIM to
    // say how far when it is not.
    const Image<Rgba8>& a = drop.method == Method::Mvr ? drop.mvr : drop.mdibr;
    const Image<Rgba8>& b = drop.method == Method::Mvr ? all.mvr : all.mdibr;
    ASSERT_EQ(a.data.size(), b.data.size());
    const double s = ssim(luma(a.data), luma(b.data), a.width, a.height);
    EXPECT_TRUE(a.data == b.data) << which << ": SSIM " << s;
    std::printf("%s: %zu of %zu points decoded, %llu chunks skipped of %llu; SSIM %.6f against every chunk's%s\n", which.c_str(),
                drop.points, frame.size(), static_cast<unsigned long long>(drop.stats.chunks_skipped),
                static_cast<unsigned long long>(drop.stats.chunks_skipped + drop.stats.chunks_decoded), s,
                a.data == b.data ? " (byte for byte)" : "");
  }
}

// A panel none of whose views shows the frame (the scene on the wall's far end, placed as
// sent: --fit none) drops every chunk: its frames are empty but complete, and it renders the
// background, as the panel that decodes them all does.
TEST(WallStream, APanelThatShowsNothingDropsEveryChunk) {
  Display tile = test::small_display(24, 14, 5, 5);
  tile.tile = {4, 1, 0, 0};  // the wall spans x in [-0.2, 0.2] m, this tile [-0.2, -0.1]
  PointCloud frame = test::plane(0.12, 0.19, -0.02, 0.02, 0.0, 80, 40);
  const FrameMessages messages = [&] {
    FrameEncoding e;
    e.chunk_points = 500;
    return encode_chunks(split_frame(frame, e.chunk_points), 0, e).value();
  }();
  std::unique_ptr<Publisher> pub = publisher();
  ASSERT_TRUE(pub);
  std::atomic<bool> stop{false};
  std::thread sender([&] {
    for (std::uint64_t s = 0; !stop; ++s) {
      for (std::vector<char> m : messages) {  // the same chunks under a fresh sequence
        for (int i = 0; i < 8; ++i) m[8 + std::size_t(i)] = char(std::uint8_t(s >> (8 * i)));
        const std::span<const char> all(m);
        const std::uint32_t crc = crc32_of(all.subspan(kChunkHeaderBytes), crc32_of(all.first(kChunkHeaderBytes - 4)));
        for (int i = 0; i < 4; ++i) m[kChunkHeaderBytes - 4 + std::size_t(i)] = char(std::uint8_t(crc >> (8 * i)));
        (void)pub->send(m);
      }
      std::this_thread::sleep_for(20ms);
    }
  });
  std::vector<Image<Rgba8>> eias;
  for (const bool drop : {true, false}) {
    StatusOr<std::unique_ptr<StreamSource>> opened = open_stream_source(source_options(pub->endpoint()));
    ASSERT_TRUE(opened.ok()) << opened.status().message();
    StreamSource& source = *opened.value();
    FramePlacer placer(source, tile, FitMode::None);
    if (drop) source.drop_chunks_outside(tile, FitMode::None, false);
    const PointCloud* cloud = nullptr;
    for (std::size_t f = 0; f < 200; ++f) {
      StatusOr<PlacedFrame*> got = placer.frame(f);
      ASSERT_TRUE(got.ok()) << got.status().message();
      cloud = got.value()->cloud;
      if (f >= 2 && (!drop || cloud->size() == 0)) break;
    }
    EXPECT_EQ(cloud->size(), drop ? 0u : frame.size());
    const StreamStats s = source.stats();
    if (drop) {
      EXPECT_GT(s.chunks_skipped, 0u);
      EXPECT_GE(s.decoded, 2u) << "empty frames are decoded frames";
    }
    RenderSettings settings;
    settings.lod = lod_policy(LodSelection{}, std::nullopt, true);
    FrameRenderer renderer(tile, settings);
    renderer.render(*cloud);
    eias.push_back(renderer.eia());
  }
  stop = true;
  sender.join();
  ASSERT_EQ(eias.size(), 2u);
  EXPECT_TRUE(eias[0].data == eias[1].data);
  EXPECT_TRUE(std::all_of(eias[0].data.begin(), eias[0].data.end(), [](Rgba8 c) { return (c & 0xffffff) == 0; }))
      << "the background: nothing of the scene is in this tile's views";
}

// A stall: the source decodes the last good frame again, with its chunk filter, and the
// chunks and points that decode drops or keeps are counted in the source's stats as a
// subscriber's decode counts them (they were not: a panel's report then said fewer chunks
// dropped than it dropped), and the frame's points with them (points_decoded +
// points_skipped == points held only until a stall).
TEST(WallStream, AStalledFramesDropsAreCounted) {
  Display tile = test::small_display(24, 14, 5, 5);
  tile.tile = {4, 1, 0, 0};  // the wall spans x in [-0.2, 0.2] m, this tile [-0.2, -0.1]
  // Half the frame in the tile's views, half on the wall's far end (placed as sent: --fit none).
  PointCloud frame = test::plane(-0.19, -0.12, -0.02, 0.02, 0.0, 80, 40);
  test::append(frame, test::plane(0.12, 0.19, -0.02, 0.02, 0.0, 80, 40));
  FrameEncoding e;
  e.chunk_points = 500;
  const FrameChunks chunks = split_frame(frame, e.chunk_points);
  std::unique_ptr<Publisher> pub = publisher();
  ASSERT_TRUE(pub);
  std::atomic<bool> stop{false};
  std::thread sender([&] {
    for (std::uint64_t s = 0; !stop; ++s) {
      const FrameMessages messages = encode_chunks(chunks, s, e).value();
      for (const std::vector<char>& m : messages) (void)pub->send(m);
      std::this_thread::sleep_for(20ms);
    }
  });
  StatusOr<std::unique_ptr<StreamSource>> opened = open_stream_source(source_options(pub->endpoint()));
  ASSERT_TRUE(opened.ok()) << opened.status().message();
  StreamSource& source = *opened.value();
  source.drop_chunks_outside(tile, FitMode::None, false);
  StageTimer timer;
  std::size_t kept = frame.size();
  for (std::size_t f = 0; f < 200 && kept == frame.size(); ++f) {  // until a frame is dropped in part
    StatusOr<PointCloud> got = source.load(f, timer);
    ASSERT_TRUE(got.ok()) << got.status().message();
    kept = got.value().size();
  }
  ASSERT_LT(kept, frame.size());
  ASSERT_GT(kept, 0u);
  stop = true;
  sender.join();
  // The frames still on their way taken, then a stall: the last frame decoded again.
  std::this_thread::sleep_for(100ms);
  for (int k = 0; k < 50; ++k) {
    const StreamStats before = source.stats();
    const std::uint64_t stalls = source.stalls();
    StatusOr<PointCloud> got = source.load(1, timer);
    ASSERT_TRUE(got.ok()) << got.status().message();
    if (source.stalls() == stalls) continue;
    const StreamStats after = source.stats();
    ASSERT_EQ(after.decoded, before.decoded) << "nothing came: the subscriber decoded nothing";
    EXPECT_EQ(got.value().size(), kept);
    EXPECT_EQ(after.points_decoded - before.points_decoded, kept);
    EXPECT_EQ(after.points_skipped - before.points_skipped, frame.size() - kept);
    EXPECT_EQ(after.points - before.points, frame.size()) << "the frame decoded again counts its points";
    EXPECT_EQ(after.points_decoded + after.points_skipped, after.points);
    EXPECT_GT(after.chunks_skipped - before.chunks_skipped, 0u);
    EXPECT_EQ((after.chunks_decoded - before.chunks_decoded) + (after.chunks_skipped - before.chunks_skipped), chunks.size());
    return;
  }
  FAIL() << "no stall";
}

}  // namespace
}  // namespace px
