// Where a live stream's time goes (docs/streaming.md "Where live time goes"): for frames of
// the animated default scene placed on a display, the milliseconds of each stage a live
// `serve` and a panel run per frame, medians over --frames frames: making the frame (the
// scene animated and placed), the display-aware level of detail, Draco's encode (quantising
// included: libdraco does both in one call), the message (header, copy and CRC), and on the
// panel the message's checks (CRC) and Draco's decode. Not a test: it prints a Markdown
// table row per --points. Usage:
//   px_stream_stages [--points 200000,500000,1000000] [--frames R] [--display paper|FILE]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include "core/stats.h"
#include "io/draco.h"
#include "lod/lod.h"
#include "source/frame_source.h"
#include "stream/frame_codec.h"
#include "stream/serve.h"

namespace px {
namespace {

std::vector<long> longs(const char* s) {
  std::vector<long> v;
  for (const char* p = s; *p;) {
    v.push_back(std::atol(p));
    while (*p && *p != ',') ++p;
    if (*p) ++p;
  }
  return v;
}

double ms_of(const std::function<void()>& f) {
  const auto t = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

int run(int argc, char** argv) {
  std::vector<long> sizes = {200000, 500000, 1000000};
  std::string display = "paper";
  int frames = 5;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--points") sizes = longs(argv[i + 1]);
    else if (a == "--frames") frames = std::atoi(argv[i + 1]);
    else if (a == "--display") display = argv[i + 1];
    else { std::fprintf(stderr, "px_stream_stages: unknown option %s\n", a.c_str()); return 2; }
  }
  StatusOr<Display> d = load_display(display);
  if (!d.ok()) { std::fprintf(stderr, "px_stream_stages: %s\n", d.status().message().c_str()); return 1; }
  std::printf("Medians of %d frames of the animated default scene on %s; ms a frame\n\n", frames, display.c_str());
  std::printf("| points made | make | level of detail | points in the level | Draco encode (quantising included) | message (copy, CRC) "
              "| panel: check (CRC) | panel: Draco decode | Draco encode, level | Draco decode, level |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (const long n : sizes) {
    StatusOr<std::unique_ptr<FrameSource>> source = open_frame_source("", std::size_t(n));
    if (!source.ok()) { std::fprintf(stderr, "px_stream_stages: %s\n", source.status().message().c_str()); return 1; }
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
  return 0;
}

}  // namespace
}  // namespace px

int main(int argc, char** argv) { return px::run(argc, argv); }
