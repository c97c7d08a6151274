// parallax serve: frames (a file turned, a sequence looping, the animated default scene)
// Draco-compressed and published over ZeroMQ for `render --connect` and `bench --connect`,
// encrypted and authenticated with --curve-keys.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <string>

#include "commands.h"
#include "stream/publisher.h"
#include "stream/serve.h"

namespace px::cli {
namespace {

struct ServeArgs {
  InputArgs input;
  std::string display = "paper", bind = "tcp://127.0.0.1:5555", curve_keys;
  bool display_aware = false;  // --display given: send only what that display shows
  double fps = 30, turn_deg = 0.2, tolerance = DisplayAware{}.tolerance_px, cell_fraction = DisplayAware{}.cell_fraction;
  int frames = 0, quant_bits = FrameEncoding{}.quant_bits, speed = FrameEncoding{}.speed;
  bool quiet = false;
};

std::atomic<bool> stop_requested{false};
extern "C" void request_stop(int) { stop_requested = true; }

int run_serve(const ServeArgs& args) {
  PX_ASSIGN_OR_FAIL(const Display d, load_display(args.display));
  PX_ASSIGN_OR_FAIL(std::unique_ptr<FrameSource> source, open_source(args.input));
  // As bench moves its frames: a still file turns about the vertical axis, a sequence loops.
  FramePlacer placer(*source, d, FitMode::Auto, args.turn_deg);
  ServeOptions o;
  o.frames = std::size_t(args.frames);
  o.fps = args.fps;
  o.encoding.quant_bits = args.quant_bits;
  o.encoding.speed = args.speed;
  if (args.display_aware) o.display_aware = DisplayAware{d, args.tolerance, args.cell_fraction};
  PublisherOptions po;
  if (!args.curve_keys.empty()) {
    StatusOr<CurveServerKeys> keys = read_server_keys(args.curve_keys);
    if (!keys.ok()) return fail("--curve-keys: " + keys.status().message());
    po.curve = std::move(keys).value();
  }
  PX_ASSIGN_OR_FAIL(std::unique_ptr<Publisher> publisher, Publisher::bind(args.bind, po));
  std::signal(SIGINT, request_stop);
  std::signal(SIGTERM, request_stop);
  const std::string security = po.curve ? ", encrypted (CURVE), " + std::to_string(po.curve->clients.size()) + " client key(s) authorized"
                                        : ", unencrypted";
  if (!args.quiet)
    std::fprintf(stderr, "parallax serve: %s on %s at %g fps%s%s (Ctrl-C stops)\n", source->describe().c_str(),
                 publisher->endpoint().c_str(), args.fps,
                 args.display_aware ? (", what display " + args.display + " shows").c_str() : "", security.c_str());
  const bool tty = ::isatty(2);
  double next_report_s = 0;
  ServeProgress last;
  const Status s = serve(placer, *publisher, o, [&](const ServeProgress& p) {
    last = p;
    if (args.quiet || p.seconds < next_report_s) return;
    next_report_s = p.seconds + 1.0;
    std::fprintf(stderr, "%s%zu frames sent, %.1f fps, %zu of %zu points at %d bits, %.2f bytes/point, encode %.1f ms%s",
                 tty ? "\r" : "", p.sent, p.seconds > 0 ? double(p.sent - 1) / p.seconds : 0.0, p.points_sent, p.points,
                 p.quant_bits, p.bytes_per_point(), p.encode_ms, tty ? "   " : "\n");
  }, stop_requested);
  if (!s.ok()) return fail(s.message());
  const AuthStats auth = publisher->auth_stats();
  const std::string clients = po.curve ? ", " + std::to_string(auth.accepted) + " client(s) let in, " + std::to_string(auth.refused) +
                                             " refused" + (auth.refused ? " (the last: " + auth.last_refused + ")" : "")
                                       : "";
  if (!args.quiet)
    std::printf("%sparallax serve: %zu frames sent in %.1f s (%.1f fps), %.2f bytes/point%s\n", tty ? "\n" : "", last.sent,
                last.seconds, last.seconds > 0 ? double(last.sent - 1) / last.seconds : 0.0, last.bytes_per_point(), clients.c_str());
  return 0;
}

}  // namespace

Run add_serve(CLI::App& app) {
  auto args = std::make_shared<ServeArgs>();
  CLI::App* cmd = app.add_subcommand("serve", "Publish frames, Draco-compressed, over ZeroMQ for render/bench --connect");
  add_input_options(cmd, args->input,
                    "Point cloud (turned a little every frame), or a directory / glob of them (looping); default: the animated default scene");
  CLI::Option* display = cmd->add_option("--display", args->display,
                                         "Place frames for this display (preset 'paper' or a JSON file); given, send only the "
                                         "level of detail it can show, quantized to a fraction of its cell");
  cmd->add_option("--bind", args->bind, "Endpoint to publish on (tcp://127.0.0.1:PORT stays on this machine; tcp://*:PORT serves the network)")
      ->capture_default_str();
  cmd->add_option("--fps", args->fps, "Frames per second (0: as fast as they are encoded)")->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  cmd->add_option("--frames", args->frames, "Frames to send, then stop (default: until stopped)")->check(CLI::Range(1, 100000000));
  cmd->add_option("--quant-bits", args->quant_bits, "Position quantization bits over the frame's extent (without --display)")
      ->check(CLI::Range(1, 30))->capture_default_str();
  cmd->add_option("--speed", args->speed, "Draco encoder speed, 0 (smallest) .. 10 (fastest)")->check(CLI::Range(0, 10))
      ->capture_default_str();
  cmd->add_option("--turn", args->turn_deg, "A still file turns this many degrees a frame about the vertical axis")
      ->check(CLI::Range(-45.0, 45.0))->capture_default_str();
  cmd->add_option("--lod-tolerance", args->tolerance, "With --display: the projected cell edge the level is chosen for, view pixels")
      ->check(CLI::Range(0.001, 100.0))->capture_default_str();
  cmd->add_option("--cell-fraction", args->cell_fraction, "With --display: the quantization step, in cells of that level")
      ->check(CLI::Range(0.01, 1.0))->capture_default_str();
  add_curve_keys_option(cmd, args->curve_keys,
                        "Encrypt the stream (CURVE) and let in only the clients whose keys are in DIR/clients/*.pub; DIR is "
                        "`parallax keygen`'s folder (server.key, clients/). Default: unencrypted, unauthenticated");
  cmd->add_flag("--quiet", args->quiet, "No progress or summary");
  return [args, display] {
    args->display_aware = display->count() > 0;
    return run_serve(*args);
  };
}

}  // namespace px::cli
