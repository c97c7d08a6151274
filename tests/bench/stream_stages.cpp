// Where a live stream's time goes (docs/streaming.md "Where live time goes"): for frames of
// the animated default scene placed on a display, the milliseconds of each stage a live
// `serve` and a panel run per frame, medians over --frames frames: making the frame (the
// scene animated and placed), the display-aware level of detail, Draco's encode (quantising
// included: libdraco does both in one call), the message (header, copy and CRC), and on the
// panel the message's checks (CRC) and Draco's decode. Then, with --codecs, every codec and
// setting (version 1's Draco; version 2's chunks of Draco or zstd at each level; each on the
// frame and on the display-aware level): encode and decode ms (the chunks in parallel on
// every core, as serve and the panel run them; version 2's split into chunks apart), payload
// bytes a point sent, and the position
// error against the quantisation step (max and RMS over the coordinates, the decoded points
// against the points sent, in the order sent). With --wall C,R (instead of the tables above):
// the frames placed on a wall of C x R panels of --display, sent as serve --display wall sends
// them (the wall's display-aware level, zstd chunks of each --chunk-points), and each tile's
// panel decoding them with and without dropping the chunks outside its views (stream/
// chunk_cull.h, for MVR and for MDIBR's guard band): chunks and points decoded, decode ms
// (medians over the frames, the chunks in parallel). Not a test: it prints Markdown tables.
// Usage:
//   px_stream_stages [--points 200000,500000,1000000] [--frames R] [--display paper|FILE]
//                    [--codecs] [--zstd-levels -5,1,3] [--speeds 0,10]
//                    [--wall C,R [--chunk-points 65536,4096]]
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include "core/stats.h"
#include "io/draco.h"
#include "lod/lod.h"
#include "source/frame_source.h"
#include "stream/chunk_cull.h"
#include "stream/frame_codec.h"
#include "stream/serve.h"
#include "stream_bench.h"

namespace px {
namespace {

struct Error {
  double max = 0, rms = 0;  // in steps
};
// The decoded points against those sent (the same order), per coordinate.
Error error_of(const PointCloud& sent, const PointCloud& got, double step) {
  Error e;
  double sum = 0;
  const std::array<const std::vector<float>*, 3> a = {&sent.x, &sent.y, &sent.z}, b = {&got.x, &got.y, &got.z};
  for (std::size_t k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < sent.size(); ++i) {
      const double d = (got.origin[k] + double((*b[k])[i])) - (sent.origin[k] + double((*a[k])[i]));
      e.max = std::max(e.max, std::abs(d));
      sum += d * d;
    }
  e.max /= step;
  e.rms = std::sqrt(sum / double(3 * sent.size())) / step;
  return e;
}

using bench::ms_of;
constexpr auto longs = bench::numbers;

// One row: the codec's encode and decode (medians over the frames), bytes a point sent, and
// the error of the last frame.
void codec_table(const std::vector<long>& sizes, int frames, const Display& d, const std::vector<long>& zstd_levels,
                 const std::vector<long>& speeds) {
  std::printf("\nEvery codec, %d frames each, medians; encode and decode with the chunks in parallel\n\n", frames);
  std::printf(
      "| points made | points sent | codec | chunks | split ms | encode ms | decode ms | bytes/point sent | max error (steps) | "
      "RMS error (steps) |\n|---|---|---|---|---|---|---|---|---|---|\n");
  for (const long n : sizes) {
    StatusOr<std::unique_ptr<FrameSource>> source = open_frame_source("", std::size_t(n));
    if (!source.ok()) return;
    FramePlacer placer(*source.value(), d, FitMode::Auto);
    LodBuilder builder;
    const DisplayAware aware{d, DisplayAware{}.tolerance_px, DisplayAware{}.cell_fraction};
    std::vector<PointCloud> made, level;
    std::vector<int> level_bits;
    for (int f = 0; f < frames; ++f) {
      made.push_back(*placer.frame(std::size_t(f)).value()->cloud);
      DisplayLevel l = display_level(made.back(), aware, builder);
      level.push_back(std::move(l.points));
      level_bits.push_back(l.quant_bits);
    }
    struct Setting {
      std::string name;
      FrameEncoding e;
    };
    std::vector<Setting> settings;
    for (const long speed : speeds) {
      FrameEncoding e;
      e.speed = int(speed);
      e.codec = PayloadCodec::Draco;
      e.chunk_points = 0;
      settings.push_back({"Draco, version 1 (one message), speed " + std::to_string(speed), e});
      e.chunk_points = FrameEncoding{}.chunk_points;
      settings.push_back({"Draco chunks, speed " + std::to_string(speed), e});
    }
    for (const long level_z : zstd_levels) {
      FrameEncoding e;
      e.codec = PayloadCodec::Zstd;
      e.zstd_level = int(level_z);
      settings.push_back({"zstd chunks, level " + std::to_string(level_z), e});
    }
    for (const bool aware_level : {false, true}) {
      for (const Setting& s : settings) {
        std::vector<double> split, enc, dec;
        std::size_t bytes = 0, sent = 0, chunks = 0;
        Error err;
        for (int f = 0; f < frames; ++f) {
          FrameEncoding e = s.e;
          const PointCloud& cloud = aware_level ? level[std::size_t(f)] : made[std::size_t(f)];
          if (aware_level) e.quant_bits = level_bits[std::size_t(f)];
          FrameMessages m;
          PointCloud order;  // the points as sent, in the order sent
          if (e.chunk_points == 0) {
            enc.push_back(ms_of([&] { m = {encode_frame(cloud, 0, e).value()}; }));
            order = cloud;
          } else {
            FrameChunks c;
            split.push_back(ms_of([&] { c = split_frame(cloud, e.chunk_points); }));
            enc.push_back(ms_of([&] { m = encode_chunks(c, 0, e).value(); }));
            order = std::move(c.points);
          }
          DecodedFrame out;
          dec.push_back(ms_of([&] { out = decode_frame(m, std::size_t(1) << 30).value(); }));
          bytes = 0;
          for (const std::vector<char>& one : m)
            bytes += one.size() - (e.chunk_points == 0 ? kFrameHeaderBytes : kChunkHeaderBytes);
          sent = cloud.size();
          chunks = m.size();
          err = error_of(order, out.cloud, frame_step(bounds(cloud), e.quant_bits));
        }
        std::printf("| %ld | %zu | %s%s | %zu | %s | %.1f | %.1f | %.2f | %.3f | %.3f |\n", n, sent, s.name.c_str(),
                    aware_level ? ", display-aware" : "", chunks,
                    split.empty() ? "-" : std::to_string(median(split)).substr(0, 5).c_str(), median(enc), median(dec),
                    double(bytes) / double(sent), err.max, err.rms);
        std::fflush(stdout);
      }
    }
  }
}

// --wall: each tile's panel decoding the wall's frames, every chunk or only its own.
void wall_table(const std::vector<long>& sizes, int frames, const Display& panel, int cols, int rows,
                const std::vector<long>& chunk_points) {
  Display wall = panel;
  wall.panel_px_x *= cols, wall.panel_px_y *= rows;
  wall.panel_width_m *= cols;
  std::printf("\nA %d x %d wall of these panels, %d frames each, medians; decoded with the chunks in parallel\n\n", cols, rows, frames);
  std::printf("| points made | points sent | chunk points | tile | dropping for | chunks decoded / of | points decoded | decode ms "
              "| decode ms, every chunk |\n|---|---|---|---|---|---|---|---|---|\n");
  for (const long n : sizes) {
    StatusOr<std::unique_ptr<FrameSource>> source = open_frame_source("", std::size_t(n));
    if (!source.ok()) return;
    FramePlacer placer(*source.value(), wall, FitMode::Auto);
    LodBuilder builder;
    const DisplayAware aware{wall, DisplayAware{}.tolerance_px, DisplayAware{}.cell_fraction};
    std::vector<DisplayLevel> sent;
    for (int f = 0; f < frames; ++f) sent.push_back(display_level(*placer.frame(std::size_t(f)).value()->cloud, aware, builder));
    for (const long cp : chunk_points) {
      std::vector<FrameMessages> messages;
      for (const DisplayLevel& l : sent) {
        FrameEncoding e;
        e.quant_bits = l.quant_bits;
        e.chunk_points = std::size_t(cp);
        messages.push_back(encode_chunks(split_frame(l.points, e.chunk_points), 0, e).value());
      }
      for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
          Display tile = panel;
          tile.tile = {cols, rows, c, r};
          // The panel's placement: its fit of the first frame (FramePlacer's).
          const Placement p = compute_placement(decode_frame(messages[0], std::size_t(1) << 30).value().cloud, tile, FitMode::Auto);
          for (const bool guard : {false, true}) {
            const ChunkFilter keep = ChunkCuller(tile, p, guard).filter();
            std::vector<double> ms, all_ms, chunks, points;
            for (const FrameMessages& m : messages) {  // (the two decodes one after the other: the same load)
              DecodedFrame out;
              all_ms.push_back(ms_of([&] { (void)decode_frame(m, std::size_t(1) << 30).value(); }));
              ms.push_back(ms_of([&] { out = decode_frame(m, std::size_t(1) << 30, keep).value(); }));
              chunks.push_back(double(out.chunks_decoded));
              points.push_back(double(out.cloud.size()));
            }
            std::printf("| %ld | %zu | %ld | %d, %d | %s | %.0f / %zu | %.0f | %.1f | %.1f |\n", n, sent.back().points.size(), cp, c, r,
                        guard ? "MDIBR (guard band)" : "MVR", median(chunks), messages.back().size(), median(points), median(ms),
                        median(all_ms));
            std::fflush(stdout);
          }
        }
    }
  }
}

int run(int argc, char** argv) {
  std::vector<long> sizes = {200000, 500000, 1000000};
  std::string display = "paper";
  int frames = 5;
  bool codecs = false;
  std::vector<long> zstd_levels = {-5, 1, 3}, speeds = {0, 10}, wall, chunk_points = {65536, 4096};
  for (int i = 1; i < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--codecs") {
      codecs = true;
      --i;
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "px_stream_stages: %s needs a value\n", a.c_str());
      return 2;
    }
    if (a == "--zstd-levels") zstd_levels = longs(argv[i + 1]);
    else if (a == "--speeds") speeds = longs(argv[i + 1]);
    else if (a == "--points") sizes = longs(argv[i + 1]);
    else if (a == "--frames") frames = std::atoi(argv[i + 1]);
    else if (a == "--display") display = argv[i + 1];
    else if (a == "--wall") wall = longs(argv[i + 1]);
    else if (a == "--chunk-points") chunk_points = longs(argv[i + 1]);
    else {
      std::fprintf(stderr, "px_stream_stages: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  StatusOr<Display> d = load_display(display);
  if (!d.ok()) {
    std::fprintf(stderr, "px_stream_stages: %s\n", d.status().message().c_str());
    return 1;
  }
  if (!wall.empty()) {
    if (wall.size() != 2 || wall[0] < 1 || wall[1] < 1 || wall[0] > kMaxWallPanels || wall[1] > kMaxWallPanels) {
      std::fprintf(stderr, "px_stream_stages: --wall C,R: 1 to %d panels a side\n", kMaxWallPanels);
      return 2;
    }
    wall_table(sizes, frames, d.value(), int(wall[0]), int(wall[1]), chunk_points);
    return 0;
  }
  std::printf("Medians of %d frames of the animated default scene on %s; ms a frame\n\n", frames, display.c_str());
  std::printf(
      "| points made | make | level of detail | points in the level | Draco encode (quantising included) | message (copy, CRC) "
      "| panel: check (CRC) | panel: Draco decode | Draco encode, level | Draco decode, level |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (const long n : sizes) {
    StatusOr<std::unique_ptr<FrameSource>> source = open_frame_source("", std::size_t(n));
    if (!source.ok()) {
      std::fprintf(stderr, "px_stream_stages: %s\n", source.status().message().c_str());
      return 1;
    }
    FramePlacer placer(*source.value(), d.value(), FitMode::Auto);
    LodBuilder builder;
    const DisplayAware aware{d.value(), DisplayAware{}.tolerance_px, DisplayAware{}.cell_fraction};
    std::vector<double> make, lod, encode, message, check, decode, encode_level, decode_level, level_points;
    std::size_t made = 0;
    for (int f = 0; f < frames; ++f) {
      PlacedFrame* frame = nullptr;
      make.push_back(ms_of([&] { frame = placer.frame(std::size_t(f)).value(); }));
      const PointCloud& cloud = *frame->cloud;
      made = cloud.size();
      DisplayLevel level;
      lod.push_back(ms_of([&] { level = display_level(cloud, aware, builder); }));
      level_points.push_back(double(level.points.size()));
      DracoEncoding e;
      e.quant_bits = FrameEncoding{}.quant_bits;
      e.speed = FrameEncoding{}.speed;
      e.radius = true;
      std::vector<char> payload, m;
      encode.push_back(ms_of([&] { payload = encode_draco(cloud, e, "frame").value(); }));
      FrameHeader h;
      h.point_count = std::uint32_t(cloud.size());
      message.push_back(ms_of([&] { m = make_frame_message(h, payload); }));
      FrameView v;
      check.push_back(ms_of([&] { v = parse_frame_message(m, m.size()).value(); }));
      decode.push_back(ms_of([&] { (void)parse_draco(v.payload, "frame", v.header.point_count).value(); }));
      e.quant_bits = level.quant_bits;
      encode_level.push_back(ms_of([&] { payload = encode_draco(level.points, e, "level").value(); }));
      decode_level.push_back(ms_of([&] { (void)parse_draco(payload, "level").value(); }));
    }
    std::printf("| %zu | %.1f | %.1f | %.0f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f |\n", made, median(make), median(lod),
                median(level_points), median(encode), median(message), median(check), median(decode), median(encode_level),
                median(decode_level));
    std::fflush(stdout);
  }
  if (codecs) codec_table(sizes, frames, d.value(), zstd_levels, speeds);
  return 0;
}

}  // namespace
}  // namespace px

int main(int argc, char** argv) { return px::run(argc, argv); }
