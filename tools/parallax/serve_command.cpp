// parallax serve: frames (a file turned, a sequence looping, the animated default scene)
// compressed (in chunks of zstd or Draco payloads) and published over ZeroMQ for `render --connect` and `bench --connect`,
// encrypted and authenticated with --curve-keys; or recorded to files (--record DIR) and
// served later as they are (--pre-encoded).
#include <unistd.h>

#include <atomic>
#include <charconv>
#include <csignal>
#include <cstdio>
#include <optional>
#include <string>

#include "commands.h"
#include "core/stats.h"
#include "stream/publisher.h"
#include "stream/serve.h"

namespace px::cli {
namespace {

struct ServeArgs {
  InputArgs input;
  RenderOptions render;  // --fit (render's; the frames are placed for the display before they are sent)
  std::string display = "paper", bind = "tcp://127.0.0.1:5555", curve_keys;
  bool display_aware = false;  // --display given: send only what that display shows
  std::string display_only;    // --lod-tolerance or --cell-fraction, given without --display
  double fps = 30, turn_deg = 0.2, tolerance = DisplayAware{}.tolerance_px, cell_fraction = DisplayAware{}.cell_fraction;
  int frames = 0, quant_bits = FrameEncoding{}.quant_bits, speed = FrameEncoding{}.speed;
  std::string codec = codec_name(FrameEncoding{}.codec);  // --codec draco|zstd
  int zstd_level = FrameEncoding{}.zstd_level;
  std::string chunk_points = "auto";  // or a count; 0: version 1, one Draco message a frame
  bool codec_given = false, chunks_given = false, quiet = false;
  std::string record;        // --record DIR: write the frames there instead of publishing them
  bool pre_encoded = false;  // --pre-encoded: --input's .drc files sent as they are
};

std::atomic<bool> stop_requested{false};
extern "C" void request_stop(int) { stop_requested = true; }

int run_serve(const ServeArgs& args) {
  if (!args.display_only.empty())
    return fail(args.display_only + ": the display-aware level of detail, only with --display (the display it is chosen for)");
  PX_ASSIGN_OR_FAIL(const Display d, load_display(args.display));
  std::unique_ptr<FrameSource> source;
  std::optional<EncodedFrames> encoded;
  if (args.pre_encoded) {
    if (args.input.input.empty()) return fail("--pre-encoded needs --input: the frames --record wrote (.pxf or .drc files)");
    StatusOr<EncodedFrames> opened = EncodedFrames::open(args.input.input);
    if (!opened.ok()) return fail("--pre-encoded: " + opened.status().message());
    encoded = std::move(opened).value();
  } else {
    PX_ASSIGN_OR_FAIL(source, open_source(args.input));
  }
  if (!args.record.empty() && args.frames == 0) return fail("--record needs --frames: how many frames to record");
  // As bench moves its frames: a still file turns about the vertical axis, a sequence loops.
  std::optional<FramePlacer> placer;
  if (source) placer.emplace(*source, d, args.render.fit, args.turn_deg);
  const std::string what = source ? source->describe() : std::to_string(encoded->size()) + " pre-encoded frames of " +
                                                             args.input.input;
  ServeOptions o;
  o.frames = std::size_t(args.frames);
  o.fps = args.fps;
  o.encoding.quant_bits = args.quant_bits;
  o.encoding.speed = args.speed;
  o.encoding.codec = args.codec == "draco" ? PayloadCodec::Draco : PayloadCodec::Zstd;
  o.encoding.zstd_level = args.zstd_level;
  // (--chunk-points's validator took only "auto" or a count in range)
  o.encoding.chunk_points = args.chunk_points == "auto" ? auto_chunk_points(d) : std::size_t(std::stoull(args.chunk_points));
  // Version 1 frames (--chunk-points 0) are Draco. A recording keeps whichever version is sent.
  const bool v1 = args.chunks_given && o.encoding.chunk_points == 0;
  if (v1 && args.codec_given && args.codec != "draco")
    return fail("--chunk-points 0 sends version 1 frames, which are Draco: not with --codec zstd");
  if (v1) {
    o.encoding.codec = PayloadCodec::Draco;
    o.encoding.chunk_points = 0;
  }
  if (args.display_aware && args.tolerance > 0) o.display_aware = DisplayAware{d, args.tolerance, args.cell_fraction};
  PublisherOptions po;
  if (!args.curve_keys.empty()) {
    StatusOr<CurveServerKeys> keys = read_server_keys(args.curve_keys);
    if (!keys.ok()) return fail("--curve-keys: " + keys.status().message());
    po.curve = std::move(keys).value();
  }
  std::unique_ptr<Publisher> publisher;
  std::unique_ptr<Recording> recording;
  MessageSink sink;
  if (args.record.empty()) {
    StatusOr<std::unique_ptr<Publisher>> bound = Publisher::bind(args.bind, po);
    if (!bound.ok()) return fail("--bind " + bound.status().message());  // (the library's words name the endpoint)
    publisher = std::move(bound).value();
    sink = [&](std::span<const char> m) { return publisher->send(m); };
  } else {
    StatusOr<std::unique_ptr<Recording>> started = Recording::start(args.record);
    if (!started.ok()) return fail("--record " + started.status().message());
    recording = std::move(started).value();
    sink = [&](std::span<const char> m) { return recording->write(m); };
    o.fps = 0;  // a recording is made as fast as frames are
  }
  std::signal(SIGINT, request_stop);
  std::signal(SIGTERM, request_stop);
  char rate[32];
  std::snprintf(rate, sizeof rate, " at %g fps", args.fps);
  const std::string security = !publisher ? ""
                               : po.curve ? ", encrypted (CURVE), " + std::to_string(po.curve->clients.size()) + " client key(s) authorized"
                                          : ", unencrypted";
  const std::string where = publisher ? "on " + publisher->endpoint() + rate : "recorded to " + args.record;
  if (!args.quiet)
    std::fprintf(stderr, "parallax serve: %s %s%s%s (Ctrl-C stops)\n", what.c_str(), where.c_str(),
                 o.display_aware ? (", what display " + args.display + " shows").c_str() : "", security.c_str());
  const bool tty = ::isatty(2);
  double next_report_s = 0;
  ServeProgress last;
  ServeTally tally;  // every frame's figures, for the summary's medians
  const auto report = [&](const ServeProgress& p) {
    last = p;
    tally.add(p);
    if (args.quiet || p.seconds < next_report_s) return;
    next_report_s = p.seconds + 1.0;
    std::fprintf(stderr, "%s%zu frames sent, %.1f fps, %zu of %zu points at %d bits in %zu message(s), %.2f bytes/point, encode %.1f ms%s",
                 tty ? "\r" : "", p.sent, p.seconds > 0 ? double(p.sent - 1) / p.seconds : 0.0, p.points_sent, p.points,
                 p.quant_bits, p.chunks, p.bytes_per_point(), p.encode_ms, tty ? "   " : "\n");
  };
  Status s = placer ? serve(*placer, sink, o, report, stop_requested) : serve(*encoded, sink, o, report, stop_requested);
  if (s.ok() && recording)
    if (const Status done = recording->finish(); !done.ok()) s = Status::error("--record " + done.message());
  if (!s.ok()) return fail(s.message());
  const AuthStats auth = publisher ? publisher->auth_stats() : AuthStats{};
  const std::string clients = !publisher || !po.curve ? "" : ", " + std::to_string(auth.accepted) + " client(s) let in, " +
      std::to_string(auth.refused) + " refused" + (auth.refused ? " (the last: " + auth.last_refused + ")" : "");
  if (!args.quiet)
    std::printf("%sparallax serve: %zu frames %s in %.1f s (%.1f fps), %.2f bytes/point%s; medians a frame: %.0f points made, "
                "%.0f sent, make %.1f ms, level of detail %.1f ms, split %.1f ms, encode %.1f ms\n",
                tty ? "\n" : "", last.sent, recording ? ("recorded to " + args.record).c_str() : "sent", last.seconds,
                last.seconds > 0 ? double(last.sent - 1) / last.seconds : 0.0, last.bytes_per_point(), clients.c_str(),
                median(tally.points), median(tally.points_sent), median(tally.make_ms), median(tally.reduce_ms), median(tally.split_ms),
                median(tally.encode_ms));
  return 0;
}

}  // namespace

Run add_serve(CLI::App& app) {
  auto args = std::make_shared<ServeArgs>();
  CLI::App* cmd = app.add_subcommand("serve", "Publish frames, compressed (zstd or Draco, in chunks), over ZeroMQ for render/bench --connect");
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
  cmd->add_option("--codec", args->codec,
                  "Each chunk's payload: zstd (quantised, delta-coded positions, colour and radius, compressed by zstd) or "
                  "draco")
      ->check(CLI::IsMember({"draco", "zstd"}))->capture_default_str();
  cmd->add_option("--zstd-level", args->zstd_level, "zstd's compression level, -7 (fastest) .. 19 (smallest)")
      ->check(CLI::Range(-7, 19))->capture_default_str();
  cmd->add_option("--chunk-points", args->chunk_points,
                  "Split each frame into spatial chunks of about this many points, each its own message, encoded and "
                  "decoded in parallel (format version 3, each chunk with its own bounds); auto: 4096 when --display is a "
                  "tile of a wall (has a \"tile\"), so that each panel drops the chunks outside its tile, else 65536; 0: one "
                  "version 1 Draco message a frame, as older panels read")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            if (v == "auto") return {};
            std::size_t n = 0;
            const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), n);
            if (ec == std::errc() && end == v.data() + v.size() && n <= kMaxFramePoints) return {};
            return "'auto' or a count of points, 0 to " + std::to_string(kMaxFramePoints) + ", not '" + v + "'";
          },
          "auto|0.." + std::to_string(kMaxFramePoints)))
      ->capture_default_str();
  cmd->add_option("--turn", args->turn_deg, "A still file turns this many degrees a frame about the vertical axis")
      ->check(CLI::Range(-45.0, 45.0))->capture_default_str();
  add_lod_tolerance_option(cmd, args->tolerance);
  add_render_options(cmd, args->render, kFitOption);  // render's, one range: with --display, the level sent (0: every point)
  cmd->add_option("--cell-fraction", args->cell_fraction, "With --display: the quantization step, in cells of that level")
      ->check(CLI::Range(0.01, 1.0))->capture_default_str();
  add_curve_keys_option(cmd, args->curve_keys,
                        "Encrypt the stream (CURVE) and let in only the clients whose keys are in DIR/clients/*.pub; DIR is "
                        "`parallax keygen`'s folder (server.key, clients/). Default: unencrypted, unauthenticated");
  cmd->add_flag("--quiet", args->quiet, "No progress or summary");
  CLI::Option* record = cmd->add_option("--record", args->record,
                                        "Write the frames to DIR (a new or empty directory) instead of publishing them, as sent: "
                                        "frame_NNNNNN.pxf, each frame's chunk messages (--chunk-points 0: frame_NNNNNN.drc, its "
                                        "Draco payload); needs --frames");
  CLI::Option* pre = cmd->add_flag("--pre-encoded", args->pre_encoded,
                                   "--input is the frames --record wrote (.pxf or .drc): send their bytes as they are, nothing "
                                   "decoded or encoded (frames are as recorded: no --display, --quant-bits, --turn, ...)");
  pre->excludes(record)->excludes(display);
  for (const char* o : {"--scene-points", "--quant-bits", "--speed", "--codec", "--zstd-level", "--chunk-points", "--turn",
                        "--lod-tolerance", "--cell-fraction", "--color", "--up", "--fit"})
    if (CLI::Option* other = cmd->get_option_no_throw(o)) pre->excludes(other);
  return [args, display, cmd] {
    args->display_aware = display->count() > 0;
    args->codec_given = cmd->get_option("--codec")->count() > 0;
    args->chunks_given = cmd->get_option("--chunk-points")->count() > 0;
    for (const char* name : {"--lod-tolerance", "--cell-fraction"})
      if (!args->display_aware && cmd->get_option(name)->count() > 0 && args->display_only.empty()) args->display_only = name;
    return run_serve(*args);
  };
}

}  // namespace px::cli
