// parallax preview: the picture an eye at (X, Y, Z) sees through the lens array of an EIA.
#include <cstdio>
#include <string>

#include "commands.h"
#include "io/png_io.h"
#include "viewer/preview.h"

namespace px::cli {
namespace {

struct PreviewArgs {
  std::string eia, display = "paper", eye, out = "preview.png";
  int scale = 8;
};

int run_preview(const PreviewArgs& args) {
  PX_ASSIGN_OR_FAIL(const Display d, load_display(args.display));
  PX_ASSIGN_OR_FAIL(const Eye eye, eye_option(args.eye));
  PX_ASSIGN_OR_FAIL(const Image<Rgba8> eia, read_png(args.eia));
  const StatusOr<Image<Rgba8>> seen = preview(d, eia, eye);
  if (!seen.ok()) return fail(args.eia + ": " + seen.status().message() + " (--display " + args.display + ")");
  if (const Status s = write_png(args.out, scale_up(seen.value(), args.scale)); !s.ok()) return fail(s.message());
  std::printf("parallax preview: eye at (%g, %g, %g) m, %dx%d lenses x %d -> %s\n", eye.x, eye.y, eye.z, d.lenses_x(),
              d.lenses_y(), args.scale, args.out.c_str());
  return 0;
}

}  // namespace

Run add_preview(CLI::App& app) {
  auto args = std::make_shared<PreviewArgs>();
  CLI::App* cmd = app.add_subcommand(
      "preview", "What an eye at (X, Y, Z) sees through the lens array of an EIA: one pixel per lens (docs/viewer.md)");
  cmd->add_option("--eia", args->eia, "The EIA (PNG, the display's panel size), ours or another renderer's")->required();
  add_display_option(cmd, args->display);
  cmd->add_option("--eye", args->eye,
                  "The eye X,Y,Z in metres, display frame: panel at Z = 0, X right, Y up, the viewer at Z > 0 "
                  "(at a viewpoint on Z = D it sees that view exactly)")
      ->required();
  cmd->add_option("--out", args->out, "Output PNG")->capture_default_str();
  cmd->add_option("--scale", args->scale, "Each lens drawn as K x K pixels")->check(CLI::Range(1, 64))->capture_default_str();
  return [args] { return run_preview(*args); };
}

}  // namespace px::cli
