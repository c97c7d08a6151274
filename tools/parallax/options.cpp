#include "options.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "core/stats.h"
#include "gl/context.h"
#include "gl/gl_backend.h"
#include "io/file_io.h"
#include "scene/scene.h"
#include "stream/curve_keys.h"
#include "stream/stream_source.h"

namespace px::cli {

int fail(const std::string& message) {
  std::fprintf(stderr, "parallax: %s\n", message.c_str());
  return 1;
}

void add_input_options(CLI::App* cmd, InputArgs& args, const std::string& input_help) {
  cmd->add_option("--input", args.input, input_help);
  cmd->add_option("--scene-points", args.scene_points,
                  "The default scene with N points (every part sampled more or less densely; default " +
                      std::to_string(kDefaultScenePoints) + "); not with --input")
      ->check(CLI::Range(kMinScenePoints, kMaxScenePoints));
  add_color_options(cmd, args.color);
}

void add_color_options(CLI::App* cmd, ColorArgs& args) {
  add_enum_option<ColorMode>(cmd, "--color", args.color,
                             {{"auto", ColorMode::Auto}, {"rgb", ColorMode::Rgb}, {"elevation", ColorMode::Elevation},
                              {"intensity", ColorMode::Intensity}, {"normal", ColorMode::Normal}},
                             "Colour: rgb (the file's), intensity (grey, 1st-99th percentile), elevation (height ramp along the up "
                             "axis, shaded), normal (the estimated normal as RGB); auto: rgb where the file has colour, else "
                             "intensity, else elevation (a channel constant over the cloud counts as none)");
  add_enum_option<UpAxis>(cmd, "--up", args.up, {{"auto", UpAxis::Auto}, {"x", UpAxis::X}, {"y", UpAxis::Y}, {"z", UpAxis::Z}},
                          "The cloud's up axis, turned to the display's vertical (right-handed) for the fit and the elevation "
                          "colours; auto: the format's (z for LAS, y for PLY and the others)");
}

ColorPolicy color_policy(const ColorArgs& args) {
  ColorPolicy p;
  p.mode = args.color;
  if (args.up != UpAxis::Auto) p.up = Axis(int(args.up) - 1);
  return p;
}

nlohmann::json color_json(const FrameSource& source) {
  return {{"mode", color_mode_name(source.color_use().mode)},
          {"requested", color_mode_name(source.color_policy().mode)},
          {"up", axis_name(source.color_use().up)}};
}

void add_connect_options(CLI::App* cmd, ConnectArgs& args) {
  cmd->add_option("--connect", args.endpoint,
                  "Render the frames a `parallax serve` publishes at this endpoint (tcp://HOST:PORT), newest first; not with --input");
  cmd->add_option("--connect-timeout", args.timeout_s, "Seconds to wait for the first frame from --connect before giving up")
      ->check(CLI::Range(0.001, 86400.0))->capture_default_str();
  cmd->add_option("--max-frame-mb", args.max_frame_mb,
                  "Largest frame accepted from --connect, MiB (larger messages are refused before they are buffered)")
      ->check(CLI::Range(0.001, 4095.0))->capture_default_str();
  cmd->add_option("--accumulate", args.accumulate_s,
                  "Keep what the frames of the last SECONDS saw in a sparse voxel grid (OpenVDB; cells of the display's "
                  "finest useful size) and render the scene built so far: a LiDAR stream's sweeps (also a sequence, --input DIR)")
      ->check(CLI::Range(0.0, 1e6));
  add_curve_keys_option(cmd, args.curve_keys,
                        "With --connect: a CURVE client of a `serve --curve-keys` (encrypted, authenticated): this panel's key "
                        "folder from `parallax keygen --name NAME` (DIR/NAME: client.key, server.pub)");
}

void add_curve_keys_option(CLI::App* cmd, std::string& dir, const std::string& help) {
  cmd->add_option("--curve-keys", dir, help)->type_name("DIR");
}

namespace {

StatusOr<std::unique_ptr<FrameSource>> open_any_source(const InputArgs& args, const ColorPolicy& policy) {
  if (args.connect.endpoint.empty() && !args.connect.curve_keys.empty())
    return Status::error("--curve-keys " + args.connect.curve_keys + ": only with --connect (the stream's keys)");
  if (args.scene_points != 0 && !args.input.empty())
    return Status::error("--scene-points is for the default scene only, not with --input " + args.input);
  if (args.connect.endpoint.empty()) return open_frame_source(args.input, args.scene_points, policy);
  if (!args.input.empty() || args.scene_points != 0)
    return Status::error("--connect takes its frames from the stream: not with --input or --scene-points");
  StreamSourceOptions o;
  o.endpoint = args.connect.endpoint;
  o.connect_timeout_s = args.connect.timeout_s;
  o.subscriber.max_frame_bytes = std::size_t(args.connect.max_frame_mb * 1048576.0);
  if (!args.connect.curve_keys.empty()) {
    StatusOr<CurveClientKeys> keys = read_client_keys(args.connect.curve_keys);
    if (!keys.ok()) return Status::error("--curve-keys: " + keys.status().message());
    o.subscriber.curve = std::move(keys).value();
  }
  StatusOr<std::unique_ptr<StreamSource>> opened = open_stream_source(o, policy);
  if (!opened.ok()) return Status::error("--connect " + args.connect.endpoint + ": " + opened.status().message());
  std::unique_ptr<StreamSource> stream = std::move(opened).value();
  return std::unique_ptr<FrameSource>(std::move(stream));
}

}  // namespace

StatusOr<std::unique_ptr<FrameSource>> open_source(const InputArgs& args) {
  const ColorPolicy policy = color_policy(args.color);
  PX_ASSIGN_OR_RETURN(std::unique_ptr<FrameSource> source, open_any_source(args, policy));
  if (args.connect.accumulate_s) {
    if (!source->animated())
      return Status::error("--accumulate: " + source->describe() + " is one still file; it takes a stream (--connect) or a sequence");
    AccumulateOptions a;
    a.seconds = *args.connect.accumulate_s;
    source->set_accumulation(a);
  }
  return source;
}

nlohmann::json accumulation_json(const FramePlacer& placer) {
  const std::optional<AccumulatorStats> a = placer.accumulation_stats();
  if (!a) return nullptr;
  return {{"seconds", placer.source().accumulation()->seconds},
          {"cell", a->cell},
          {"voxels", a->voxels},
          {"frames", a->frames},
          {"expired", a->expired},
          {"evicted", a->evicted},
          {"memory_mb", double(a->memory_bytes) / 1048576.0}};
}

nlohmann::json stream_json(const FrameSource& source) {
  const auto* stream = dynamic_cast<const StreamSource*>(&source);
  if (!stream) return nullptr;
  const StreamStats s = stream->stats();
  const double span_s = double(s.last_us - s.first_us) / 1e6;
  return {{"endpoint", stream->describe()},
          {"received", s.received},
          {"corrupt", s.corrupt},
          {"dropped", s.dropped},
          {"latency_ms", {{"median", median(s.latency_ms)}, {"p99", percentile(s.latency_ms, 0.99)}}},
          {"bytes_per_point", s.points ? double(s.payload_bytes) / double(s.points) : 0.0},
          {"messages", s.messages},
          {"decoded", s.decoded},
          {"superseded", s.superseded},
          {"taken", s.taken},
          {"stalls", stream->stalls()},
          {"restarts", s.restarts},
          {"connects", s.connects},
          {"disconnects", s.disconnects},
          {"encrypted", stream->encrypted()},
          {"handshakes", s.handshakes},
          {"handshake_failures", s.handshake_failures},
          {"decode_ms", {{"median", median(s.decode_ms)}, {"p99", percentile(s.decode_ms, 0.99)}}},
          {"decoded_fps", s.decoded > 1 && span_s > 0 ? double(s.decoded - 1) / span_s : 0.0},
          {"last_error", s.last_error}};
}

void add_display_option(CLI::App* cmd, std::string& display) {
  cmd->add_option("--display", display, "Display: preset 'paper' or a JSON file")->capture_default_str();
}

const char* backend_name(Backend b) { return b == Backend::Gl ? "gl" : "cpu"; }

WarpQuality quality_of(QualityChoice q, Backend b) {
  if (q == QualityChoice::Auto) return b == Backend::Gl ? WarpQuality::High : WarpQuality::Fast;
  return q == QualityChoice::Fast ? WarpQuality::Fast : WarpQuality::High;
}

void add_lod_tolerance_option(CLI::App* cmd, double& tolerance) {
  cmd->add_option("--lod-tolerance", tolerance,
                  "Level of detail: splat the coarsest level whose cells project to at most this many view pixels "
                  "(0: off, every point in every view)")
      ->check(CLI::Range(0.0, 64.0))->capture_default_str();
}

void add_render_options(CLI::App* cmd, RenderOptions& o, unsigned groups) {
  if (groups & kMethodOption) {
    std::vector<std::pair<std::string, Method>> names;
    for (const Method m : kMethods) names.emplace_back(method_name(m), m);
    add_enum_option(cmd, "--method", o.method, names,
                    "mvr (every view splatted), mdibr (4 references + warping + hole filling), mdibr-noholes, dibr (1 "
                    "reference), mdibr-paper (floor shifts, no joining)");
  }
  if (groups & kBackendOption)
    add_enum_option<Backend>(cmd, "--backend", o.backend, {{"cpu", Backend::Cpu}, {"gl", Backend::Gl}},
                             "cpu, or gl: OpenGL 4.5 compute shaders through headless EGL (docs/gpu.md; every method, either "
                             "--quality)");
  if (groups & kSupersampleOption)
    cmd->add_option("--supersample,--ref-scale", o.supersample,
                    "Anti-aliasing: S x S subsamples per view pixel (for warping methods: references at S x the view size, "
                    "and the warp too at --quality high)")
        ->check(CLI::Range(1, 16))->capture_default_str();
  if (groups & kQualityOption)
    add_enum_option<QualityChoice>(
        cmd, "--quality", o.quality, {{"auto", QualityChoice::Auto}, {"high", QualityChoice::High}, {"fast", QualityChoice::Fast}},
        "Warping methods: fast (references at S x the view size, warped at the view size with exact area weights: S x "
        "fewer samples a pass; the live setting), high (references and warp at S x the view size, box-filtered S x S: "
        "the accurate one) or auto (fast on the cpu backend, high on gl; docs/performance.md)");
  if (groups & kGuardBandOption)
    add_enum_option<bool>(cmd, "--guard-band", o.guard_band, {{"on", true}, {"off", false}},
                          "Warping methods: on (the references carry a margin beyond their corner views' frame, what the views "
                          "between them see; docs/performance.md) or off (the corner views' frame only), on either backend");
  if (groups & kRadiiOption)
    o.radii_given = add_enum_option<RadiiPolicy>(cmd, "--radii", o.radii, {{"auto", RadiiPolicy::Auto}, {"knn", RadiiPolicy::Knn}},
                                 "Splat radii of a file without them: knn (exact k-NN spacing for every point; the whole "
                                 "hierarchy) or auto (k-NN only where views would splat the input points, elsewhere from the "
                                 "level of detail's cells: less time and memory for large scans, docs/large-scans.md; with the "
                                 "level of detail off, knn)");
  if (groups & kLodOptions) {
    add_lod_tolerance_option(cmd, o.lod_tolerance);
    cmd->add_option("--lod-budget", o.lod_budget, "Most points one view may splat (coarser levels beyond it; 0: none)")
        ->capture_default_str();
    add_enum_option<LodBuilderChoice>(
        cmd, "--lod-method", o.lod_method,
        {{"auto", LodBuilderChoice::Auto}, {"octree", LodBuilderChoice::Octree}, {"sort", LodBuilderChoice::Sort},
         {"hash", LodBuilderChoice::Hash}},
        "LOD builder: octree (PCL's octree), sort (radix sort), hash (hashed cells); a still cloud gets the whole hierarchy, "
        "frames that change (and hash) only the levels the display shows; auto: octree for a still cloud, sort for frames "
        "that change (and for a still file whose radii the level of detail makes: --radii auto)");
  }
  if (groups & kFitOption)
    add_enum_option<FitMode>(cmd, "--fit", o.fit, {{"auto", FitMode::Auto}, {"none", FitMode::None}},
                             "auto: fit the cloud into the display volume; none: coordinates are metres");
}

FrameSettings frame_settings(const RenderOptions& o, bool animated, std::optional<double> turn_deg) {
  FrameSettings f;
  RenderSettings& s = f.render;
  s.method = o.method;
  s.supersample = o.supersample;
  s.quality = quality_of(o.quality, o.backend);
  s.guard_band = o.guard_band;
  std::optional<LodMethod> builder;
  if (o.lod_method == LodBuilderChoice::Octree) builder = LodMethod::Octree;
  if (o.lod_method == LodBuilderChoice::Sort) builder = LodMethod::Sort;
  if (o.lod_method == LodBuilderChoice::Hash) builder = LodMethod::Hash;
  s.lod = lod_policy(LodSettings{o.lod_tolerance, o.lod_budget}, builder, animated);
  f.placer.fit = o.fit;
  f.placer.turn_deg = turn_deg;
  // --radii auto (with the level of detail on): the placer estimates per-point radii only where
  // views would splat the input (FramePlacer::defer_radii).
  if (o.radii == RadiiPolicy::Auto && s.lod.enabled) f.placer.defer_radii_px = s.lod.view.tolerance_px;
  return f;
}

FrameSettings frame_settings(const RenderOptions& o, const FrameSource& source, std::optional<double> turn_deg) {
  return frame_settings(o, source.animated() || turn_deg.has_value(), turn_deg);
}

namespace {
// The process's one GL context, made by the first make_backend(Backend::Gl, ...).
std::shared_ptr<GlContext>& gl_context() {
  static std::shared_ptr<GlContext> ctx;
  return ctx;
}
}  // namespace

StatusOr<std::unique_ptr<FrameBackend>> make_backend(Backend b, Method method, const Display& d, int supersample) {
  if (b == Backend::Cpu) return std::unique_ptr<FrameBackend>();
  std::shared_ptr<GlContext>& ctx = gl_context();
  if (!ctx) {
    PX_ASSIGN_OR_RETURN(ctx, GlContext::create());
  }
  StatusOr<std::unique_ptr<FrameBackend>> made = make_gl_backend(ctx, d, supersample, method);
  if (!made.ok())  // the backend's words (a buffer the driver cannot hold); the options that sized it
    return Status::error("--backend gl --supersample " + std::to_string(supersample) + ": " + made.status().message());
  return made;
}

nlohmann::json backend_json(Backend b) {
  nlohmann::json j{{"name", backend_name(b)}};
  if (const std::shared_ptr<GlContext>& ctx = gl_context(); b == Backend::Gl && ctx) {
    const GlInfo& i = ctx->info();
    j["renderer"] = i.renderer;
    j["version"] = i.version;
    j["egl_platform"] = i.platform;
    j["atomic_int64"] = i.atomic_int64;
    j["stage_clock"] = "gl_timestamp";  // the stages the GPU runs are timed by its timestamp queries (gl_backend.cpp)
  }
  return j;
}

std::optional<ViewId> parse_view(const std::string& s, const Display& d) {
  int a = -1, b = -1;
  char comma = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &a, &comma, &b, &extra) != 3 || comma != ',') return std::nullopt;
  if (a < 0 || b < 0 || a >= d.views_x() || b >= d.views_y()) return std::nullopt;
  return ViewId{a, b};
}

std::vector<std::string> split_list(const std::string& value) {
  std::vector<std::string> out;
  std::stringstream ss(value);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

StatusOr<std::vector<double>> number_list(const std::string& option, const std::string& value, double lo, double hi,
                                          bool integers, bool open_lo, const std::string& what) {
  std::vector<double> out;
  for (const std::string& t : split_list(value)) {
    char* end = nullptr;
    const double v = integers ? double(std::strtol(t.c_str(), &end, 10)) : std::strtod(t.c_str(), &end);
    if (!end || *end || !(open_lo ? v > lo : v >= lo) || !(v <= hi)) return Status::error(option + " " + t + ": expected " + what);
    out.push_back(v);
  }
  return out;
}

StatusOr<Eye> eye_option(const std::string& xyz) {
  const StatusOr<std::vector<double>> v = number_list("--eye", xyz, -1e6, 1e6, false, false, "X,Y,Z in metres");
  if (!v.ok() || v.value().size() != 3 || !(v.value()[2] > 0))
    return Status::error("--eye " + xyz + ": expected X,Y,Z in metres with Z > 0 (the viewer's side of the panel)");
  return Eye{v.value()[0], v.value()[1], v.value()[2]};
}

std::optional<std::pair<int, int>> parse_size(const std::string& wxh) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(wxh.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') || w < 1 || h < 1)
    return std::nullopt;
  return std::pair{w, h};
}

StatusOr<Display> view_size_option(const Display& d, const std::string& wxh) {
  const std::optional<std::pair<int, int>> size = parse_size(wxh);
  if (!size) return Status::error("--view-size " + wxh + ": expected WxH, e.g. 480x270");
  StatusOr<Display> resized = with_view_size(d, size->first, size->second);
  if (!resized.ok()) return Status::error("--view-size " + resized.status().message());
  return resized;
}

ProgressLine::ProgressLine(bool enabled) : enabled_(enabled && ::isatty(2)) {}

void ProgressLine::operator()(const std::string& what, std::size_t done, std::size_t total) {
  if (!enabled_) return;
  std::lock_guard lock(mutex_);
  const int pct = int(100 * done / total);
  if (pct == last_ && what == last_what_) return;
  if (what != last_what_) started_ = std::chrono::steady_clock::now();
  last_ = pct;
  last_what_ = what;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  char rate[32] = "";
  if (s > 0.2) {
    const double r = double(done) / s;
    if (r >= 1e6) std::snprintf(rate, sizeof rate, ", %.1f M/s", r / 1e6);
    else std::snprintf(rate, sizeof rate, ", %.0f/s", r);
  }
  std::fprintf(stderr, "\r%s: %zu / %zu (%d%%%s)   %s", what.c_str(), done, total, pct, rate, done == total ? "\n" : "");
  std::fflush(stderr);
}

nlohmann::json stages_json(const StageTimer& t) {
  nlohmann::json s = nlohmann::json::object();
  for (const auto& [name, ms] : t.stages()) s[name] = ms;
  return s;
}

nlohmann::json holes_json(const HoleStats& h) {
  return {{"subpixels", h.holes}, {"from_previous_frame", h.from_previous}, {"from_background_side", h.from_side},
          {"background", h.background}, {"copied", h.copied}};
}

nlohmann::json lod_json(const LodOptions& lod, const std::optional<LodShape>& shape) {
  if (!lod.enabled) return nullptr;
  nlohmann::json j = {{"tolerance_px", lod.view.tolerance_px}, {"budget", lod.view.budget}, {"method", lod_method_name(lod.method)}};
  if (shape) {
    j["method"] = lod_method_name(shape->method);  // the builder used (radii deferred: hash)
    j["depth"] = shape->depth;
    j["chunks"] = shape->chunks;
    j["levels"] = nlohmann::json::array();
    for (const auto& [cell, points] : shape->levels) j["levels"].push_back({{"cell_m", cell}, {"points", points}});
  }
  return j;
}

nlohmann::json frame_json(const FrameReport& r) {
  nlohmann::json j = {{"ms", r.ms}, {"points", r.points}, {"points_splatted", r.points_splatted}, {"stages", stages_json(r.stages)}};
  if (r.holes) j["holes"] = holes_json(*r.holes);
  return j;
}

nlohmann::json display_json(const Display& d) { return nlohmann::json::parse(display_to_json(d)); }

nlohmann::json evaluation_json(const Evaluation& e, const Display& d, const LodOptions& lod, const std::string& input) {
  nlohmann::json q;
  q["display"] = display_json(d);
  q["view_size"] = {e.view_w, e.view_h};
  q["views_evaluated"] = e.views.size();
  q["input"] = input;
  q["points"] = e.points;
  q["ground_truth"] = {{"method", "mvr"}, {"supersample", e.truth.supersample}, {"frame_ms", e.truth_ms},
                       {"points_splatted", e.truth_splatted}, {"lod", false}};
  if (e.lod) {
    q["lod"] = lod_json(lod, e.lod);
    q["lod"]["build_ms"] = e.lod_build_ms;
  }
  q["methods"] = nlohmann::json::object();
  for (const CaseResult& r : e.cases) {
    nlohmann::json j = {{"ssim_mean", r.ssim_mean}, {"ssim_min", r.ssim_min}, {"ssim_p5", r.ssim_p5}, {"psnr_mean", r.psnr_mean},
                        {"psnr_min", r.psnr_min}, {"frame_ms", r.frame_ms}, {"supersample", r.c.settings.supersample},
                        {"lod_tolerance_px", r.c.settings.lod.enabled ? r.c.settings.lod.view.tolerance_px : 0.0},
                        {"points_splatted", r.points_splatted}, {"stages", stages_json(r.stages)}};
    if (r.holes) j["holes"] = holes_json(*r.holes);
    if (!r.c.sweep) {
      j["views"] = nlohmann::json::array();
      for (std::size_t i = 0; i < e.views.size(); ++i)
        j["views"].push_back({{"a", e.views[i].a}, {"b", e.views[i].b}, {"ssim", r.ssim[i]}, {"psnr", r.psnr[i]}});
      j["worst_view"] = {e.views[r.worst].a, e.views[r.worst].b};
    }
    q["methods"][r.c.name] = std::move(j);
  }
  return q;
}

Status write_text(const std::string& path, const std::string& text) {
  return write_file_atomic(path, [&](std::FILE* f) {
    std::fwrite(text.data(), 1, text.size(), f);
    return ok_status();
  });
}

void add_json_option(CLI::App* cmd, JsonOut& out, const std::string& what) {
  out.option = cmd->add_option("--json", out.path, "Write " + what + " as JSON to FILE; with no FILE (or -), print it instead of the summary")
                   ->expected(0, 1)
                   ->type_name("[FILE]");
}

Status write_json(const JsonOut& out, const nlohmann::json& j) {
  if (!out.wanted()) return ok_status();
  if (out.to_stdout()) {
    std::printf("%s\n", j.dump(2).c_str());
    return ok_status();
  }
  return write_text(out.path, j.dump(2) + "\n");
}

}  // namespace px::cli
