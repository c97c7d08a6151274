// The publisher's steady frames: once its buffers have their memory, splitting a frame into
// chunks and encoding them with the zstd codec, each chunk's message handed to the sink as
// it is made, allocates nothing (frame_codec.h). (The socket is not in this: libzmq copies
// each message it is given into a buffer of its own.)
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "stream/frame_codec.h"
#include "support/counting_new.h"

namespace px {
namespace {

// A frame of n points: a wavy sheet, coloured, with radii that vary.
PointCloud frame_of(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 0.3f);
  PointCloud c;
  for (std::size_t i = 0; i < n; ++i) {
    const float x = u(rng), y = u(rng);
    c.push(x, y, 0.05f + 0.02f * std::sin(30.0f * x));
    c.color.push_back(pack_rgba(std::uint8_t(x * 800), std::uint8_t(y * 800), std::uint8_t(i)));
    c.radius.push_back(0.0005f + 0.001f * float(rng() % 100) / 99.0f);
  }
  c.has_file_color = true;
  return c;
}

TEST(StreamAllocations, SteadyFramesAreSplitAndEncodedWithoutAllocating) {
  const PointCloud a = frame_of(120000, 1), b = frame_of(120000, 2);  // two frames, as the scene moves
  FrameEncoding e;
  e.codec = PayloadCodec::Zstd;
  e.chunk_points = 8192;
  FrameChunks chunks;
  std::size_t bytes = 0;
  const ChunkSink sink = [&bytes](std::span<const char> m) {
    bytes += m.size();
    return ok_status();
  };
  // Every thread's buffers get their memory in the first frames (TBB may give a thread any
  // chunk, so a few).
  for (std::uint64_t f = 0; f < 6; ++f) {
    split_frame(f % 2 ? b : a, e.chunk_points, chunks);
    ASSERT_TRUE(encode_chunks(chunks, f, e, sink).ok());
  }
  // Four steady frames allocate nothing. (On a loaded machine TBB may hand a chunk to a
  // thread for the first time only now, whose first buffer then allocates once: so up to
  // three tries of four frames each, the last of which must allocate nothing. A scratch made
  // per call allocates in every try.)
  std::vector<long> tries;
  for (std::uint64_t f = 6; tries.size() < 3 && (tries.empty() || tries.back() != 0);) {
    const long before = test::allocations();
    for (const std::uint64_t end = f + 4; f < end; ++f) {
      split_frame(f % 2 ? b : a, e.chunk_points, chunks);
      ASSERT_TRUE(encode_chunks(chunks, f, e, sink).ok());
    }
    tries.push_back(test::allocations() - before);
  }
  EXPECT_EQ(tries.back(), 0) << "allocations in each try of four steady frames: " << ::testing::PrintToString(tries);
  EXPECT_GT(bytes, 0u);
  // The counter sees them: the frame as a vector of messages allocates.
  const long counted_before = test::allocations();
  ASSERT_TRUE(encode_chunks(split_frame(a, e.chunk_points), 10, e).ok());
  EXPECT_GT(test::allocations() - counted_before, 0);
}

}  // namespace
}  // namespace px
