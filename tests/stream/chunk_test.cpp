// Versions 2 and 3 of the stream: frames split into chunks (frame_message.h, frame_codec.h), the
// zstd codec beside Draco, the chunks gathered into frames (frame_assembler.h), and on
// loopback (real ZeroMQ, real Draco, real zstd) a frame with a chunk missing or corrupt
// counted incomplete while the panel keeps the last complete frame.
#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <set>
#include <thread>
#include <tuple>

#include <gtest/gtest.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include "stream/frame_assembler.h"
#include "stream/frame_codec.h"
#include "stream/frame_message.h"
#include "stream/loopback.h"
#include "stream/serve.h"
#include "stream/subscriber.h"

namespace px {
namespace {

using namespace loopback;
using namespace std::chrono_literals;

void put_u(std::vector<char>& m, std::size_t at, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) m[at + std::size_t(i)] = char(std::uint8_t(v >> (8 * i)));
}
// A version 2 or 3 message's CRC rewritten after a field was changed on purpose (and
// payload_bytes made its length's), so that the field's own check is what must reject it.
void fix_chunk(std::vector<char>& m) {
  const std::size_t header = m[4] == 2 ? kChunkHeaderBytesV2 : kChunkHeaderBytes;
  put_u(m, 28, m.size() - header, 4);
  const std::span<const char> all(m);
  put_u(m, header - 4, crc32_of(all.subspan(header), crc32_of(all.first(header - 4))), 4);
}

// The same chunks as version 2 messages (no chunk bounds), as a version 2 publisher sent them.
FrameMessages as_version_2(const FrameMessages& v3) {
  FrameMessages out;
  for (const std::vector<char>& m : v3) {
    const FrameView v = parse_frame_message(m, 1 << 24).value();
    FrameHeader h = v.header;
    h.version = kChunkVersion2;
    out.push_back(make_chunk_message(h, v.payload));
  }
  return out;
}

// n points of a wavy, tilted sheet (not a grid: no run of equal deltas), coloured and with
// radii that vary, 0.3 m across.
PointCloud sheet(std::size_t n, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 0.3f);
  PointCloud c;
  for (std::size_t i = 0; i < n; ++i) {
    const float x = u(rng), y = u(rng) * 0.6f;
    c.push(x, y, 0.05f + 0.02f * std::sin(30.0f * x) + 0.1f * y);
    c.color.push_back(pack_rgba(std::uint8_t(x * 800), std::uint8_t(y * 1200), std::uint8_t(i % 256)));
    c.radius.push_back(0.0005f + 0.001f * float(rng() % 100) / 99.0f);
  }
  c.has_file_color = true;
  return c;
}

FrameEncoding encoding(PayloadCodec codec, std::size_t chunk_points) {
  FrameEncoding e;
  e.codec = codec;
  e.chunk_points = chunk_points;
  return e;
}

FrameMessages chunked(const PointCloud& c, std::uint64_t sequence, const FrameEncoding& e) {
  return encode_chunks(split_frame(c, e.chunk_points), sequence, e).value();
}

// --- The header ---

TEST(ChunkMessage, HeaderRoundTripAtItsOffsets) {
  FrameHeader h = round_trip_header();
  h.chunk_index = 2;
  h.chunk_count = 5;
  h.frame_points = 11;
  h.codec = PayloadCodec::Zstd;
  h.origin = {1.5, -2.25, 1e6};
  h.bounds.min = {-1, -2, -3};
  h.bounds.max = {1, 2, 3};
  h.chunk_bounds.min = {-0.5f, 0.25f, -3};
  h.chunk_bounds.max = {0.75f, 2, -1};
  h.chunk_reach = 0.125f;
  for (const std::uint16_t version : {kChunkVersion, kChunkVersion2}) {
    h.version = version;
    const std::vector<char> m = make_chunk_message(h, std::span<const char>(kRoundTripPayload, 16));
    const std::size_t header = version == kChunkVersion ? kChunkHeaderBytes : kChunkHeaderBytesV2;
    ASSERT_EQ(m.size(), header + 16);
    // Where a version 1 reader looks: the magic, then version 2 or 3, which it rejects.
    EXPECT_EQ(std::memcmp(m.data(), "PXF1", 4), 0);
    EXPECT_EQ(m[4], char(version));
    EXPECT_EQ(m[5], 0);
    EXPECT_EQ(std::size_t(std::uint8_t(m[6])), header);
    EXPECT_EQ(m[36], 2);   // chunk_index
    EXPECT_EQ(m[38], 5);   // chunk_count
    EXPECT_EQ(m[40], 11);  // frame_points
    EXPECT_EQ(m[44], 2);   // codec: zstd
    double origin_x;
    std::memcpy(&origin_x, m.data() + 48, 8);
    EXPECT_EQ(origin_x, 1.5);
    if (version == kChunkVersion) {
      float f[7];
      std::memcpy(f, m.data() + 96, sizeof f);
      EXPECT_EQ(f[0], -0.5f);   // chunk_min x
      EXPECT_EQ(f[4], 2.0f);    // chunk_max y
      EXPECT_EQ(f[6], 0.125f);  // chunk_reach
    }
    StatusOr<FrameView> v = parse_frame_message(m, 1 << 20);
    ASSERT_TRUE(v.ok()) << v.status().message();
    const FrameHeader& r = v.value().header;
    EXPECT_EQ(r.version, version);
    EXPECT_EQ(r.sequence, h.sequence);
    EXPECT_EQ(r.send_time_us, h.send_time_us);
    EXPECT_EQ(r.point_count, 3u);
    EXPECT_EQ(r.payload_bytes, 16u);
    EXPECT_EQ(r.chunk_index, 2);
    EXPECT_EQ(r.chunk_count, 5);
    EXPECT_EQ(r.frame_points, 11u);
    EXPECT_EQ(r.codec, PayloadCodec::Zstd);
    EXPECT_EQ(r.origin, h.origin);
    EXPECT_EQ(r.bounds.min, h.bounds.min);
    EXPECT_EQ(r.bounds.max, h.bounds.max);
    EXPECT_EQ(r.has_chunk_bounds(), version == kChunkVersion);
    if (version == kChunkVersion) {
      EXPECT_EQ(r.chunk_bounds.min, h.chunk_bounds.min);
      EXPECT_EQ(r.chunk_bounds.max, h.chunk_bounds.max);
      EXPECT_EQ(r.chunk_reach, h.chunk_reach);
    }
    EXPECT_EQ(std::string(v.value().payload.data(), 16), "0123456789abcdef");
  }
}

TEST(ChunkMessage, EveryHeaderBitFlipAndPrefixIsRejected) {
  const FrameMessages f = chunked(sheet(3000), 4, encoding(PayloadCodec::Zstd, 1000));
  ASSERT_GE(f.size(), 2u);
  for (const std::vector<char>& m : {f[1], as_version_2(f)[1]}) {
    const std::size_t header = std::size_t(std::uint8_t(m[6]));
    for (std::size_t bit = 0; bit < 8 * header; ++bit) {
      std::vector<char> b = m;
      b[bit / 8] = char(b[bit / 8] ^ (1 << (bit % 8)));
      EXPECT_FALSE(parse_frame_message(b, 1 << 20).ok()) << "version " << int(m[4]) << " bit " << bit;
    }
    for (std::size_t n = 0; n < m.size(); ++n)
      EXPECT_FALSE(parse_frame_message(std::span<const char>(m.data(), n), 1 << 20).ok()) << n << " bytes";
  }
}

TEST(ChunkMessage, EachBadFieldIsNamed) {
  const std::vector<char> good = chunked(sheet(3000), 4, encoding(PayloadCodec::Zstd, 1000))[0];
  const auto message = [&](std::size_t at, std::uint64_t v, int bytes) {
    std::vector<char> m = good;
    put_u(m, at, v, bytes);
    fix_chunk(m);
    StatusOr<FrameView> r = parse_frame_message(m, 1 << 20);
    return r.ok() ? std::string("accepted") : r.status().message();
  };
  EXPECT_NE(message(4, 4, 2).find("format version 4 (this reader knows 1, 2 and 3)"), std::string::npos) << message(4, 4, 2);
  EXPECT_NE(message(6, 40, 2).find("header_bytes 40"), std::string::npos);
  EXPECT_NE(message(44, 3, 1).find("codec 3"), std::string::npos);
  EXPECT_NE(message(45, 1, 1).find("reserved"), std::string::npos);
  EXPECT_NE(message(38, 0, 2).find("chunk_count 0"), std::string::npos);
  EXPECT_NE(message(38, kMaxChunks + 1, 2).find("chunk_count"), std::string::npos);
  EXPECT_NE(message(36, 3, 2).find("chunk_index 3 of chunk_count 3"), std::string::npos) << message(36, 3, 2);
  EXPECT_NE(message(40, 1, 4).find("frame_points 1"), std::string::npos);
  EXPECT_NE(message(40, kMaxFramePoints + 1, 4).find("frame_points"), std::string::npos);
  EXPECT_NE(message(48, 0x7ff8000000000000ull, 8).find("origin"), std::string::npos);  // a NaN
  EXPECT_NE(message(72, 0x7f800000u, 4).find("bounds"), std::string::npos);            // min x infinite
  EXPECT_NE(message(84, 0xc2c80000u, 4).find("bounds"), std::string::npos);            // max x -100, below min
  // Version 3's chunk box: finite, min <= max, inside the frame's bounds; its reach finite, >= 0.
  const FrameHeader h = parse_frame_message(good, 1 << 20).value().header;
  EXPECT_NE(message(96, 0xff800000u, 4).find("chunk 0's bounds not finite"), std::string::npos) << message(96, 0xff800000u, 4);
  EXPECT_NE(message(108, std::bit_cast<std::uint32_t>(h.chunk_bounds.min[0] - 0.01f), 4).find("min above max"), std::string::npos);
  EXPECT_NE(message(104, std::bit_cast<std::uint32_t>(h.bounds.min[2] - 0.01f), 4).find("outside the frame's bounds (axis z)"),
            std::string::npos)
      << message(104, std::bit_cast<std::uint32_t>(h.bounds.min[2] - 0.01f), 4);
  EXPECT_NE(message(112, std::bit_cast<std::uint32_t>(h.bounds.max[1] + 0.01f), 4).find("outside the frame's bounds (axis y)"),
            std::string::npos);
  EXPECT_NE(message(120, 0xbf800000u, 4).find("chunk_reach"), std::string::npos);  // -1
  EXPECT_NE(message(120, 0x7fc00000u, 4).find("chunk_reach"), std::string::npos);  // NaN
  EXPECT_EQ(message(120, 0, 4), "accepted");                                       // a reach of 0
}

// A version 2 frame (no chunk bounds: a version 2 publisher's, or a .pxf recorded before
// version 3) still decodes, to the same points; its chunks are never skipped, having no box;
// and one frame's chunks are of one version.
TEST(ChunkMessage, Version2FramesStillDecode) {
  const FrameMessages v3 = chunked(sheet(6000), 8, encoding(PayloadCodec::Zstd, 2000));
  const FrameMessages v2 = as_version_2(v3);
  ASSERT_GE(v2.size(), 3u);
  EXPECT_EQ(v2[0].size() + kChunkHeaderBytes, v3[0].size() + kChunkHeaderBytesV2);
  const StatusOr<DecodedFrame> a = decode_frame(v3, 1 << 24), b = decode_frame(v2, 1 << 24, [](const FrameHeader&) { return false; });
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ(b.value().header.version, kChunkVersion2);
  EXPECT_EQ(b.value().cloud.x, a.value().cloud.x);
  EXPECT_EQ(b.value().cloud.color, a.value().cloud.color);
  EXPECT_EQ(b.value().chunks_skipped, 0u);
  EXPECT_EQ(b.value().chunks_decoded, v2.size());
  FrameMessages mixed = v3;
  mixed[1] = v2[1];
  StatusOr<DecodedFrame> m = decode_frame(mixed, 1 << 24);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.status().message().find("does not agree"), std::string::npos) << m.status().message();
  FrameAssembler assembler(1 << 24);
  EXPECT_TRUE(assembler.add(parse_frame_message(v3[0], 1 << 24).value().header, v3[0]).refused.empty());
  const FrameAssembler::Added r = assembler.add(parse_frame_message(v2[1], 1 << 24).value().header, v2[1]);
  EXPECT_NE(r.refused.find("does not agree"), std::string::npos) << r.refused;
  // A version 2 recording (.pxf) is served as it was recorded: version 2 chunks.
  const std::string dir = ::testing::TempDir() + "px_chunk_v2_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  {
    auto rec = Recording::start(dir);
    ASSERT_TRUE(rec.ok()) << rec.status().message();
    for (const std::vector<char>& c : v2) ASSERT_TRUE(rec.value()->write(c).ok());
    ASSERT_TRUE(rec.value()->finish().ok());
  }
  StatusOr<EncodedFrames> frames = EncodedFrames::open(dir);
  ASSERT_TRUE(frames.ok()) << frames.status().message();
  StatusOr<EncodedFrames::Message> served = frames.value().message(0, 40);
  ASSERT_TRUE(served.ok()) << served.status().message();
  ASSERT_EQ(served.value().messages.size(), v2.size());
  for (const std::vector<char>& c : served.value().messages) EXPECT_EQ(parse_frame_message(c, 1 << 24).value().header.version, kChunkVersion2);
  StatusOr<DecodedFrame> replayed = decode_frame(served.value().messages, 1 << 24);
  ASSERT_TRUE(replayed.ok()) << replayed.status().message();
  EXPECT_EQ(replayed.value().cloud.x, a.value().cloud.x);
  std::filesystem::remove_all(dir);
}

// Each chunk's box holds its points, and its reach their splats as decoded; a filter skips
// chunks by their boxes, leaving the others' points as they decode without it.
TEST(ChunkCodec, ChunkBoxesHoldTheirSplatsAndAFilterSkipsChunks) {
  const PointCloud c = sheet(20000);
  for (const PayloadCodec codec : {PayloadCodec::Zstd, PayloadCodec::Draco}) {
    FrameEncoding e = encoding(codec, 2000);
    e.quant_bits = 8;  // a coarse step: the rounding shows
    const FrameMessages m = encode_chunks(split_frame(c, e.chunk_points), 3, e).value();
    const DecodedFrame all = decode_frame(m, 1 << 24).value();
    std::size_t at = 0;
    float reach_over_radius = INFINITY;
    for (const std::vector<char>& message : m) {
      const FrameHeader h = parse_frame_message(message, 1 << 24).value().header;
      ASSERT_TRUE(h.has_chunk_bounds());
      const Bounds& b = h.chunk_bounds;
      float largest = 0;
      for (std::size_t i = at; i < at + h.point_count; ++i) {
        const float r = all.cloud.radius[i];
        largest = std::max(largest, r);
        const std::array<float, 3> p = {all.cloud.x[i], all.cloud.y[i], all.cloud.z[i]};
        for (std::size_t k = 0; k < 3; ++k) {
          ASSERT_GE(p[k] - r, b.min[k] - h.chunk_reach) << codec_name(codec) << " chunk " << h.chunk_index << " point " << i;
          ASSERT_LE(p[k] + r, b.max[k] + h.chunk_reach) << codec_name(codec) << " chunk " << h.chunk_index << " point " << i;
        }
      }
      reach_over_radius = std::min(reach_over_radius, h.chunk_reach - largest);
      at += h.point_count;
    }
    EXPECT_GT(reach_over_radius, 0.0f) << "the reach covers the rounding beyond the radius";
    // Skip every other chunk: the rest are the whole frame's points of those chunks.
    const DecodedFrame some = decode_frame(m, 1 << 24, [](const FrameHeader& h) { return h.chunk_index % 2 == 0; }).value();
    EXPECT_EQ(some.chunks_decoded + some.chunks_skipped, m.size());
    EXPECT_EQ(some.chunks_skipped, m.size() / 2);
    EXPECT_EQ(some.cloud.size() + some.points_skipped, c.size());
    EXPECT_EQ(some.header.point_count, c.size()) << "the frame's points, as sent";
    std::vector<float> kept;
    at = 0;
    for (const std::vector<char>& message : m) {
      const FrameHeader h = parse_frame_message(message, 1 << 24).value().header;
      if (h.chunk_index % 2 == 0) kept.insert(kept.end(), all.cloud.x.begin() + std::ptrdiff_t(at), all.cloud.x.begin() + std::ptrdiff_t(at + h.point_count));
      at += h.point_count;
    }
    EXPECT_EQ(some.cloud.x, kept) << codec_name(codec);
  }
}

// --- Chunks and codecs ---

TEST(SplitFrame, ChunksAreRunsOfCellsHoldingEveryPointOnce) {
  const PointCloud c = sheet(20000);
  for (const std::size_t chunk_points : {std::size_t(1), std::size_t(2500), std::size_t(6000), std::size_t(100000)}) {
    const FrameChunks f = split_frame(c, chunk_points);
    ASSERT_EQ(f.begin.front(), 0u);
    ASSERT_EQ(f.begin.back(), c.size());
    EXPECT_LE(f.size(), std::max<std::size_t>(1, (c.size() + chunk_points - 1) / chunk_points)) << chunk_points;
    EXPECT_LE(f.size(), kMaxChunks);
    for (std::size_t k = 0; k < f.size(); ++k) EXPECT_LT(f.begin[k], f.begin[k + 1]) << "chunk " << k << " empty";
    if (chunk_points == 2500) {
      EXPECT_GE(f.size(), 4u);  // the sheet spreads over many cells
    }
    // A permutation: every point once, with its colour and radius.
    std::multiset<std::tuple<float, float, float, Rgba8, float>> in, out;
    for (std::size_t i = 0; i < c.size(); ++i) in.emplace(c.x[i], c.y[i], c.z[i], c.color[i], c.radius[i]);
    const PointCloud& p = f.points;
    for (std::size_t i = 0; i < p.size(); ++i) out.emplace(p.x[i], p.y[i], p.z[i], p.color[i], p.radius[i]);
    EXPECT_TRUE(in == out) << chunk_points;
  }
  // Spatial blocks: two chunks' bounding boxes overlap in a sliver at most (cells are disjoint).
  const FrameChunks f = split_frame(c, 2500);
  const Bounds a = bounds(f.points, f.begin[0], f.begin[1]), b = bounds(f.points, f.begin[f.size() - 1], f.begin[f.size()]);
  const bool apart = a.max[0] <= b.min[0] || b.max[0] <= a.min[0] || a.max[1] <= b.min[1] || b.max[1] <= a.min[1] ||
                     a.max[2] <= b.min[2] || b.max[2] <= a.min[2];
  EXPECT_TRUE(apart) << "the first and last chunks of a 16^3 Morton order should not overlap";
}

// A cloud whose colour is each point's index (24 bits), so that an order can be read back.
PointCloud indexed(PointCloud c) {
  for (std::size_t i = 0; i < c.size(); ++i) c.color[i] = pack_rgba(std::uint8_t(i), std::uint8_t(i >> 8), std::uint8_t(i >> 16));
  return c;
}
std::size_t index_of(Rgba8 c) { return std::size_t(red(c)) | std::size_t(green(c)) << 8 | std::size_t(blue(c)) << 16; }

// The split's order, from its definition (frame_codec.h): the cells of a 16^3 grid over the
// frame's bounding cube in Morton order, a cell's points in their order. Over several of the
// split's blocks of points (it sorts them on every core), with many points in each cell.
TEST(SplitFrame, PointsAreInTheCellsMortonOrderAndInTheirOrderInACell) {
  PointCloud c = sheet(150000, 7);
  for (std::size_t i = 0; i < 2000; ++i) {  // points on cell boundaries and repeated ones
    c.push(0.15f, 0.09f, c.z[i]);
    c.color.push_back(0);
    c.radius.push_back(0.001f);
  }
  c = indexed(c);
  const Bounds b = bounds(c);
  const std::array<float, 3> e = b.extent();
  const float scale = 16.0f / std::max({e[0], e[1], e[2]});
  std::vector<std::uint32_t> cell(c.size());
  const std::array<const std::vector<float>*, 3> axes = {&c.x, &c.y, &c.z};
  for (std::size_t i = 0; i < c.size(); ++i)
    for (std::size_t a = 0; a < 3; ++a) {
      const auto v = std::uint32_t(std::clamp(int(((*axes[a])[i] - b.min[a]) * scale), 0, 15));
      for (std::uint32_t bit = 0; bit < 4; ++bit) cell[i] |= ((v >> bit) & 1u) << (3 * bit + a);
    }
  std::vector<std::size_t> order(c.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t l, std::size_t r) { return cell[l] < cell[r]; });
  const FrameChunks f = split_frame(c, 20000);
  ASSERT_EQ(f.points.size(), c.size());
  for (std::size_t j = 0; j < c.size(); ++j) {
    const std::size_t i = order[j];
    ASSERT_EQ(index_of(f.points.color[j]), i) << "place " << j;
    ASSERT_EQ(f.points.x[j], c.x[i]);
    ASSERT_EQ(f.points.y[j], c.y[i]);
    ASSERT_EQ(f.points.z[j], c.z[i]);
    ASSERT_EQ(f.points.radius[j], c.radius[i]);
  }
  for (std::size_t k = 1; k < f.size(); ++k)
    EXPECT_NE(cell[order[f.begin[k] - 1]], cell[order[f.begin[k]]]) << "chunk " << k << " starts inside a cell";
}

// zstd's points are the format's (frame_codec.h) to the bit: each coordinate the chunk's low
// corner plus its nearest whole number of steps, each radius radius_min plus its nearest
// whole number of radius steps; colour exact. At 4 to 30 bits over points scattered through
// the frame (deltas of every varint length, 1 to 5 bytes), chunks of different sizes.
TEST(ChunkCodec, ZstdPointsAreTheNearestStepsOfTheChunksGrid) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-40.0f, 40.0f);
  PointCloud c = sheet(30000, 3);
  for (std::size_t i = 0; i < c.size(); i += 3) c.x[i] = u(rng), c.y[i] = u(rng), c.z[i] = u(rng) * 0.1f;
  c.x[7] = -40.0f, c.x[8] = 40.0f, c.x[9] = -40.0f;  // from one end of the frame to the other and back
  // Split, and as they come in chunks of their own (not spatial: a delta may cross the frame).
  FrameChunks as_they_come;
  as_they_come.points = c;
  as_they_come.begin = {0, 9000, 21000, std::uint32_t(c.size())};
  for (const int bits : {4, 12, 21, 30, -30}) {
    FrameEncoding e = encoding(PayloadCodec::Zstd, 4000);
    e.quant_bits = std::abs(bits);
    const FrameChunks f = bits > 0 ? split_frame(c, e.chunk_points) : as_they_come;
    const FrameMessages m = encode_chunks(f, 2, e).value();
    StatusOr<DecodedFrame> d = decode_frame(m, 1 << 26);
    ASSERT_TRUE(d.ok()) << d.status().message();
    const PointCloud& out = d.value().cloud;
    ASSERT_EQ(out.size(), c.size());
    const float step = float(frame_step(bounds(f.points), e.quant_bits));
    for (std::size_t k = 0; k < f.size(); ++k) {
      const std::size_t begin = f.begin[k], end = f.begin[k + 1];
      const Bounds box = bounds(f.points, begin, end);
      const PointCloud& p = f.points;
      const auto [rmin, rmax] = std::minmax_element(p.radius.begin() + std::ptrdiff_t(begin), p.radius.begin() + std::ptrdiff_t(end));
      const float rstep = *rmax > *rmin ? (*rmax - *rmin) / 255.0f : 0.0f;
      const std::array<const std::vector<float>*, 3> sent = {&p.x, &p.y, &p.z}, got = {&out.x, &out.y, &out.z};
      for (std::size_t i = begin; i < end; ++i) {
        for (std::size_t a = 0; a < 3; ++a) {
          const double q = std::floor((double((*sent[a])[i]) - double(box.min[a])) * (1.0 / double(step)) + 0.5);
          ASSERT_EQ((*got[a])[i], float(double(box.min[a]) + q * double(step))) << bits << " bits, point " << i << " axis " << a;
        }
        const float rq = std::min(255.0f, (p.radius[i] - *rmin) * (rstep > 0 ? 1.0f / rstep : 0.0f) + 0.5f);
        ASSERT_EQ(out.radius[i], *rmin + float(int(rq)) * rstep) << bits << " bits, point " << i;
        ASSERT_EQ(out.color[i] & 0xffffff, p.color[i] & 0xffffff) << bits << " bits, point " << i;
      }
    }
  }
}

// The chunks' encoders and decoders run on TBB's threads, each thread with its own scratch
// kept from chunk to chunk: one thread doing every chunk (each after a larger or smaller one)
// writes the same payloads as both threads, and decodes them to the same points.
TEST(ChunkCodec, OneThreadOrEveryThreadEncodesAndDecodesTheSame) {
  PointCloud c = sheet(60000, 11);
  for (std::size_t i = 0; i < 20000; ++i) c.x[i] *= 0.2f;  // cells of very different sizes: chunks of 1.6k to 14k points
  for (std::size_t i = 0; i < 3000; ++i) c.x[i] = c.x[0], c.y[i] = c.y[0], c.z[i] = c.z[0], c.radius[i] = 0.001f;  // a cell of one place
  const FrameEncoding e = encoding(PayloadCodec::Zstd, 5000);
  const FrameChunks f = split_frame(c, e.chunk_points);
  const FrameMessages many = encode_chunks(f, 4, e).value();
  tbb::task_arena one(1);
  FrameChunks f1;
  FrameMessages single;
  one.execute([&] {
    f1 = split_frame(c, e.chunk_points);
    single = encode_chunks(f1, 4, e).value();
  });
  ASSERT_EQ(f1.begin, f.begin);
  ASSERT_EQ(f1.points.x, f.points.x);
  ASSERT_EQ(single.size(), many.size());
  ASSERT_GE(many.size(), 8u);
  for (std::size_t k = 0; k < many.size(); ++k) {
    const FrameView a = parse_frame_message(many[k], 1 << 24).value(), b = parse_frame_message(single[k], 1 << 24).value();
    ASSERT_TRUE(std::ranges::equal(a.payload, b.payload)) << "chunk " << k;
    EXPECT_EQ(a.header.chunk_reach, b.header.chunk_reach) << "chunk " << k;
  }
  const DecodedFrame d = decode_frame(many, 1 << 24).value();
  DecodedFrame d1;
  one.execute([&] { d1 = decode_frame(single, 1 << 24).value(); });
  EXPECT_EQ(d1.cloud.x, d.cloud.x);
  EXPECT_EQ(d1.cloud.y, d.cloud.y);
  EXPECT_EQ(d1.cloud.z, d.cloud.z);
  EXPECT_EQ(d1.cloud.color, d.cloud.color);
  EXPECT_EQ(d1.cloud.radius, d.cloud.radius);
}

TEST(ChunkCodec, BothCodecsRoundTripWithinHalfAStepInChunkOrder) {
  const PointCloud c = sheet(20000);
  for (const PayloadCodec codec : {PayloadCodec::Zstd, PayloadCodec::Draco}) {
    FrameEncoding e = encoding(codec, 3000);
    e.quant_bits = 11;
    const FrameChunks f = split_frame(c, e.chunk_points);
    const FrameMessages m = encode_chunks(f, 9, e).value();
    ASSERT_EQ(m.size(), f.size());
    StatusOr<DecodedFrame> d = decode_frame(m, 1 << 24);
    ASSERT_TRUE(d.ok()) << d.status().message();
    EXPECT_EQ(d.value().header.sequence, 9u);
    EXPECT_EQ(d.value().header.point_count, c.size());
    const PointCloud& out = d.value().cloud;
    ASSERT_EQ(out.size(), c.size());
    ASSERT_EQ(out.color.size(), c.size());
    ASSERT_EQ(out.radius.size(), c.size());
    const double step = frame_step(bounds(c), e.quant_bits);
    const double half = step / 2 + 1e-6, radius_half = 0.001 / 255.0 / 2.0 + 1e-7;
    double worst = 0;
    const PointCloud& p = f.points;
    for (std::size_t i = 0; i < out.size(); ++i) {
      const double dx = out.origin[0] + out.x[i] - p.x[i], dy = out.origin[1] + out.y[i] - p.y[i],
                   dz = out.origin[2] + out.z[i] - p.z[i];
      worst = std::max({worst, std::abs(dx), std::abs(dy), std::abs(dz)});
      ASSERT_EQ(out.color[i] & 0xffffff, p.color[i] & 0xffffff) << codec_name(codec) << " point " << i;
      ASSERT_NEAR(out.radius[i], p.radius[i], radius_half) << codec_name(codec) << " point " << i;
    }
    EXPECT_LE(worst, half) << codec_name(codec) << ": the step is " << step;
    EXPECT_GT(worst, step / 100) << codec_name(codec) << ": quantised, not lossless";
    // The chunks in another order give the same frame.
    FrameMessages shuffled = m;
    std::reverse(shuffled.begin(), shuffled.end());
    StatusOr<DecodedFrame> again = decode_frame(shuffled, 1 << 24);
    ASSERT_TRUE(again.ok()) << again.status().message();
    EXPECT_EQ(again.value().cloud.x, out.x);
  }
}

TEST(ChunkCodec, AFrameOfOnePlaceDecodes) {
  PointCloud c;
  for (int i = 0; i < 5000; ++i) {
    c.push(0.1f, 0.2f, 0.3f);
    c.color.push_back(pack_rgba(10, 20, 30));
    c.radius.push_back(0.001f);
  }
  c.has_file_color = true;
  // (Draco's frame of one place is smaller than kMaxPointsPerPayloadByte allows, as in
  // version 1; zstd's is padded to it.)
  for (const PayloadCodec codec : {PayloadCodec::Zstd}) {
    const FrameMessages m = chunked(c, 1, encoding(codec, 1000));
    StatusOr<DecodedFrame> d = decode_frame(m, 1 << 24);
    ASSERT_TRUE(d.ok()) << codec_name(codec) << ": " << d.status().message();
    ASSERT_EQ(d.value().cloud.size(), c.size());
    EXPECT_NEAR(d.value().cloud.origin[1] + d.value().cloud.y[4999], 0.2, 1e-6);
  }
}

TEST(ChunkCodec, AFrameWithAChunkMissingTwiceOrDisagreeingIsAnError) {
  const FrameMessages m = chunked(sheet(8000), 3, encoding(PayloadCodec::Zstd, 2000));
  ASSERT_GE(m.size(), 3u);
  const auto error = [](const FrameMessages& f) {
    StatusOr<DecodedFrame> d = decode_frame(f, 1 << 24);
    return d.ok() ? std::string("decoded") : d.status().message();
  };
  FrameMessages missing(m.begin(), m.end() - 1);
  EXPECT_NE(error(missing).find("of its"), std::string::npos) << error(missing);
  FrameMessages twice = m;
  twice[1] = twice[0];
  EXPECT_NE(error(twice).find("twice"), std::string::npos) << error(twice);
  FrameMessages other = m;
  put_u(other[2], 8, 4, 8);  // another frame's sequence
  fix_chunk(other[2]);
  EXPECT_NE(error(other).find("does not agree"), std::string::npos) << error(other);
  FrameMessages points = m;
  put_u(points[1], 24, parse_frame_message(points[1], 1 << 24).value().header.point_count - 1, 4);
  fix_chunk(points[1]);
  EXPECT_NE(error(points).find("frame_points says"), std::string::npos) << error(points);
  EXPECT_NE(error(m).find("decoded"), std::string::npos) << error(m);
  // Together over --max-frame-mb, though each chunk is under it.
  const std::size_t largest = std::max_element(m.begin(), m.end(), [](auto& a, auto& b) { return a.size() < b.size(); })->size();
  StatusOr<DecodedFrame> limited = decode_frame(m, largest);
  ASSERT_FALSE(limited.ok());
  EXPECT_NE(limited.status().message().find("over the limit"), std::string::npos) << limited.status().message();
}

// A good header and CRC over a payload that lies: each is an error naming the chunk, never a
// crash or a large allocation (bounded by the message: at most 19 bytes a point decompressed).
TEST(ChunkCodec, HostileZstdPayloadsAreErrors) {
  const FrameMessages good = chunked(sheet(4000), 5, encoding(PayloadCodec::Zstd, 100000));
  ASSERT_EQ(good.size(), 1u);
  const std::vector<char>& m = good[0];
  const auto error = [](std::vector<char> b) {
    fix_chunk(b);
    StatusOr<DecodedFrame> d = decode_frame(b, 1 << 24);
    return d.ok() ? std::string("decoded") : d.status().message();
  };
  const std::size_t p = kChunkHeaderBytes;
  const auto with = [&](std::size_t at, std::uint64_t v, int bytes) {
    std::vector<char> b = m;
    put_u(b, p + at, v, bytes);
    return error(b);
  };
  EXPECT_NE(with(12, 0, 4).find("step not positive"), std::string::npos) << with(12, 0, 4);
  EXPECT_NE(with(12, 0x7f800000u, 4).find("out of range"), std::string::npos);       // an infinite step
  EXPECT_NE(with(0, 0x7fc00000u, 4).find("out of range"), std::string::npos);        // a NaN chunk_min
  EXPECT_NE(with(16, 0xbf800000u, 4).find("radius"), std::string::npos);             // radius_min -1
  EXPECT_NE(with(24, 0xffffffffu, 4).find("(7 to 19 a point)"), std::string::npos);  // 4 GB decompressed: never allocated
  EXPECT_NE(with(24, 7 * 4000 + 1, 4).find("does not declare raw_bytes"), std::string::npos);
  EXPECT_NE(with(28, 0xffffff, 4).find("zstd_bytes"), std::string::npos);
  std::vector<char> padded = m;
  padded.push_back(1);
  EXPECT_NE(error(padded).find("padding"), std::string::npos) << error(padded);
  // Every prefix of the payload, and random bytes in place of the zstd frame.
  for (std::size_t n = p; n < m.size(); n += std::max<std::size_t>(1, (m.size() - p) / 300))
    EXPECT_NE(error(std::vector<char>(m.begin(), m.begin() + std::ptrdiff_t(n))), "decoded") << n;
  std::mt19937 rng(29);
  for (int k = 0; k < 200; ++k) {
    std::vector<char> b = m;
    for (std::size_t i = p + 32 + rng() % 64; i < b.size(); i += 1 + rng() % 97) b[i] = char(rng());
    const std::string e = error(b);
    EXPECT_TRUE(e == "decoded" || e.find("frame 5 chunk 0") != std::string::npos) << e;
  }
}

// --- Gathering chunks into frames ---

TEST(FrameAssembler, WholeFramesAndIncompleteOnes) {
  const FrameMessages a = chunked(sheet(6000, 1), 10, encoding(PayloadCodec::Zstd, 2000));
  const FrameMessages b = chunked(sheet(6000, 2), 11, encoding(PayloadCodec::Zstd, 2000));
  ASSERT_GE(a.size(), 3u);
  FrameAssembler asm_(1 << 24);
  const auto add = [&](const std::vector<char>& m) { return asm_.add(parse_frame_message(m, 1 << 24).value().header, m); };
  // Frame 10 whole, its chunks in any order.
  for (std::size_t k = a.size(); k-- > 0;) {
    FrameAssembler::Added r = add(a[k]);
    EXPECT_EQ(r.started, k + 1 == a.size()) << k;
    EXPECT_FALSE(r.abandoned);
    EXPECT_TRUE(r.refused.empty()) << r.refused;
    ASSERT_EQ(r.whole.has_value(), k == 0) << k;
    if (r.whole) {
      EXPECT_EQ(decode_frame(*r.whole, 1 << 24).value().cloud.size(), 6000u);
    }
  }
  // Frame 11 without its last chunk: given up when a version 1 frame comes, which is whole.
  for (std::size_t k = 0; k + 1 < b.size(); ++k) EXPECT_FALSE(add(b[k]).whole);
  FrameAssembler::Added r = add(good_message(100, 12));
  EXPECT_TRUE(r.started);
  EXPECT_TRUE(r.abandoned);
  ASSERT_TRUE(r.whole);
  EXPECT_EQ(r.whole->size(), 1u);
  // Frame 10 again with a chunk twice: refused, and the frame given up at the next one.
  EXPECT_FALSE(add(a[0]).abandoned);
  r = add(a[0]);
  EXPECT_NE(r.refused.find("twice"), std::string::npos) << r.refused;
  for (std::size_t k = 1; k < a.size(); ++k) {
    r = add(a[k]);
    EXPECT_FALSE(r.whole) << "a frame with a refused chunk is never whole";
    EXPECT_FALSE(r.refused.empty());
  }
  r = add(b[0]);
  EXPECT_TRUE(r.abandoned);
  // A chunk that disagrees with its frame's first (another send time), and the limit on a
  // frame's payloads together.
  std::vector<char> late = b[1];
  put_u(late, 16, 1, 8);
  fix_chunk(late);
  r = add(late);
  EXPECT_NE(r.refused.find("does not agree"), std::string::npos) << r.refused;
  FrameAssembler small(a[0].size() + a[1].size() - 2 * kChunkHeaderBytes);
  EXPECT_TRUE(small.add(parse_frame_message(a[0], 1 << 24).value().header, a[0]).refused.empty());
  EXPECT_TRUE(small.add(parse_frame_message(a[1], 1 << 24).value().header, a[1]).refused.empty());
  r = small.add(parse_frame_message(a[2], 1 << 24).value().header, a[2]);
  EXPECT_NE(r.refused.find("over the limit"), std::string::npos) << r.refused;
}

// --- Serving ---

// serve() over placer with o, every message kept in the order sent, and each frame's progress.
struct Served {
  Status status = ok_status();
  std::vector<std::vector<char>> sent;
  std::vector<ServeProgress> progress;
};
Served serve_all(FramePlacer& placer, const ServeOptions& o) {
  Served r;
  const std::atomic<bool> stop{false};
  r.status = serve(
      placer,
      [&](std::span<const char> m) {
        r.sent.emplace_back(m.begin(), m.end());
        return ok_status();
      },
      o, [&](const ServeProgress& p) { r.progress.push_back(p); }, stop);
  return r;
}

// serve() sends each frame as its chunks (version 2, by default zstd), which decode to the
// frame's points; --chunk-points 0 sends version 1; a recording keeps the chunks, and serves
// them again as they were sent.
TEST(ChunkServe, FramesGoOutAsTheirChunks) {
  StatusOr<std::unique_ptr<FrameSource>> source = open_frame_source("", 40000);
  ASSERT_TRUE(source.ok()) << source.status().message();
  const Display d = load_display("paper").value();
  for (const std::size_t chunk_points : {std::size_t(10000), std::size_t(0)}) {
    FramePlacer placer(*source.value(), d, FitMode::Auto);
    ServeOptions o;
    o.frames = 2;
    o.fps = 0;
    o.encoding.chunk_points = chunk_points;
    if (chunk_points == 0) o.encoding.codec = PayloadCodec::Draco;
    const Served served = serve_all(placer, o);
    ASSERT_TRUE(served.status.ok()) << served.status.message();
    const std::vector<std::vector<char>>& sent = served.sent;
    const std::vector<ServeProgress>& progress = served.progress;
    ASSERT_EQ(progress.size(), 2u);
    std::size_t at = 0;
    for (std::uint64_t f = 0; f < 2; ++f) {
      const FrameMessages frame(sent.begin() + std::ptrdiff_t(at), sent.begin() + std::ptrdiff_t(at + progress[f].chunks));
      at += progress[f].chunks;
      StatusOr<DecodedFrame> decoded = decode_frame(frame, 1 << 24);
      ASSERT_TRUE(decoded.ok()) << decoded.status().message();
      EXPECT_EQ(decoded.value().header.sequence, f);
      EXPECT_EQ(decoded.value().header.version, chunk_points ? kChunkVersion : kFrameVersion);
      EXPECT_EQ(decoded.value().cloud.size(), progress[f].points);
      if (chunk_points) {
        EXPECT_GE(progress[f].chunks, 3u) << "40,000 points in chunks of about 10,000";
        EXPECT_EQ(decoded.value().header.codec, PayloadCodec::Zstd);
      } else {
        EXPECT_EQ(progress[f].chunks, 1u);
      }
    }
    EXPECT_EQ(at, sent.size());
    if (!chunk_points) continue;
    // Recorded (--record: a .pxf file a frame) and served pre-encoded (--pre-encoded): the same
    // chunk messages, under the new sequence, send time and CRC.
    const std::string dir = ::testing::TempDir() + "px_chunk_serve_" + std::to_string(::getpid());
    std::filesystem::remove_all(dir);
    {
      auto rec = Recording::start(dir);
      ASSERT_TRUE(rec.ok()) << rec.status().message();
      for (const std::vector<char>& m : sent) ASSERT_TRUE(rec.value()->write(m).ok());
      EXPECT_EQ(rec.value()->frames(), 2u);
      ASSERT_TRUE(rec.value()->finish().ok());
    }
    StatusOr<EncodedFrames> frames = EncodedFrames::open(dir);
    ASSERT_TRUE(frames.ok()) << frames.status().message();
    ASSERT_EQ(frames.value().size(), 2u);
    EXPECT_TRUE(frames.value().chunked());
    at = 0;
    for (std::uint64_t f = 0; f < 2; ++f) {
      StatusOr<EncodedFrames::Message> m = frames.value().message(f, 70 + f);
      ASSERT_TRUE(m.ok()) << m.status().message();
      ASSERT_EQ(m.value().messages.size(), progress[f].chunks);
      EXPECT_EQ(m.value().points, progress[f].points_sent);
      for (const std::vector<char>& replayed : m.value().messages) {
        const std::vector<char>& live = sent[at++];
        const FrameView r = parse_frame_message(replayed, 1 << 24).value(), l = parse_frame_message(live, 1 << 24).value();
        EXPECT_EQ(r.header.sequence, 70 + f);
        EXPECT_EQ(r.header.chunk_index, l.header.chunk_index);
        EXPECT_EQ(r.header.frame_points, l.header.frame_points);
        EXPECT_TRUE(std::equal(r.payload.begin(), r.payload.end(), l.payload.begin(), l.payload.end()));
        EXPECT_TRUE(std::equal(replayed.begin() + 24, replayed.begin() + std::ptrdiff_t(kChunkHeaderBytes - 4), live.begin() + 24))
            << "the fields after the send time";
      }
    }
    // A frame whose chunks stop short, or come twice, is no recording.
    const std::string cut = dir + "_cut";
    std::filesystem::remove_all(cut);
    {
      auto rec = Recording::start(cut).value();
      ASSERT_TRUE(rec->write(sent[0]).ok());
      const Status twice = rec->write(sent[0]);
      ASSERT_FALSE(twice.ok());
      EXPECT_NE(twice.message().find("twice"), std::string::npos) << twice.message();
      const Status finished = rec->finish();
      ASSERT_FALSE(finished.ok());
      EXPECT_NE(finished.message().find("chunks: nothing recorded"), std::string::npos) << finished.message();
    }
    EXPECT_FALSE(std::filesystem::exists(cut));
    std::filesystem::remove_all(dir);
  }
}

// encode_chunks with a sink: each chunk's message handed over as it is encoded, one call at
// a time, every chunk once; together they are the frame encode_chunks returns (the same
// points, decoded). The sink's error stops the frame: no chunk is handed over after it.
TEST(ChunkCodec, EachChunkIsHandedOverAsItIsEncoded) {
  const PointCloud c = sheet(30000);
  for (const PayloadCodec codec : {PayloadCodec::Zstd, PayloadCodec::Draco}) {
    const FrameEncoding e = encoding(codec, 1000);
    const FrameChunks chunks = split_frame(c, e.chunk_points);
    ASSERT_GE(chunks.size(), 20u);
    FrameMessages handed;
    std::atomic<int> inside{0};
    bool overlapped = false;
    const Status s = encode_chunks(chunks, 4, e, [&](std::span<const char> m) {
      if (inside.fetch_add(1) != 0) overlapped = true;
      handed.emplace_back(m.begin(), m.end());
      std::this_thread::sleep_for(1ms);  // room for a second encoder to call in meanwhile, were it let
      inside.fetch_sub(1);
      return ok_status();
    });
    ASSERT_TRUE(s.ok()) << s.message();
    EXPECT_FALSE(overlapped) << "two sink calls at once";
    ASSERT_EQ(handed.size(), chunks.size());
    std::set<std::uint16_t> indices;
    for (const std::vector<char>& m : handed) indices.insert(parse_frame_message(m, 1 << 24).value().header.chunk_index);
    EXPECT_EQ(indices.size(), chunks.size()) << "every chunk once";
    const DecodedFrame a = decode_frame(handed, 1 << 24).value(), b = decode_frame(encode_chunks(chunks, 4, e).value(), 1 << 24).value();
    EXPECT_EQ(a.cloud.x, b.cloud.x);
    EXPECT_EQ(a.cloud.z, b.cloud.z);
    EXPECT_EQ(a.cloud.color, b.cloud.color);
    int calls = 0;
    const Status failed = encode_chunks(chunks, 5, e, [&](std::span<const char>) {
      return ++calls == 3 ? Status::error("the socket is gone") : ok_status();
    });
    ASSERT_FALSE(failed.ok());
    EXPECT_EQ(failed.message(), "the socket is gone");
    EXPECT_EQ(calls, 3) << "no chunk handed over after the sink's error";
  }
}

// serve's frames come from a pipeline: frame f + 1 is made (the source, the level of detail,
// the split) while frame f is encoded and sent. Told which frames the source was asked for,
// and able to fail one.
class WatchedSource final : public FrameSource {
 public:
  WatchedSource(std::unique_ptr<FrameSource> inner, std::size_t fail_at)
      : FrameSource(inner->color_policy()), inner_(std::move(inner)), fail_at_(fail_at) {}
  std::size_t frame_count() const override { return 0; }
  bool animated() const override { return true; }
  std::string describe() const override { return "watched " + inner_->describe(); }
  StatusOr<PointCloud> load(std::size_t f, StageTimer& timer) override {
    asked = std::max(asked.load(), f + 1);
    if (f == fail_at_) return Status::error("frame " + std::to_string(f) + " cannot be made");
    return inner_->load(f, timer);
  }
  std::atomic<std::size_t> asked{0};  // the frames asked for: 0 .. asked - 1

 private:
  std::unique_ptr<FrameSource> inner_;
  std::size_t fail_at_;
};

TEST(ChunkServe, TheNextFrameIsMadeWhileThisOneIsSent) {
  const Display d = load_display("paper").value();
  for (const std::size_t chunk_points : {std::size_t(10000), std::size_t(0)}) {
    WatchedSource source(open_frame_source("", 40000).value(), std::size_t(-1));
    FramePlacer placer(source, d, FitMode::Auto);
    ServeOptions o;
    o.frames = 3;
    o.fps = 0;
    o.encoding.chunk_points = chunk_points;
    if (chunk_points == 0) o.encoding.codec = PayloadCodec::Draco;
    std::vector<std::uint64_t> sequences;
    bool made_meanwhile = false;
    const std::atomic<bool> stop{false};
    const Status s = serve(
        placer,
        [&](std::span<const char> m) {
          const std::uint64_t seq = parse_frame_message(m, 1 << 24).value().header.sequence;
          // Frame 0's first message, still being sent: frame 1 is being made already.
          if (sequences.empty()) made_meanwhile = wait_until([&] { return source.asked.load() >= 2; }, 5s);
          sequences.push_back(seq);
          return ok_status();
        },
        o, nullptr, stop);
    ASSERT_TRUE(s.ok()) << s.message();
    EXPECT_TRUE(made_meanwhile) << "frame 1 was not asked for while frame 0 was sent (" << source.asked.load() << ")";
    EXPECT_TRUE(std::is_sorted(sequences.begin(), sequences.end())) << "a frame's messages one after another, frames in order";
    ASSERT_FALSE(sequences.empty());
    EXPECT_EQ(sequences.back(), 2u);
    EXPECT_LE(source.asked.load(), 3u) << "no frame made past --frames";
  }
}

// A display-aware level sent in chunks is split by the second stage, from the level left in
// its slot's own builder while the first stage builds the next frame's in the other: each
// frame's messages are, but for their send time and CRC, those of that frame's level made,
// split and encoded on its own (a slot's chunks left from its frame before fail it).
TEST(ChunkServe, EachDisplayAwareFrameIsItsOwnLevel) {
  const Display d = load_display("paper").value();
  std::unique_ptr<FrameSource> source = open_frame_source("", 60000).value();
  FramePlacer placer(*source, d, FitMode::Auto);
  ServeOptions o;
  o.frames = 5;
  o.fps = 0;
  o.encoding.chunk_points = 4000;
  o.display_aware = DisplayAware{d};
  const Served served = serve_all(placer, o);
  ASSERT_TRUE(served.status.ok()) << served.status.message();
  const std::vector<std::vector<char>>& sent = served.sent;
  const std::vector<ServeProgress>& progress = served.progress;
  ASSERT_EQ(progress.size(), 5u);
  std::unique_ptr<FrameSource> again = open_frame_source("", 60000).value();
  FramePlacer alone(*again, d, FitMode::Auto);
  LodBuilder builder;
  std::size_t at = 0;
  for (std::size_t f = 0; f < 5; ++f) {
    const DisplayLevel level = display_level(*alone.frame(f).value()->cloud, *o.display_aware, builder);
    ASSERT_EQ(progress[f].points_sent, level.points.size());
    ASSERT_LT(level.points.size(), progress[f].points) << "a level: fewer points than made";
    EXPECT_GT(progress[f].split_ms, 0.0) << "the split's time still reported";
    FrameEncoding e = o.encoding;
    e.quant_bits = level.quant_bits;
    const std::vector<std::vector<char>> own = encode_chunks(split_frame(level.points, e.chunk_points), f, e).value();
    ASSERT_EQ(progress[f].chunks, own.size()) << "frame " << f;
    for (std::size_t k = 0; k < own.size(); ++k) {  // (sent as each is encoded: in any order)
      const std::vector<char>& live = sent[at++];
      const std::vector<char>& m = own[parse_frame_message(live, 1 << 24).value().header.chunk_index];
      ASSERT_EQ(m.size(), live.size()) << "frame " << f;
      EXPECT_TRUE(std::equal(m.begin(), m.begin() + 16, live.begin())) << "frame " << f << ": the fields before the send time";
      EXPECT_TRUE(std::equal(m.begin() + 24, m.begin() + std::ptrdiff_t(kChunkHeaderBytes - 4), live.begin() + 24))
          << "frame " << f << ": the fields after the send time";
      EXPECT_TRUE(std::equal(m.begin() + std::ptrdiff_t(kChunkHeaderBytes), m.end(), live.begin() + std::ptrdiff_t(kChunkHeaderBytes)))
          << "frame " << f << ": the payload";
    }
  }
  EXPECT_EQ(at, sent.size());
}

// A frame that cannot be made stops serving with its error, after the frames before it were
// sent whole; stopping (the stop flag) ends serving at once; neither leaves the maker running.
TEST(ChunkServe, AFrameThatCannotBeMadeStopsServingAfterTheOnesBefore) {
  const Display d = load_display("paper").value();
  WatchedSource source(open_frame_source("", 20000).value(), 2);
  FramePlacer placer(source, d, FitMode::Auto);
  ServeOptions o;
  o.frames = 10;
  o.fps = 0;
  o.encoding.chunk_points = 5000;
  std::vector<ServeProgress> progress;
  std::set<std::uint64_t> sent;
  const std::atomic<bool> stop{false};
  const Status s = serve(
      placer,
      [&](std::span<const char> m) {
        sent.insert(parse_frame_message(m, 1 << 24).value().header.sequence);
        return ok_status();
      },
      o, [&](const ServeProgress& p) { progress.push_back(p); }, stop);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("frame 2 cannot be made"), std::string::npos) << s.message();
  EXPECT_EQ(progress.size(), 2u);
  EXPECT_EQ(sent, (std::set<std::uint64_t>{0, 1}));
  EXPECT_EQ(source.asked.load(), 3u) << "nothing made after the frame that failed";

  WatchedSource endless(open_frame_source("", 20000).value(), std::size_t(-1));
  FramePlacer placer2(endless, d, FitMode::Auto);
  o.frames = 0;  // until stopped
  std::atomic<bool> halt{false};
  std::size_t frames = 0;
  const Status stopped = serve(
      placer2, [&](std::span<const char>) { return ok_status(); }, o,
      [&](const ServeProgress& p) {
        frames = p.sent;
        if (p.sent == 4) halt = true;
      },
      halt);
  ASSERT_TRUE(stopped.ok()) << stopped.message();
  EXPECT_EQ(frames, 4u);
  EXPECT_LE(endless.asked.load(), 6u) << "the maker runs at most a frame or two ahead";
}

// --chunk-points auto: small chunks for a wall's tile, so that its panels can drop some.
TEST(ChunkServe, AutoChunkPointsAreSmallForAWallsTile) {
  Display d = load_display("paper").value();
  EXPECT_EQ(auto_chunk_points(d), FrameEncoding{}.chunk_points);
  d.tile.of_x = 2;
  d.tile.at_x = 1;
  EXPECT_EQ(auto_chunk_points(d), kWallChunkPoints);
  d.tile = Tile{};
  d.tile.of_y = 3;
  EXPECT_EQ(auto_chunk_points(d), std::size_t(4096));
}

// --- On loopback ---

// Sends each message and waits until the subscriber has taken it off the socket, one message
// on its way at a time. With the subscriber's ZMQ_RCVHWM at 2 (before version 2 raised it)
// PUB dropped one chunk a run, the same one each time; none since, but a message not taken
// within 3 s is still sent once more (a duplicate, had the first been only slow, is refused
// as "twice" and fails the counts below: it cannot make the test pass).
void send_each(Publisher& pub, const Subscriber& sub, const FrameMessages& messages) {
  for (const std::vector<char>& m : messages) {
    const std::uint64_t before = sub.stats().messages;
    ASSERT_TRUE(pub.send(m).ok());
    const bool quick = wait_until([&] { return sub.stats().messages > before; }, 3s);
    if (!quick) {
      ASSERT_TRUE(pub.send(m).ok());
    }
    ASSERT_TRUE(wait_until([&] { return sub.stats().messages > before; }))
        << "message " << (&m - messages.data()) << " of " << messages.size() << ": " << sub.stats().last_error;
  }
}

// A subscriber of pub (frames up to 4 MiB), connected once a repeater's frame has come:
// next is the sequence to send after the repeater's, generation the frame taken. (Null on a
// failure, which it reports.)
void connect_after_repeats(Publisher& pub, std::unique_ptr<Subscriber>& sub, std::uint64_t& next, std::uint64_t& generation) {
  SubscriberOptions o;
  o.max_frame_bytes = 1 << 22;
  StatusOr<std::unique_ptr<Subscriber>> connected = Subscriber::connect(pub.endpoint(), o);
  ASSERT_TRUE(connected.ok()) << connected.status().message();
  Repeater r(pub, 200);  // until the subscriber is connected
  std::optional<Subscriber::Frame> f = connected.value()->take_newer(0, kDeadline);
  ASSERT_TRUE(f);
  generation = f->generation;
  r.stop();
  next = r.next_sequence();
  sub = std::move(connected).value();
  // The repeater's last frames, if any were on their way, taken.
  while (std::optional<Subscriber::Frame> last = sub->take_newer(generation, 500ms)) generation = last->generation;
}

// A publisher and its subscriber, connected as connect_after_repeats connects them.
struct Connected {
  std::unique_ptr<Publisher> pub;
  std::unique_ptr<Subscriber> sub;
  std::uint64_t next = 0, generation = 0;
};
Connected connected() {
  Connected c;
  c.pub = publisher();
  EXPECT_TRUE(c.pub);
  if (c.pub) connect_after_repeats(*c.pub, c.sub, c.next, c.generation);
  return c;
}

// A panel decodes a frame's chunks as they arrive, not once the frame is whole: with all its
// chunks but the last sent, those are decoded already; the last one completes the frame,
// whose points are the whole frame's, in chunk order, whichever order the chunks came in.
TEST(ChunkLoopback, ChunksAreDecodedAsTheyArrive) {
  Connected c = connected();
  ASSERT_TRUE(c.sub);
  Publisher& pub = *c.pub;
  Subscriber& sub = *c.sub;
  std::uint64_t next = c.next, generation = c.generation;
  for (const PayloadCodec codec : {PayloadCodec::Zstd, PayloadCodec::Draco}) {
    const FrameMessages frame = chunked(sheet(20000, 6), next, encoding(codec, 2000));
    ASSERT_GE(frame.size(), 8u);
    // zstd's in chunk order (each decoded into its place in the frame); Draco's with chunk 0
    // last (the others decoded apart, and put in place once the frame is whole).
    FrameMessages order = frame;
    if (codec == PayloadCodec::Draco) std::rotate(order.begin(), order.begin() + 1, order.end());
    const std::uint64_t early = sub.stats().chunks_early;
    send_each(pub, sub, FrameMessages(order.begin(), order.end() - 1));
    EXPECT_TRUE(wait_until([&] { return sub.stats().chunks_early - early >= frame.size() - 1; }, 60s))
        << sub.stats().chunks_early - early << " of the " << frame.size() - 1 << " chunks sent decoded before the last came";
    EXPECT_FALSE(sub.take_newer(generation, 0ms)) << "a frame shown before it was whole";
    send_each(pub, sub, FrameMessages(order.end() - 1, order.end()));
    std::optional<Subscriber::Frame> shown = sub.take_newer(generation, kDeadline);
    ASSERT_TRUE(shown);
    generation = shown->generation;
    EXPECT_EQ(shown->header.sequence, next);
    const DecodedFrame whole = decode_frame(frame, 1 << 22).value();
    EXPECT_EQ(shown->cloud.x, whole.cloud.x);
    EXPECT_EQ(shown->cloud.y, whole.cloud.y);
    EXPECT_EQ(shown->cloud.color, whole.cloud.color);
    EXPECT_EQ(shown->cloud.radius, whole.cloud.radius);
    EXPECT_EQ(shown->header.point_count, whole.header.point_count);
    EXPECT_EQ(shown->header.payload_bytes, whole.header.payload_bytes);
    ++next;
  }
}

// A frame superseded before the panel took it lends its arrays to the next frame decoded as
// its chunks come (the subscriber keeps them: no allocation, zeroing or page faults a frame):
// that frame, smaller or larger than the one whose arrays it was decoded into, holds exactly
// its own points.
TEST(ChunkLoopback, AFrameDecodedIntoASupersededFramesArraysHoldsItsOwnPoints) {
  Connected c = connected();
  ASSERT_TRUE(c.sub);
  Publisher& pub = *c.pub;
  Subscriber& sub = *c.sub;
  std::uint64_t next = c.next, generation = c.generation;
  unsigned seed = 20;
  for (const std::size_t points : {std::size_t(6000), std::size_t(30000)}) {
    // (A frame is decoded as it comes only where the decoder is idle as it begins: on a busy
    // machine it may not yet be, so each size is tried until one was, waiting longer each time
    // for the decoder to go idle: 50 ms, then 100, 200, ... up to 3.2 s.)
    bool early_decoded = false;
    for (int attempt = 0; attempt < 8 && !early_decoded; ++attempt) {
      // Two frames of 12,000 points, the first superseded by the second, unseen.
      const std::uint64_t superseded = sub.stats().superseded;
      for (int k = 0; k < 2; ++k) {
        const std::uint64_t decoded = sub.stats().decoded;
        send_each(pub, sub, chunked(sheet(12000, seed++), next++, encoding(PayloadCodec::Zstd, 2000)));
        ASSERT_TRUE(wait_until([&] { return sub.stats().decoded > decoded; }));
      }
      ASSERT_GT(sub.stats().superseded, superseded);
      // (the decoder is idle again just after it counts a frame)
      std::this_thread::sleep_for(50ms * (1 << std::min(attempt, 6)));
      const std::uint64_t early = sub.stats().chunks_early, decoded = sub.stats().decoded;
      const FrameMessages frame = chunked(sheet(points, seed++), next, encoding(PayloadCodec::Zstd, 2000));
      // All but the last chunk, time for their decodes to begin (TBB's threads may be slow to
      // start on a busy machine), then the last.
      send_each(pub, sub, FrameMessages(frame.begin(), frame.end() - 1));
      (void)wait_until([&] { return sub.stats().chunks_early > early; }, 5s);
      send_each(pub, sub, FrameMessages(frame.end() - 1, frame.end()));
      ASSERT_TRUE(wait_until([&] { return sub.stats().decoded > decoded; }));
      std::optional<Subscriber::Frame> shown = sub.take_newer(generation, kDeadline);
      ASSERT_TRUE(shown);
      generation = shown->generation;
      EXPECT_EQ(shown->header.sequence, next);
      early_decoded = sub.stats().chunks_early > early;
      const DecodedFrame whole = decode_frame(frame, 1 << 22).value();
      ASSERT_EQ(shown->cloud.size(), points);
      EXPECT_EQ(shown->cloud.x, whole.cloud.x);
      EXPECT_EQ(shown->cloud.y, whole.cloud.y);
      EXPECT_EQ(shown->cloud.z, whole.cloud.z);
      EXPECT_EQ(shown->cloud.color, whole.cloud.color);
      EXPECT_EQ(shown->cloud.radius, whole.cloud.radius);
      EXPECT_EQ(shown->cloud.origin, whole.cloud.origin);
      ++next;
    }
    EXPECT_TRUE(early_decoded) << "no frame of " << points << " points was decoded as it came";
  }
}

// Frames of chunks in both codecs, and the choice for a frame with a chunk missing or
// corrupt: it is counted incomplete and never shown; the panel keeps the last complete
// frame until a complete one comes.
TEST(ChunkLoopback, AnIncompleteFrameIsCountedAndTheLastCompleteFrameKept) {
  Connected c = connected();
  ASSERT_TRUE(c.sub);
  Publisher& pub = *c.pub;
  Subscriber& sub = *c.sub;
  std::uint64_t next = c.next, generation = c.generation;

  const PointCloud one = sheet(9000, 3), two = sheet(9000, 4), three = sheet(9000, 5);
  const FrameMessages complete = chunked(one, next, encoding(PayloadCodec::Zstd, 3000));
  ASSERT_GE(complete.size(), 3u);
  send_each(pub, sub, complete);
  std::optional<Subscriber::Frame> shown = sub.take_newer(generation, kDeadline);
  ASSERT_TRUE(shown);
  EXPECT_EQ(shown->header.sequence, next);
  EXPECT_EQ(shown->cloud.x, decode_frame(complete, 1 << 22).value().cloud.x);
  generation = shown->generation;
  const StreamStats before = sub.stats();  // after a complete frame of chunks (and any gap before it)
  // Frame next + 1 without its chunk 1, frame next + 2 (Draco) with chunk 0's payload corrupt
  // (a bit the CRC catches), frame next + 3 whose zstd payload is bad under a good CRC.
  FrameMessages missing = chunked(two, next + 1, encoding(PayloadCodec::Zstd, 3000));
  missing.erase(missing.begin() + 1);
  FrameMessages corrupt = chunked(two, next + 2, encoding(PayloadCodec::Draco, 3000));
  corrupt[0][kChunkHeaderBytes + 10] ^= 0x04;
  FrameMessages undecodable = chunked(two, next + 3, encoding(PayloadCodec::Zstd, 3000));
  put_u(undecodable[1], kChunkHeaderBytes + 12, 0, 4);  // step 0
  fix_chunk(undecodable[1]);
  send_each(pub, sub, missing);
  send_each(pub, sub, corrupt);
  send_each(pub, sub, undecodable);
  // Then a complete frame; the three before it were never shown.
  const FrameMessages last = chunked(three, next + 4, encoding(PayloadCodec::Draco, 3000));
  send_each(pub, sub, last);
  shown = sub.take_newer(generation, kDeadline);
  ASSERT_TRUE(shown);
  EXPECT_EQ(shown->header.sequence, next + 4);
  EXPECT_EQ(shown->cloud.size(), three.size());
  const StreamStats s = sub.stats();
  EXPECT_EQ(s.incomplete - before.incomplete, 3u) << s.last_error;
  EXPECT_EQ(s.corrupt - before.corrupt, 2u) << s.last_error;  // the CRC, and the zstd payload
  EXPECT_EQ(s.decoded - before.decoded, 1u);                  // the complete one only
  EXPECT_EQ(s.dropped, before.dropped);                       // every frame was begun: none dropped
  EXPECT_EQ(s.messages - before.messages, missing.size() + corrupt.size() + undecodable.size() + last.size());
}

}  // namespace
}  // namespace px
