// parallax bench: whole frames timed after a warm-up, per stage, against the floor this
// machine sets for moving the bytes a frame must touch, measured in the same run.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <thread>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include "commands.h"
#include "core/stats.h"
#include "eval/bench.h"
#include "gl/gl_backend.h"
#include "io/png_io.h"

namespace px::cli {
namespace {

struct BenchArgs {
  InputArgs input;
  RenderOptions render;
  std::string display = "paper", save_eia;
  JsonOut json;
  int frames = 30, warmup = 3;
  double turn_deg = 0.2, copc_budget_mb = kDefaultCopcBudgetMb, nearer_m = 0;
  bool still = false, quiet = false, turn_given = false, turn_camera = false;
  std::vector<int> threads;  // empty: the machine's
};

int run_bench(const BenchArgs& args) {
  PX_ASSIGN_OR_FAIL(const Display d, load_display(args.display));
  const Method method = args.render.method;
  if (args.still && args.turn_given) return fail("--turn turns a still file; --still keeps it still: not both");
  if (args.still && args.turn_camera) return fail("--turn-camera turns the camera; --still keeps it still: not both");
  if (args.nearer_m != 0 && !args.turn_camera) return fail("--camera-nearer moves the camera: with --turn-camera (--turn 0 for none)");
  // The backend before the input is read (it needs only the method and the supersample).
  const BackendFactory backends = backend_factory(args.render.backend, d);
  PX_ASSIGN_OR_FAIL(std::unique_ptr<FrameBackend> first_backend, backends(frame_settings(args.render, false).render));
  PX_ASSIGN_OR_FAIL(std::unique_ptr<FrameSource> source, open_source(args.input));
  if (source->animated() && (args.still || args.turn_given || args.turn_camera))
    return fail(std::string(args.still ? "--still" : args.turn_camera ? "--turn-camera" : "--turn") + ": " + source->describe() +
                " has frames of its own (they are benched as they come); it is for a still file");
  // A file sequence has frames of its own; a still file is turned (unless --still); the
  // default scene animates.
  // --turn-camera: the points stay (a still cloud, its level of detail built once) and the
  // camera turns about them (a pose, as the window's orbit).
  const bool camera = args.turn_camera && !source->animated();
  const std::optional<double> turn =
      args.still || camera || source->animated() ? std::nullopt : std::optional<double>(args.turn_deg);
  FrameSettings fs = frame_settings(args.render, *source, turn);
  // --turn-camera on a COPC file: its nodes read again under each frame's pose on a loader
  // thread (source/copc_loader.h), as the window reads them; the frames render what is loaded.
  if (camera) {
    PX_ASSIGN_OR_FAIL(source, copc_live_source(std::move(source), args.input, d, fs, args.copc_budget_mb));
    // Each new set placed and given its radii and level of detail on the loader's thread, as
    // the window's are (LiveRenderer): the frame that takes it swaps it in.
    if (fs.render.lod.enabled) fs.placer.lod = fs.render.lod;
  }
  const RenderSettings& settings = fs.render;
  FramePlacer placer(*source, d, fs.placer);
  drop_chunks_outside(*source, args.input.connect, d, fs);
  const std::string motion = source->animated() ? "animated scene"
                             : camera           ? "the camera turned " + std::to_string(args.turn_deg) + " deg about the vertical axis" +
                                                (args.nearer_m != 0 ? " and " + std::to_string(args.nearer_m) + " m nearer" : "") + " per frame"
                             : !args.still      ? "turned " + std::to_string(args.turn_deg) + " deg about the vertical axis per frame"
                                                : "still";
  // The camera's pose at frame f: the points turned by f x turn_deg about the display's
  // vertical axis, as --turn turns them (FramePlacer), applied as the camera's motion.
  std::function<PointPose(int)> pose;
  if (camera)
    pose = [deg = args.turn_deg, nearer = args.nearer_m](int f) {
      const double a = deg * double(f) * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
      PointPose p;
      p.r = {c, 0, s, 0, 1, 0, -s, 0, c};
      p.t = {0, 0, nearer * double(f)};  // --camera-nearer: the scene towards the viewer
      return p;
    };
  if (!args.quiet)
    std::fprintf(stderr, "parallax bench: %d warm-up + %d timed frames, %s, %s (%s)\n", args.warmup, args.frames, method_name(method),
                 source->describe().c_str(), motion.c_str());
  const bool tty = !args.quiet && ::isatty(2);
  // One stream per thread count, each from frame 0 (TBB limited to that many threads; the
  // placement is the first run's).
  const std::vector<int> counts = args.threads.empty() ? std::vector<int>{tbb::this_task_arena::max_concurrency()} : args.threads;
  BenchResult b;
  std::vector<std::uint64_t> written;  // GL: the bytes written into GL buffers before the run and after each frame
  std::vector<std::uint64_t> reads;    // GL: the buffers read back (GlBuffer::read: the backend's and its GPU builder's, each a wait for the GPU), likewise
  std::vector<std::uint64_t> dispatches;  // GL: the compute dispatches issued, likewise
  nlohmann::json by_threads = nlohmann::json::array(), lod_report = lod_json(settings.lod, std::nullopt);
  for (const int n : counts) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(n));
    std::unique_ptr<FrameBackend> backend = std::move(first_backend);
    if (!backend) {
      PX_ASSIGN_OR_FAIL(backend, backends(settings));
    }
    const FrameBackend* gl = args.render.backend == Backend::Gl ? backend.get() : nullptr;
    FrameRenderer renderer(d, settings, false, std::move(backend));
    written.assign(1, gl ? gl_bytes_written() : 0);
    reads.assign(1, gl ? gl_buffer_reads() : 0);
    dispatches.assign(1, gl ? gl_dispatches() : 0);
    PX_ASSIGN_OR_FAIL(b, bench_frames(placer, renderer, args.warmup, args.frames, [&](int f, int total, double ms) {
      if (gl) {
        written.push_back(gl_bytes_written());
        reads.push_back(gl_buffer_reads());
        dispatches.push_back(gl_dispatches());
      }
      if (tty) std::fprintf(stderr, "\rframe %d / %d (%d threads): %.1f ms   %s", f, total, n, ms, f == total ? "\n" : "");
    }, pose));
    if (const Lod* lod = renderer.report().lod) lod_report = lod_json(settings.lod, shape_of(*lod));  // the builder used, its levels
    if (!args.save_eia.empty() && n == counts.back())  // the last frame of the last run
      if (const Status s = write_png(args.save_eia, renderer.eia()); !s.ok()) return fail(s.message());
    by_threads.push_back({{"threads", n}, {"frame_ms_median", median(b.frame_ms)}, {"frame_ms_p10", percentile(b.frame_ms, 0.1)},
                          {"frame_ms_p90", percentile(b.frame_ms, 0.9)}, {"fps", 1000.0 / std::max(1e-9, median(b.frame_ms))}});
    if (!args.quiet && counts.size() > 1)
      std::printf("%d thread(s): %.2f ms median per frame = %.1f fps\n", n, median(b.frame_ms), by_threads.back()["fps"].get<double>());
  }
  const double med = median(b.frame_ms);
  nlohmann::json j = run_json(*source, d, settings, args.render.backend);
  j["motion"] = motion;
  j["lod"] = lod_report;
  j["frames"] = args.frames;
  j["warmup"] = args.warmup;
  j["frame_ms_median"] = med;
  j["frame_ms_p10"] = percentile(b.frame_ms, 0.1);
  j["frame_ms_p90"] = percentile(b.frame_ms, 0.9);
  j["frame_ms_min"] = percentile(b.frame_ms, 0.0);
  j["frame_ms_max"] = percentile(b.frame_ms, 1.0);
  j["fps"] = med > 0 ? 1000.0 / med : 0.0;
  j["floor_ms"] = b.floor.ms;
  j["floor"] = {{"ms_one_thread", b.floor.ms}, {"ms_two_threads", b.floor.ms_two_threads}, {"eia_bytes", b.floor.eia_bytes},
                {"reference_bytes", b.floor.reference_bytes}, {"point_bytes", b.floor.point_bytes}};
  j["frame_over_floor"] = b.floor.ms > 0 ? med / b.floor.ms : 0.0;
  nlohmann::json st = nlohmann::json::object(), spread = nlohmann::json::object();
  for (const auto& [name, v] : b.stage_ms) {
    st[name] = median(v);
    spread[name] = {percentile(v, 0.1), percentile(v, 0.9)};
  }
  j["stages"] = st;
  j["stages_p10_p90"] = spread;
  // With a backend: its device's time a frame (the stages it runs, on its clock), and what that
  // alone would allow; and the host's own work a frame (its stages on the host's clock: the
  // source, the level of detail, the pose, the selection, the upload, the backend's tables),
  // each stage listed with the side it ran on.
  const bool on_device = args.render.backend != Backend::Cpu;
  const double device_med = on_device ? median(b.device_ms) : 0.0, host_med = on_device ? median(b.host_ms) : 0.0;
  j["device_ms_median"] = on_device ? nlohmann::json(device_med) : nlohmann::json();
  j["device_fps"] = device_med > 0 ? nlohmann::json(1000.0 / device_med) : nlohmann::json();
  j["host_ms_median"] = on_device ? nlohmann::json(host_med) : nlohmann::json();
  j["host_ms_p10_p90"] = on_device ? nlohmann::json({percentile(b.host_ms, 0.1), percentile(b.host_ms, 0.9)}) : nlohmann::json();
  // The CPU time of the host's own threads a frame (HostCpuClock: the frame's thread and TBB's
  // workers; a driver's threads and every wait left out), with any backend.
  j["host_cpu_ms_median"] = median(b.host_cpu_ms);
  j["host_cpu_ms_p10_p90"] = {percentile(b.host_cpu_ms, 0.1), percentile(b.host_cpu_ms, 0.9)};
  nlohmann::json host_st = nlohmann::json::object(), device_st = nlohmann::json::object();
  for (const auto& [name, v] : b.stage_ms) (on_device && device_stage(name) ? device_st : host_st)[name] = median(v);
  // GL: the bytes the host wrote into GL buffers a timed frame (points, tables, transforms), the last run's.
  // And the buffers read back a timed frame (the EIA, views, depths, the hole counts: only what was asked for; the GPU
  // builder's shape).
  std::vector<double> upload, read, dispatched;
  for (std::size_t f = std::size_t(args.warmup) + 1; f < written.size(); ++f) upload.push_back(double(written[f] - written[f - 1]));
  for (std::size_t f = std::size_t(args.warmup) + 1; f < reads.size(); ++f) read.push_back(double(reads[f] - reads[f - 1]));
  for (std::size_t f = std::size_t(args.warmup) + 1; f < dispatches.size(); ++f)
    dispatched.push_back(double(dispatches[f] - dispatches[f - 1]));
  j["upload_bytes_median"] = upload.empty() ? nlohmann::json() : nlohmann::json(median(upload));
  j["read_backs_median"] = read.empty() ? nlohmann::json() : nlohmann::json(median(read));
  j["dispatches_median"] = dispatched.empty() ? nlohmann::json() : nlohmann::json(median(dispatched));
  j["stages_host"] = host_st;
  j["stages_device"] = on_device ? device_st : nlohmann::json();
  j["points"] = b.points;
  j["points_splatted"] = b.points_splatted;
  if (b.prr) j["prr"] = {{"voxels", b.prr->voxels}, {"runs", b.prr->runs}};  // the last rendered frame's
  j["peak_rss_mb"] = b.peak_rss_mb;
  j["peak_rss_mb_with_floor"] = b.peak_rss_mb_with_floor;
  j["rss_mb"] = {{"first", b.rss.first}, {"last", b.rss.last}, {"max", b.rss.max}, {"every", b.rss.every}, {"samples", b.rss.samples}};
  j["threads"] = counts.back();  // the figures above are the last count's; every count's in by_threads
  j["by_threads"] = by_threads;
  if (nlohmann::json stream = stream_json(*source); !stream.is_null()) j["stream"] = stream;
  if (nlohmann::json a = accumulation_json(placer); !a.is_null()) j["accumulate"] = a;
  if (b.copc_first) {  // the nodes read over the run: the first frame's, the last's, the sets swapped in between
    auto stats = [](const CopcReadStats& c) {
      return nlohmann::json{{"nodes_read", c.nodes_read}, {"points_read", c.points_read}, {"depth_read", c.depth_read}};
    };
    j["copc_over_run"] = {{"first", stats(*b.copc_first)}, {"last", stats(*b.copc_last)}, {"sets_swapped_in", b.copc_swaps},
                          {"nodes_max", b.copc_nodes_max}, {"points_max", b.copc_points_max},
                          {"budget_mb", args.copc_budget_mb},
                          {"load_ms_median", b.copc_load_ms.empty() ? 0.0 : median(b.copc_load_ms)},
                          {"load_ms_max", b.copc_load_ms.empty() ? 0.0 : percentile(b.copc_load_ms, 1.0)},
                          {"swap_frames_timed", b.copc_swap_ms.size()},
                          {"swap_frame_ms_median", b.copc_swap_ms.empty() ? 0.0 : median(b.copc_swap_ms)}};
  }
  j["machine"] = {{"cpu", cpu_model()}, {"cores", std::thread::hardware_concurrency()}};
  if (const Status s = write_json(args.json, j); !s.ok()) return fail(s.message());
  if (!args.quiet && !args.json.to_stdout()) {
    std::printf("%s, %s: %.2f ms median per frame (p10 %.2f, p90 %.2f) = %.1f fps; floor %.2f ms (x%.1f); %zu points, %zu splatted, peak %.0f MB\n",
                method_name(method), source->describe().c_str(), med, j["frame_ms_p10"].get<double>(), j["frame_ms_p90"].get<double>(),
                j["fps"].get<double>(), b.floor.ms, j["frame_over_floor"].get<double>(), b.points, b.points_splatted, b.peak_rss_mb);
    if (b.copc_first)
      std::printf("COPC: %zu nodes, %zu points at the first frame; %zu nodes, %zu points at the last (of %zu nodes, %zu points); "
                  "%zu sets swapped in (the loader's time %.1f ms median), at most %zu nodes, %zu points; "
                  "the %zu timed frames that swapped one in: %.2f ms median\n",
                  b.copc_first->nodes_read, b.copc_first->points_read, b.copc_last->nodes_read, b.copc_last->points_read,
                  b.copc_last->nodes, b.copc_last->points, b.copc_swaps, b.copc_load_ms.empty() ? 0.0 : median(b.copc_load_ms),
                  b.copc_nodes_max, b.copc_points_max, b.copc_swap_ms.size(), b.copc_swap_ms.empty() ? 0.0 : median(b.copc_swap_ms));
    std::printf("resident memory: %.0f MB after the first timed frame, %.0f MB after the last (%d frames)\n", b.rss.first, b.rss.last,
                args.frames);
    if (on_device) {
      // (the frame's time in neither: what no stage timed, the median of each frame's)
      std::vector<double> rest;
      for (std::size_t f = 0; f < b.frame_ms.size(); ++f) rest.push_back(b.frame_ms[f] - b.device_ms[f] - b.host_ms[f]);
      std::printf("on the device (%s): %.2f ms median per frame = %.1f fps; on the host: %.2f ms median (p10 %.2f, p90 %.2f), "
                  "its threads' CPU %.2f ms; in no stage: %.2f ms\n", backend_name(args.render.backend), device_med,
                  device_med > 0 ? 1000.0 / device_med : 0.0, host_med, percentile(b.host_ms, 0.1), percentile(b.host_ms, 0.9),
                  median(b.host_cpu_ms), median(rest));
      if (!upload.empty())
        std::printf("written into GPU buffers: %.0f bytes median per frame; read back: %.0f times; %.0f dispatches\n",
                    median(upload), median(read), median(dispatched));
      for (const bool device : {false, true}) {
        std::printf("  %s:\n", device ? "on the device" : "on the host");
        for (const auto& [name, v] : b.stage_ms)
          if (device_stage(name) == device) std::printf("    %-16s %9.3f ms\n", name.c_str(), median(v));
      }
    } else {
      for (const auto& [name, v] : b.stage_ms) std::printf("  %-16s %9.2f ms\n", name.c_str(), median(v));
    }
  }
  return 0;
}

}  // namespace

Run add_bench(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* cmd = app.add_subcommand("bench", "Time whole frames (per stage) against the machine's floor; JSON with --json");
  add_input_options(cmd, args->input, "Point cloud or sequence (as for render); default: the animated default scene");
  add_connect_options(cmd, args->input.connect);
  add_drop_chunks_option(cmd, args->input.connect);
  add_display_option(cmd, args->display);
  add_render_options(cmd, args->render, kAllRenderOptions | kCopcLevelsOption);
  cmd->add_option("--frames", args->frames, "Timed frames")->check(CLI::Range(1, 100000))->capture_default_str();
  cmd->add_option("--warmup", args->warmup, "Untimed frames first")->check(CLI::Range(0, 1000))->capture_default_str();
  CLI::Option* turn = cmd->add_option("--turn", args->turn_deg, "A still file turns this many degrees a frame about the vertical axis")
      ->check(CLI::Range(-45.0, 45.0))->capture_default_str();
  cmd->add_flag("--turn-camera", args->turn_camera,
                "A still file's turn (--turn) moves the camera, not the points: the cloud and its level of detail stay as built "
                "once, each frame seen under a new pose");
  add_copc_budget_option(cmd, args->copc_budget_mb);
  cmd->add_option("--camera-nearer", args->nearer_m,
                  "With --turn-camera: the scene also comes this many metres nearer the viewer a frame (a zoom, as the window's "
                  "scroll; a COPC file loads finer nodes as it comes)")
      ->check(CLI::Range(-1.0, 1.0))->capture_default_str();
  cmd->add_flag("--still", args->still, "A still file stays still: frames after the first re-splat nothing (the shortcut timed)");
  cmd->add_option("--threads", args->threads,
                  "Thread counts, comma-separated: the bench runs once for each, in this order (default: the machine's)")
      ->delimiter(',')->check(CLI::Range(1, 1024));
  add_json_option(cmd, args->json, "the results");
  cmd->add_option("--save-eia", args->save_eia, "Write the last frame's EIA (of the last --threads run) as PNG to this file")
      ->type_name("FILE");
  cmd->add_flag("--quiet", args->quiet, "No progress or summary");
  return [args, turn] {
    args->turn_given = turn->count() > 0;
    return run_bench(*args);
  };
}

}  // namespace px::cli
