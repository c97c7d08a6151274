// parallax bench: whole frames timed after a warm-up, per stage, against the floor this
// machine sets for moving the bytes a frame must touch, measured in the same run.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <thread>

#include <nlohmann/json.hpp>
#include <tbb/task_arena.h>

#include "commands.h"
#include "display/display.h"
#include "file_io.h"
#include "lod_options.h"
#include "render/frame_points.h"
#include "render/mdibr.h"
#include "render/mvr.h"
#include "scene/scene.h"
#include "scene_source.h"

namespace px::cli {
namespace {

struct BenchArgs {
  std::string input, display = "paper", method = "mdibr", json;
  int frames = 30, warmup = 3, ref_scale = 4;
  std::size_t scene_points = 0;  // the default scene's size; 0: its own
  double turn_deg = 0.2;
  bool still = false, quiet = false;
  LodArgs lod;
};

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double quantile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(std::lround(p * double(v.size() - 1))))];
}

std::string cpu_model() {
  std::ifstream f("/proc/cpuinfo");
  for (std::string line; std::getline(f, line);)
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // kilobytes on Linux
}

// The resident set now (MB, as peak_rss_mb): /proc/self/statm's second field, in pages.
double current_rss_mb() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0.0;
  unsigned long long size = 0, resident = 0;
  const int got = std::fscanf(f, "%llu %llu", &size, &resident);
  std::fclose(f);
  return got == 2 ? double(resident) * double(::sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0) : 0.0;
}

// The resident set after every timed frame: first, last, max, and one sample every
// `every` frames (at most about 100 samples however many frames), to show it does not grow.
struct RssTrack {
  int every = 1;
  double first = 0, last = 0, max = 0;
  std::vector<double> samples;
  explicit RssTrack(int frames) : every(std::max(1, (frames + 99) / 100)) {}
  void after_frame(int timed_index) {
    const double mb = current_rss_mb();
    if (timed_index == 0) first = mb;
    last = mb;
    max = std::max(max, mb);
    if (timed_index % every == 0) samples.push_back(mb);
  }
};

// The floor: the least time one frame can take on this machine, as plain memory copies of
// the bytes it must touch once each: the EIA written, the references read, the splatted
// points read. Median of several runs, single-threaded (a copy of this size is limited by
// memory bandwidth, which one core nearly saturates here; measured, not assumed: the JSON
// also has the two-thread figure).
struct Floor {
  double ms = 0, ms_two_threads = 0;
  std::size_t eia_bytes = 0, reference_bytes = 0, point_bytes = 0;
};

Floor measure_floor(std::size_t eia_bytes, std::size_t reference_bytes, std::size_t point_bytes) {
  Floor f;
  f.eia_bytes = eia_bytes;
  f.reference_bytes = reference_bytes;
  f.point_bytes = point_bytes;
  const std::size_t total = eia_bytes + reference_bytes + point_bytes;
  std::vector<char> src(total, 1), dst(total, 0);
  std::vector<double> one, two;
  for (int rep = 0; rep < 9; ++rep) {
    auto t0 = std::chrono::steady_clock::now();
    std::memcpy(dst.data(), src.data(), total);
    one.push_back(ms_since(t0));
    t0 = std::chrono::steady_clock::now();
    std::thread t([&] { std::memcpy(dst.data(), src.data(), total / 2); });
    std::memcpy(dst.data() + total / 2, src.data() + total / 2, total - total / 2);
    t.join();
    two.push_back(ms_since(t0));
  }
  f.ms = median(one);
  f.ms_two_threads = median(two);
  return f;
}

// A still cloud turned by `deg` about the display's vertical axis: the motion bench
// applies each frame so that every timed frame does the whole work. What the turn leaves
// alone (y, colour, radius) is copied on the first frame only.
void turn(const PointCloud& in, double deg, PointCloud& out) {
  const float c = float(std::cos(deg * M_PI / 180.0)), s = float(std::sin(deg * M_PI / 180.0));
  if (out.size() != in.size()) {
    out = in;
  }
  for (std::size_t i = 0; i < in.size(); ++i) {
    out.x[i] = c * in.x[i] + s * in.z[i];
    out.z[i] = -s * in.x[i] + c * in.z[i];
  }
}

int run_bench(const BenchArgs& args) {
  StatusOr<Display> display = load_display(args.display);
  if (!display.ok()) return fail(display.status().message());
  const Display& d = display.value();
  Method method;
  if (!parse_method(args.method, method))
    return fail(unknown_method("--method", args.method));
  StatusOr<SceneSource> source = SceneSource::open(args.input, args.scene_points);
  if (!source.ok()) return fail(source.status().message());
  const SceneSource& src = source.value();
  const bool moving = !args.still;
  // A file sequence has frames of its own; a still file is turned (unless --still); the
  // default scene animates.
  const bool animated = src.animated() || moving;
  const LodOptions lod = lod_options(args.lod, animated);
  const int S = args.ref_scale;
  const auto say = [&](const std::string& s) { if (!args.quiet) std::fprintf(stderr, "parallax bench: %s\n", s.c_str()); };

  Placement placement;
  PointCloud still_cloud;  // a still file, placed, loaded once
  if (!src.animated()) {
    StageTimer t;
    StatusOr<PointCloud> c = src.frame(0, t);
    if (!c.ok()) return fail(c.status().message());
    still_cloud = std::move(c).value();
    placement = compute_placement(still_cloud, d, FitMode::Auto);
    apply_placement(still_cloud, placement);
  }
  const int total_frames = args.warmup + args.frames;
  std::vector<double> frame_ms;
  std::map<std::string, std::vector<double>> stage_ms;
  std::size_t points = 0, splatted = 0;
  PreviousFrame prev, next;
  PointCloud moved;
  LodBuilder lod_builder;  // its memory is reused frame after frame
  WarpWorkspace workspace;  // likewise the warp's scratch and the frame itself
  WarpedFrame warped;
  std::size_t eia_bytes = 0;
  RssTrack rss(args.frames);
  say(std::to_string(args.warmup) + " warm-up + " + std::to_string(args.frames) + " timed frames, " + args.method + ", " +
      src.describe() + (src.animated() ? " (animated)" : moving ? " (turned " + std::to_string(args.turn_deg) + " deg a frame)" : " (still)"));
  for (int f = 0; f < total_frames; ++f) {
    StageTimer timer;
    const auto t0 = std::chrono::steady_clock::now();
    const PointCloud* cloud = &still_cloud;
    if (src.animated()) {
      StatusOr<PointCloud> c = src.frame(std::size_t(f) % std::max<std::size_t>(1, src.frame_count()), timer);
      if (!c.ok()) return fail(c.status().message());
      moved = std::move(c).value();
      if (f == 0) placement = compute_placement(moved, d, FitMode::Auto);
      timer.time("fit", [&] { apply_placement(moved, placement); });
      cloud = &moved;
    } else if (moving) {
      timer.time("motion", [&] { turn(still_cloud, args.turn_deg * f, moved); });
      cloud = &moved;
    }
    // A still scene on a still display re-splats nothing: its first frame is kept.
    const bool reuse = !animated && f > 0;
    if (!reuse) {
      std::unique_ptr<FramePoints> fp = std::make_unique<FramePoints>(*cloud, d, S, lod, timer, &lod_builder);
      points = cloud->size();
      if (method == Method::Mvr) {
        RenderSettings rs;
        rs.supersample = S;
        Frame fr = render_mvr(fp->points(), d, rs, timer);
        splatted = fr.points_splatted;
        eia_bytes = fr.eia.data.size() * sizeof(Rgba8);
      } else {
        WarpSettings ws;
        ws.ref_scale = S;
        render_warped_frame(fp->points(), d, method, ws, prev, &next, timer, false, workspace, warped);
        std::swap(prev, next);
        splatted = warped.stats.points_splatted;
        eia_bytes = warped.eia.data.size() * sizeof(Rgba8);
      }
    }
    const double ms = ms_since(t0);
    if (f >= args.warmup) {
      frame_ms.push_back(ms);
      for (const auto& [name, t] : timer.stages()) stage_ms[name].push_back(t);
      rss.after_frame(f - args.warmup);  // after the frame's time is taken
    }
    if (!args.quiet && ::isatty(2)) std::fprintf(stderr, "\rframe %d / %d: %.1f ms   %s", f + 1, total_frames, ms, f + 1 == total_frames ? "\n" : "");
  }
  // The bytes one frame must touch: the EIA, the references (colour + depth), the points.
  const std::size_t refs = method == Method::Mvr ? 0 : (method == Method::Dibr ? 1 : 4);
  const std::size_t ref_bytes = refs * std::size_t(d.lenses_x() * S) * std::size_t(d.lenses_y() * S) * 8;
  const std::size_t point_bytes = (method == Method::Mvr ? splatted / std::max<std::size_t>(1, d.view_count()) : splatted / std::max<std::size_t>(1, refs)) * 32;
  // The frames' own peak, before the floor's two buffers (2 x the bytes above) raise it.
  const double peak_frames = peak_rss_mb();
  const Floor fl = measure_floor(eia_bytes, ref_bytes, point_bytes);

  const double med = median(frame_ms);
  nlohmann::json j;
  j["input"] = src.describe();
  j["display"] = nlohmann::json::parse(display_to_json(d));
  j["method"] = args.method;
  j["ref_scale"] = S;
  j["motion"] = src.animated() ? "animated scene" : moving ? "turned " + std::to_string(args.turn_deg) + " deg about the vertical axis per frame" : "still";
  j["lod"] = lod.enabled ? nlohmann::json{{"tolerance_px", lod.view.tolerance_px}, {"budget", lod.view.budget}, {"method", lod_method_name(lod.method)}}
                         : nlohmann::json(nullptr);
  j["frames"] = args.frames;
  j["warmup"] = args.warmup;
  j["frame_ms_median"] = med;
  j["frame_ms_p10"] = quantile(frame_ms, 0.1);
  j["frame_ms_p90"] = quantile(frame_ms, 0.9);
  j["frame_ms_min"] = frame_ms.empty() ? 0.0 : *std::min_element(frame_ms.begin(), frame_ms.end());
  j["frame_ms_max"] = frame_ms.empty() ? 0.0 : *std::max_element(frame_ms.begin(), frame_ms.end());
  j["fps"] = med > 0 ? 1000.0 / med : 0.0;
  j["floor_ms"] = fl.ms;
  j["floor"] = {{"ms_one_thread", fl.ms}, {"ms_two_threads", fl.ms_two_threads}, {"eia_bytes", fl.eia_bytes},
                {"reference_bytes", fl.reference_bytes}, {"point_bytes", fl.point_bytes}};
  j["frame_over_floor"] = fl.ms > 0 ? med / fl.ms : 0.0;
  nlohmann::json st = nlohmann::json::object(), spread = nlohmann::json::object();
  for (const auto& [name, v] : stage_ms) {
    st[name] = median(v);
    spread[name] = {quantile(v, 0.1), quantile(v, 0.9)};
  }
  j["stages"] = st;
  j["stages_p10_p90"] = spread;
  j["points"] = points;
  j["points_splatted"] = splatted;
  j["peak_rss_mb"] = peak_frames;
  j["peak_rss_mb_with_floor"] = peak_rss_mb();
  j["rss_mb"] = {{"first", rss.first}, {"last", rss.last}, {"max", rss.max}, {"every", rss.every}, {"samples", rss.samples}};
  j["threads"] = tbb::this_task_arena::max_concurrency();
  j["machine"] = {{"cpu", cpu_model()}, {"cores", std::thread::hardware_concurrency()}};
  if (!args.json.empty()) {
    const std::string text = j.dump(2) + "\n";
    Status s = write_file_atomic(args.json, [&](std::FILE* out) {
      std::fwrite(text.data(), 1, text.size(), out);
      return ok_status();
    });
    if (!s.ok()) return fail(s.message());
  }
  if (!args.quiet) {
    std::printf("%s, %s: %.2f ms median per frame (p10 %.2f, p90 %.2f) = %.1f fps; floor %.2f ms (x%.1f); %zu points, %zu splatted, peak %.0f MB\n",
                args.method.c_str(), src.describe().c_str(), med, j["frame_ms_p10"].get<double>(), j["frame_ms_p90"].get<double>(),
                j["fps"].get<double>(), fl.ms, j["frame_over_floor"].get<double>(), points, splatted, j["peak_rss_mb"].get<double>());
    std::printf("resident memory: %.0f MB after the first timed frame, %.0f MB after the last (%d frames)\n", rss.first, rss.last,
                args.frames);
    for (const auto& [name, v] : stage_ms) std::printf("  %-16s %9.2f ms\n", name.c_str(), median(v));
  }
  return 0;
}

}  // namespace

Run add_bench(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* cmd = app.add_subcommand("bench", "Time whole frames (per stage) against the machine's floor; JSON with --json");
  cmd->add_option("--input", args->input, "Point cloud or sequence (as for render); default: the animated default scene");
  add_scene_points_option(cmd, args->scene_points);
  cmd->add_option("--display", args->display, "Display: preset 'paper' or a JSON file")->capture_default_str();
  cmd->add_option("--method", args->method, "mvr, mdibr, mdibr-noholes, dibr, mdibr-paper")->capture_default_str();
  cmd->add_option("--frames", args->frames, "Timed frames")->check(CLI::Range(1, 100000))->capture_default_str();
  cmd->add_option("--warmup", args->warmup, "Untimed frames first")->check(CLI::Range(0, 1000))->capture_default_str();
  cmd->add_option("--ref-scale,--supersample", args->ref_scale, "S: references (or MVR's subsamples) at S x the view size")
      ->check(CLI::Range(1, 16))->capture_default_str();
  cmd->add_option("--turn", args->turn_deg, "A still file turns this many degrees a frame about the vertical axis")
      ->check(CLI::Range(-45.0, 45.0))->capture_default_str();
  cmd->add_flag("--still", args->still, "A still file stays still: frames after the first re-splat nothing (the shortcut timed)");
  cmd->add_option("--json", args->json, "Write the results as JSON to this file");
  cmd->add_flag("--quiet", args->quiet, "No progress or summary");
  add_lod_options(cmd, args->lod);
  return [args] { return run_bench(*args); };
}

}  // namespace px::cli
