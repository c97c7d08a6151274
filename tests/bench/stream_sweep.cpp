// The stream's speed against error (docs/streaming.md): for one frame of the default scene
// placed on a display, each quantization (and the display-aware level), the bits per point,
// encode and decode milliseconds per frame (median of --repeat) at each encoder speed, and
// the SSIM of the EIA rendered from the decoded frame against the EIA of the frame itself.
// Not a test: it prints a Markdown table. Usage:
//   px_stream_sweep [--points N] [--display paper|FILE] [--method mvr|mdibr] [--repeat R]
//                   [--bits 8,10,...] [--speeds 0,5,10]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "core/stats.h"
#include "eval/metrics.h"
#include "lod/lod_view.h"
#include "render/frame_renderer.h"
#include "source/frame_source.h"
#include "stream/frame_codec.h"
#include "scene/scene.h"
#include "stream/serve.h"
#include "stream_bench.h"

namespace px {
namespace {

using bench::ms_of;

std::vector<int> ints(const char* s) {
  const std::vector<long> n = bench::numbers(s);
  return std::vector<int>(n.begin(), n.end());
}

std::vector<float> eia_luma(const Display& d, const RenderSettings& s, const PointCloud& cloud) {
  FrameRenderer r(d, s);
  r.render(cloud);
  return luma(r.eia().data);
}

int run(int argc, char** argv) {
  std::size_t points = 200000;
  std::string display = "paper", method = "mvr";
  int repeat = 3;
  std::vector<int> bits = {8, 9, 10, 11, 12, 13, 14, 16}, speeds = {0, 5, 10};
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--points") points = std::size_t(std::atol(argv[i + 1]));
    else if (a == "--display") display = argv[i + 1];
    else if (a == "--method") method = argv[i + 1];
    else if (a == "--repeat") repeat = std::atoi(argv[i + 1]);
    else if (a == "--bits") bits = ints(argv[i + 1]);
    else if (a == "--speeds") speeds = ints(argv[i + 1]);
    else { std::fprintf(stderr, "px_stream_sweep: unknown option %s\n", a.c_str()); return 2; }
  }
  StatusOr<Display> d = load_display(display);
  StatusOr<std::unique_ptr<FrameSource>> source = open_frame_source("", points);
  if (!d.ok() || !source.ok()) { std::fprintf(stderr, "px_stream_sweep: bad display or points\n"); return 1; }
  FramePlacer placer(*source.value(), d.value(), FitMode::Auto);
  StatusOr<PlacedFrame*> frame = placer.frame(0);
  if (!frame.ok()) { std::fprintf(stderr, "%s\n", frame.status().message().c_str()); return 1; }
  const PointCloud& cloud = *frame.value()->cloud;
  RenderSettings settings;
  settings.method = *parse_method(method);
  settings.lod = lod_policy(LodSelection{}, std::nullopt, true);  // as a stream renders: per frame
  const std::vector<float> reference = eia_luma(d.value(), settings, cloud);
  const int w = d.value().panel_px_x, h = d.value().panel_px_y;

  std::printf("%zu points of the default scene (frame 0) on %s, %s; ms are medians of %d\n\n", cloud.size(), display.c_str(),
              method.c_str(), repeat);
  std::printf("| position bits | points sent |");
  for (int s : speeds) std::printf(" bits/point, encode ms, decode ms (speed %d) |", s);
  std::printf(" SSIM |\n|---|---|");
  for (std::size_t i = 0; i < speeds.size(); ++i) std::printf("---|");
  std::printf("---|\n");

  const auto row = [&](const std::string& label, const PointCloud& sent, int quant_bits) {
    std::printf("| %s | %zu |", label.c_str(), sent.size());
    std::vector<char> message;
    for (int speed : speeds) {
      FrameEncoding e;
      e.quant_bits = quant_bits;
      e.speed = speed;
      std::vector<double> enc, dec;
      for (int r = 0; r < repeat; ++r) {
        enc.push_back(ms_of([&] { message = encode_frame(sent, 0, e).value(); }));
        dec.push_back(ms_of([&] { (void)decode_frame(message, message.size()).value(); }));
      }
      std::printf(" %.2f, %.1f, %.1f |", 8.0 * double(message.size() - kFrameHeaderBytes) / double(cloud.size()), median(enc),
                  median(dec));
    }
    PointCloud decoded = decode_frame(message, message.size()).value().cloud;
    apply_placement(decoded, Placement{});  // Draco's origin folded into the offsets, as --fit none does
    std::printf(" %.4f |\n", ssim(reference, eia_luma(d.value(), settings, decoded), w, h));
    std::fflush(stdout);
  };
  for (int b : bits) row(std::to_string(b), cloud, b);
  LodBuilder builder;
  for (double fraction : {0.5, 0.25}) {
    DisplayAware aware{d.value(), kLodTolerancePx, fraction};
    DisplayLevel level;
    const double ms = ms_of([&] { level = display_level(cloud, aware, builder); });
    char label[160];
    std::snprintf(label, sizeof label, "display-aware: cell %.2f mm, step %.2g cell = %d bits (level %.0f ms)", level.cell * 1000.0,
                  fraction, level.quant_bits, ms);
    row(label, level.points, level.quant_bits);
  }
  std::printf("\nbits/point: payload bits over the frame's %zu points (the display-aware rows send fewer)\n", cloud.size());
  return 0;
}

}  // namespace
}  // namespace px

int main(int argc, char** argv) { return px::run(argc, argv); }
