// Pre-encoded sequences (stream/serve.h): frames recorded as the stream's Draco payloads
// (`serve --record`) and served as their bytes (`serve --pre-encoded`) must be what a live
// server sends, byte for byte, and decode to the same points; files that are not stream
// frames are errors naming the file, and a recording is whole or absent.
#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "io/draco.h"
#include "stream/frame_codec.h"
#include "stream/serve.h"
#include "support/fixtures.h"

namespace px {
namespace {

namespace fs = std::filesystem;

// n points on a tilted 0.1 m square, coloured by index, radius growing with it: a frame as a
// server sends it (colour and radius).
PointCloud frame_of(std::size_t n, float tilt) {
  PointCloud c;
  const std::size_t side = std::size_t(std::ceil(std::sqrt(double(n))));
  for (std::size_t i = 0; i < n; ++i) {
    const float u = float(i % side) * 0.1f / float(side), v = float(i / side) * 0.1f / float(side);
    c.push(u, v, 0.02f + tilt * u);
    c.color.push_back(pack_rgba(std::uint8_t(i), std::uint8_t(i * 7), std::uint8_t(i * 13)));
    c.radius.push_back(0.001f + 0.00001f * float(i % 50));
  }
  c.has_file_color = true;
  return c;
}

// A fresh directory path (not created) under the test's temporary directory.
std::string temp_path(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("px_pre_encoded_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  return p.string();
}

void expect_same_points(const PointCloud& a, const PointCloud& b) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.color.size(), a.size());
  ASSERT_EQ(a.radius.size(), a.size());
  test::expect_same_cloud(a, b);
}

TEST(PreEncoded, RecordedFramesAreTheLiveBytesAndDecodeToTheSamePoints) {
  const std::string dir = temp_path("same");
  std::vector<std::vector<char>> live;
  {
    auto rec = Recording::start(dir);
    ASSERT_TRUE(rec.ok()) << rec.status().message();
    for (int f = 0; f < 2; ++f) {
      live.push_back(encode_frame(frame_of(3000 + 500 * f, 0.1f * float(f)), std::uint64_t(f), {}).value());
      ASSERT_TRUE(rec.value()->write(live.back()).ok());
    }
    ASSERT_TRUE(rec.value()->finish().ok());
  }
  ASSERT_TRUE(fs::exists(fs::path(dir) / "frame_000001.drc"));
  StatusOr<EncodedFrames> frames = EncodedFrames::open(dir);
  ASSERT_TRUE(frames.ok()) << frames.status().message();
  ASSERT_EQ(frames.value().size(), 2u);
  for (std::size_t f = 0; f < 3; ++f) {  // frame 2 loops back to the first file
    StatusOr<EncodedFrames::Message> m = frames.value().message(f, 40 + f);
    ASSERT_TRUE(m.ok()) << m.status().message();
    const std::vector<char>& l = live[f % 2];
    ASSERT_EQ(m.value().messages.size(), 1u);
    const std::vector<char>& p = m.value().messages[0];
    // The payload byte for byte; the header's fields but the send time (and so the CRC).
    ASSERT_EQ(p.size(), l.size());
    EXPECT_TRUE(std::equal(p.begin() + kFrameHeaderBytes, p.end(), l.begin() + kFrameHeaderBytes));
    const FrameView pv = parse_frame_message(p, p.size()).value(), lv = parse_frame_message(l, l.size()).value();
    EXPECT_EQ(pv.header.sequence, 40 + f);
    EXPECT_EQ(pv.header.point_count, lv.header.point_count);
    EXPECT_EQ(m.value().points, lv.header.point_count);
    const DecodedFrame pd = decode_frame(p, p.size()).value(), ld = decode_frame(l, l.size()).value();
    expect_same_points(pd.cloud, ld.cloud);
  }
  fs::remove_all(dir);
}

TEST(PreEncoded, ServingSendsEveryFileInOrderAndLoops) {
  const std::string dir = temp_path("serve");
  {
    auto rec = Recording::start(dir).value();
    for (int f = 0; f < 2; ++f) ASSERT_TRUE(rec->write(encode_frame(frame_of(1000 + 10 * f, 0), 0, {}).value()).ok());
    ASSERT_TRUE(rec->finish().ok());
  }
  const EncodedFrames frames = EncodedFrames::open(dir).value();
  std::vector<FrameHeader> sent;
  ServeOptions o;
  o.frames = 5;
  o.fps = 0;
  std::size_t reported = 0;
  const std::atomic<bool> stop{false};
  const Status s = serve(frames, [&](std::span<const char> m) {
    StatusOr<DecodedFrame> d = decode_frame(m, m.size());
    if (!d.ok()) return d.status();
    sent.push_back(d.value().header);
    return ok_status();
  }, o, [&](const ServeProgress& p) { reported = p.sent; EXPECT_EQ(p.points_sent, sent.back().point_count); }, stop);
  ASSERT_TRUE(s.ok()) << s.message();
  ASSERT_EQ(sent.size(), 5u);
  EXPECT_EQ(reported, 5u);
  for (std::size_t f = 0; f < 5; ++f) {
    EXPECT_EQ(sent[f].sequence, f);
    EXPECT_EQ(sent[f].point_count, f % 2 == 0 ? 1000u : 1010u);
  }
  fs::remove_all(dir);
}

TEST(PreEncoded, FilesThatAreNotStreamFramesAreErrorsNamingTheFile) {
  const std::string dir = temp_path("bad");
  fs::create_directories(dir);
  const std::string plain = dir + "/a_plain.drc";   // position and colour, no radius
  ASSERT_TRUE(write_draco(plain, frame_of(500, 0), 12).ok());
  const EncodedFrames frames = EncodedFrames::open(dir).value();
  StatusOr<EncodedFrames::Message> m = frames.message(0, 0);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.status().message().find(plain + ": not a stream frame (no radius attribute"), std::string::npos)
      << m.status().message();

  // Truncated: the Draco header check's own error, naming the file.
  const std::vector<char> good = encode_frame(frame_of(500, 0), 0, {}).value();
  std::ofstream(plain, std::ios::binary).write(good.data() + kFrameHeaderBytes, 12);
  m = frames.message(0, 0);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.status().message().find(plain + ": byte"), std::string::npos) << m.status().message();

  // A colourless frame, and a PLY among the .drc files.
  PointCloud grey = frame_of(500, 0);
  grey.color.clear();
  grey.has_file_color = false;
  DracoEncoding e;
  e.radius = true;
  const std::vector<char> g = encode_draco(grey, e, "grey").value();
  std::ofstream(plain, std::ios::binary).write(g.data(), std::streamsize(g.size()));
  m = frames.message(0, 0);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.status().message().find("no uint8 RGB COLOR attribute"), std::string::npos) << m.status().message();
  std::ofstream(dir + "/b.ply") << "ply\n";
  StatusOr<EncodedFrames> opened = EncodedFrames::open(dir);
  ASSERT_FALSE(opened.ok());
  EXPECT_NE(opened.status().message().find("b.ply: not a .pxf or .drc file (pre-encoded frames are sent as they are"), std::string::npos)
      << opened.status().message();
  EXPECT_FALSE(EncodedFrames::open(dir + "/none_*.drc").ok());
  fs::remove_all(dir);
}

TEST(PreEncoded, ARecordingIsWholeOrAbsent) {
  const std::string dir = temp_path("whole");
  {
    auto rec = Recording::start(dir).value();
    ASSERT_TRUE(rec->write(encode_frame(frame_of(500, 0), 0, {}).value()).ok());
    // Destroyed without finish(): an error stopped it.
  }
  EXPECT_FALSE(fs::exists(dir));
  for (const auto& e : fs::directory_iterator(fs::path(dir).parent_path()))
    EXPECT_EQ(e.path().filename().string().find("." + fs::path(dir).filename().string() + ".recording"), std::string::npos)
        << e.path();
  // Into an existing non-empty directory: refused, nothing touched.
  fs::create_directories(dir);
  std::ofstream(dir + "/keep.txt") << "x";
  StatusOr<std::unique_ptr<Recording>> again = Recording::start(dir);
  ASSERT_FALSE(again.ok());
  EXPECT_NE(again.status().message().find("exists and is not an empty directory"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir + "/keep.txt"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace px
