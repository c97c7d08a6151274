#include "options.h"

#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "io/cloud_io.h"
#include "scene/scene.h"
#include "source/copc_loader.h"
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
                              {"intensity", ColorMode::Intensity}, {"normal", ColorMode::Normal},
                              {"classification", ColorMode::Classification}, {"return", ColorMode::Return}},
                             "Colour: rgb (the file's), intensity (grey, 1st-99th percentile), elevation (height ramp along the up "
                             "axis, shaded), normal (the estimated normal as RGB), classification (LAS: the ASPRS class in "
                             "Potree's colours, docs/io-lod.md), return (LAS: single, first, intermediate, last); auto: rgb where "
                             "the file has colour, else intensity, else elevation (a channel constant over the cloud counts as none)");
  cmd->add_option("--classes", args.classes,
                  "Keep only the points of these LAS classes (comma-separated codes 0-255: 2 ground, 6 building, ...)")
      ->delimiter(',')
      ->check(CLI::Range(0, 255))
      ->type_name("LIST");
  cmd->add_option("--drop-classes", args.drop_classes,
                  "Remove the points of these LAS classes (comma-separated codes 0-255: 7 and 18 are noise)")
      ->delimiter(',')
      ->check(CLI::Range(0, 255))
      ->type_name("LIST");
  add_enum_option<UpAxis>(cmd, "--up", args.up, {{"auto", UpAxis::Auto}, {"x", UpAxis::X}, {"y", UpAxis::Y}, {"z", UpAxis::Z}},
                          "The cloud's up axis, turned to the display's vertical (right-handed) for the fit and the elevation "
                          "colours; auto: the format's (z for LAS, y for PLY and the others)");
}

ColorPolicy color_policy(const ColorArgs& args) {
  ColorPolicy p;
  p.mode = args.color;
  if (args.up != UpAxis::Auto) p.up = Axis(int(args.up) - 1);
  for (const int k : args.classes) p.classes.push_back(std::uint8_t(k));
  for (const int k : args.drop_classes) p.drop_classes.push_back(std::uint8_t(k));
  return p;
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

void add_drop_chunks_option(CLI::App* cmd, ConnectArgs& args) {
  add_enum_option<bool>(cmd, "--drop-chunks", args.drop_chunks, {{"on", true}, {"off", false}},
                        "With --connect: skip decoding the chunks of a frame that no view of --display can show (a wall's "
                        "tile decodes about its share; version 3 frames, docs/streaming.md); off decodes every chunk");
}

void drop_chunks_outside(FrameSource& source, const ConnectArgs& args, const Display& d, const FrameSettings& settings) {
  auto* stream = dynamic_cast<StreamSource*>(&source);
  if (!stream || !args.drop_chunks) return;
  const bool guard = warps(settings.render.method) && settings.render.guard_band;
  stream->drop_chunks_outside(d, settings.placer.fit, guard);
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
  if (!opened.ok()) {  // the library's words, which may name the endpoint already
    const std::string& m = opened.status().message();
    return Status::error("--connect " + (m.starts_with(args.connect.endpoint + ":") ? m : args.connect.endpoint + ": " + m));
  }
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
                    "reference), mdibr-paper (floor shifts, no joining), prr (point retracing: the points binned into the display's "
                    "voxels, each voxel's EIA pixels from a table made once per display; the default: faster than mdibr and "
                    "closer to mvr on every scan scored, docs/performance.md)");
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
  if (groups & kCopcLevelsOption)
    add_enum_option<CopcLevels>(
        cmd, "--copc-levels", o.copc_levels, {{"auto", CopcLevels::Auto}, {"file", CopcLevels::File}, {"build", CopcLevels::Build}},
        "A still COPC file's level of detail: file (made from the nodes read, COPC's octree: no build), build (ours, built "
        "over the points read as for any file) or auto (file where the points read get k-NN radii, --radii knn or a sample "
        "sparse for the display: the same picture in less time; build where the level of detail makes the radii of a dense "
        "sample, which scored better: docs/io-lod.md)");
  if (groups & kFitOption)
    add_enum_option<FitMode>(cmd, "--fit", o.fit, {{"auto", FitMode::Auto}, {"none", FitMode::None}},
                             "auto: fit the cloud into the display volume; none: coordinates are metres");
}

void add_copc_budget_option(CLI::App* cmd, double& mb) {
  cmd->add_option("--copc-budget", mb,
                  "A COPC input read as the pose moves: the most its decoded points may hold, MiB (the coarsest, nearest nodes "
                  "first; docs/io-lod.md)")
      ->check(CLI::Range(1.0, 1048576.0))->capture_default_str();
}

StatusOr<std::unique_ptr<FrameSource>> copc_live_source(std::unique_ptr<FrameSource> source, const InputArgs& args, const Display& d,
                                                        FrameSettings& settings, double budget_mb) {
  if (!settings.placer.show_tolerance_px || source->animated() || !args.connect.endpoint.empty() ||
      format_from_extension(args.input) != CloudFormat::Las)
    return source;
  const ColorPolicy policy = color_policy(args.color);
  CopcLoaderOptions o;
  o.fit = settings.placer.fit;
  o.up = policy.up.value_or(Axis::Z);  // LAS is Z-up
  o.tolerance_px = *settings.placer.show_tolerance_px;
  o.budget_bytes = std::uint64_t(budget_mb * 1048576.0);
  StatusOr<std::unique_ptr<CopcLoader>> loader = CopcLoader::open(args.input, d, o);
  if (!loader.ok()) {
    const std::string& m = loader.status().message();  // a budget too small is --copc-budget's
    return Status::error(m.find("COPC budget") != std::string::npos ? "--copc-budget: " + m : m);
  }
  if (!loader.value()) return source;  // not COPC: read whole
  settings.placer.show_tolerance_px.reset();
  return std::unique_ptr<FrameSource>(std::make_unique<CopcLiveSource>(std::move(loader).value(), policy));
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
  s.lod = lod_policy(LodSelection{o.lod_tolerance, o.lod_budget}, builder, animated);
  f.placer.fit = o.fit;
  f.placer.turn_deg = turn_deg;
  // --radii auto (with the level of detail on): the placer estimates per-point radii only where
  // views would splat the input (FramePlacer::defer_radii).
  if (o.radii == RadiiPolicy::Auto && s.lod.enabled) f.placer.defer_radii_px = s.lod.view.tolerance_px;
  // A still file read for what the display shows at that tolerance (a COPC file's nodes).
  if (s.lod.enabled && !animated) f.placer.show_tolerance_px = s.lod.view.tolerance_px;
  if (f.placer.show_tolerance_px)
    f.placer.copc_levels = o.copc_levels == CopcLevels::File    ? CopcLevelsUse::File
                           : o.copc_levels == CopcLevels::Build ? CopcLevelsUse::Build
                                                                : CopcLevelsUse::Auto;
  return f;
}

FrameSettings frame_settings(const RenderOptions& o, const FrameSource& source, std::optional<double> turn_deg) {
  return frame_settings(o, source.animated() || turn_deg.has_value(), turn_deg);
}

std::optional<ViewId> parse_view(const std::string& s, const Display& d) {
  int a = -1, b = -1;
  char comma = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &a, &comma, &b, &extra) != 3 || comma != ',') return std::nullopt;
  if (a < 0 || b < 0 || a >= d.views_x() || b >= d.views_y()) return std::nullopt;
  return ViewId{a, b};
}

StatusOr<ViewId> view_option(const std::string& option, const std::string& value, const Display& d) {
  if (const std::optional<ViewId> v = parse_view(value, d)) return *v;
  return Status::error(option + " " + value + ": expected A,B with 0 <= A < " + std::to_string(d.views_x()) + " and 0 <= B < " +
                       std::to_string(d.views_y()));
}

StatusOr<std::vector<ViewId>> view_options(const std::string& option, const std::vector<std::string>& values, const Display& d) {
  std::vector<ViewId> views;
  for (const std::string& v : values) {
    PX_ASSIGN_OR_RETURN(const ViewId id, view_option(option, v, d));
    views.push_back(id);
  }
  return views;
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

}  // namespace px::cli
