// parallax quilt: the views of a horizontal camera array tiled as a Looking Glass quilt.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "commands.h"
#include "io/png_io.h"
#include "viewer/quilt.h"

namespace px::cli {
namespace {

// Looking Glass Portrait: 48 views in 8 x 6 tiles of 420 x 560 (a 3360 x 3360 quilt), 40 degrees.
struct QuiltArgs {
  QuiltArgs() { render.method = Method::Mvr; }  // (every camera splatted, unless --method says otherwise)
  InputArgs input;
  RenderOptions render;
  int views = 48, columns = 8;
  std::string view_size = "420x560", out = "out";
  double cone = 40.0;
};

// The cameras' ZPP: Portrait's 0.12 m wide screen (it only scales the scene), seen from
// where the centre camera's vertical field of view is 14 degrees, Looking Glass's default.
constexpr double kZppWidthM = 0.12, kVerticalFovDeg = 14.0;

int run_quilt(const QuiltArgs& args) {
  const std::optional<std::pair<int, int>> size = parse_size(args.view_size);
  if (!size) return fail("--view-size " + args.view_size + ": expected WxH, e.g. 420x560");
  const auto [w, h] = *size;
  const StatusOr<QuiltLayout> layout = quilt_layout(args.views, args.columns, w, h);
  if (!layout.ok()) return fail("--" + layout.status().message());
  const QuiltLayout& q = layout.value();
  const double zpp_height_m = kZppWidthM * h / w;
  const double distance_m = zpp_height_m / 2 / std::tan(kVerticalFovDeg * M_PI / 360.0);
  const StatusOr<Display> display = quilt_display(q, args.cone, distance_m, kZppWidthM);
  if (!display.ok()) return fail("--views " + std::to_string(q.views) + " of --view-size " + args.view_size + ": " +
                                 display.status().message());
  const Display& d = display.value();
  PX_ASSIGN_OR_FAIL(std::unique_ptr<FrameSource> source, open_source(args.input));
  FrameSettings fs = frame_settings(args.render, *source);
  FramePlacer placer(*source, d, fs.placer);
  PX_ASSIGN_OR_FAIL(PlacedFrame* frame, placer.frame(0));
  const Image<Rgba8> quilt = render_quilt(q, d, *frame->cloud, fs.render, frame->lod);

  std::error_code ec;
  std::filesystem::create_directories(args.out, ec);
  if (ec || !std::filesystem::is_directory(args.out))
    return fail(args.out + ": cannot create the output directory" + (ec ? ": " + ec.message() : std::string()));
  const std::string name = args.input.input.empty() ? "scene" : std::filesystem::path(args.input.input).stem().string();
  const std::string path = args.out + "/" + quilt_file_name(name, q);
  if (const Status s = write_png(path, quilt); !s.ok()) return fail(s.message());
  std::printf("parallax quilt: %d views of %dx%d, %d x %d tiles, cone %g deg, cameras at %.3f m -> %s\n", q.views, w, h,
              q.columns, q.rows, args.cone, distance_m, path.c_str());
  return 0;
}

}  // namespace

Run add_quilt(CLI::App& app) {
  auto args = std::make_shared<QuiltArgs>();
  CLI::App* cmd = app.add_subcommand(
      "quilt", "Render a horizontal camera array as a Looking Glass quilt (defaults: Looking Glass Portrait)");
  add_input_options(cmd, args->input, "Point cloud (PLY, Draco .drc, PCD, LAS or LAZ, OpenVDB .vdb) or a sequence (its first frame); default: the default scene");
  cmd->add_option("--views", args->views, "Cameras, left to right (the quilt's tiles)")->check(CLI::Range(1, 1000))->capture_default_str();
  cmd->add_option("--columns", args->columns, "Tiles per quilt row; rows = ceil(views / columns)")
      ->check(CLI::Range(1, 1000))->capture_default_str();
  cmd->add_option("--view-size", args->view_size, "Pixels of one view, WxH")->capture_default_str();
  cmd->add_option("--cone", args->cone, "Viewing cone in degrees: the cameras' spread seen from the panel centre")
      ->check(CLI::Range(1.0, 120.0))->capture_default_str();
  cmd->add_option("--out", args->out, "Output directory (NAME_qsCxRaASPECT.png, NAME the input's stem or 'scene')")
      ->capture_default_str();
  // Any method, on the CPU (default mvr: every camera splatted); no --backend.
  add_render_options(cmd, args->render,
                     kMethodOption | kQualityOption | kGuardBandOption | kSupersampleOption | kRadiiOption | kLodOptions | kFitOption |
                         kCopcLevelsOption);
  return [args] { return run_quilt(*args); };
}

}  // namespace px::cli
