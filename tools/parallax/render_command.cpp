// parallax render: frames of a point cloud (or the default scene) into EIA PNGs and a report.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "commands.h"
#include "io/cloud_io.h"
#include "io/png_io.h"
#include "render/frame_points.h"
#include "lod_cache.h"

namespace px::cli {
namespace {

struct RenderArgs {
  InputArgs input;
  RenderOptions render;
  std::string display = "paper", out = "out";
  std::vector<std::string> save_views;
  int frames = 0;  // 0: one frame, or every file of a sequence
  int first_frame = 0;
  bool save_frames = false, quiet = false;
  std::string lod_cache;  // --lod-cache DIR
};

int run_render(const RenderArgs& args) {
  const auto t0 = std::chrono::steady_clock::now();
  PX_ASSIGN_OR_FAIL(const Display d, load_display(args.display));
  const Method method = args.render.method;
  PX_ASSIGN_OR_FAIL(const std::vector<ViewId> saved, view_options("--save-view", args.save_views, d));
  if (!args.input.connect.endpoint.empty() && args.first_frame != 0)
    return fail("--first-frame is for files and the default scene: a stream starts with the frame that arrives");
  // The backend before the input is read (it needs only the method and the supersample).
  PX_ASSIGN_OR_FAIL(std::unique_ptr<FrameBackend> backend, backend_factory(args.render.backend, d)(frame_settings(args.render, false).render));
  PX_ASSIGN_OR_FAIL(std::unique_ptr<FrameSource> source, open_source(args.input));
  const std::size_t first = std::size_t(args.first_frame);
  const StatusOr<std::size_t> counted = frames_to_render(*source, first, std::size_t(args.frames));
  if (!counted.ok()) return fail("--frames / --first-frame: " + counted.status().message());
  const std::size_t frames = counted.value();
  std::error_code ec;
  std::filesystem::create_directories(args.out + (args.save_frames ? "/frames" : ""), ec);
  if (ec || !std::filesystem::is_directory(args.out))
    return fail(args.out + ": cannot create the output directory" + (ec ? ": " + ec.message() : std::string()));
  const std::string out = args.out + "/";

  const FrameSettings fs = frame_settings(args.render, *source);
  const RenderSettings& settings = fs.render;
  FramePlacer placer(*source, d, fs.placer);
  drop_chunks_outside(*source, args.input.connect, d, fs);
  ProgressLine progress(!args.quiet);
  source->set_progress([&](const std::string& what, std::size_t done, std::size_t all) { progress(what, done, all); });
  std::optional<LargeScan> scan;
  if (!args.lod_cache.empty()) {
    PX_ASSIGN_OR_FAIL(LargeScan s, open_lod_cache(args.lod_cache, args.input, args.render, d, settings.lod, progress));
    if (!s.cache_note.empty() && !args.quiet) std::fprintf(stderr, "parallax render: %s\n", s.cache_note.c_str());
    scan = std::move(s);
  }
  FrameRenderer renderer(d, settings, !saved.empty(), std::move(backend));
  placer.move_on_device(renderer.moves_scene_on_device());  // (the default scene moved on the GPU: PARALLAX_GL_GPU_LOD=1)
  if (frames == 1) renderer.set_progress([&](std::size_t done, std::size_t all) { progress("rendering views", done, all); });
  StageTimer total;
  HoleStats holes;
  std::optional<Lod> still_lod;  // a still cloud's, built once when the points can go
  std::size_t still_points = 0;
  nlohmann::json frame_reports = nlohmann::json::array(), lod_report = lod_json(settings.lod, std::nullopt);
  for (std::size_t f = 0; f < frames; ++f) {
    const auto tf = std::chrono::steady_clock::now();
    const FrameReport* rp = nullptr;
    if (scan) {
      rp = &renderer.render(scan->lod, scan->points, f == 0 ? &scan->stages : nullptr);
      if (f == 0) lod_report = lod_json(settings.lod, shape_of(scan->lod));
    } else if (still_lod) {
      rp = &renderer.render(*still_lod, still_points);
    } else {
      PX_ASSIGN_OR_FAIL(PlacedFrame* frame, placer.frame(first + f));
      if (std::optional<Lod> file_lod = placer.take_file_lod()) {
        // A COPC file's levels, made from the nodes read (--copc-levels file): nothing to build,
        // and the points, which the finest level holds, can go.
        StageTimer stages = frame->stages;
        still_lod = std::move(file_lod);
        still_points = frame->cloud->size();
        placer.release_still();
        rp = &renderer.render(*still_lod, still_points, &stages);
        lod_report = lod_json(settings.lod, shape_of(*still_lod));
      } else if (!placer.animated() && placer.radii_deferred()) {
        // A still cloud without radii: its level of detail (no level 0) is all the frames need,
        // so the points are freed before the first frame is rendered (peak memory).
        StageTimer stages = frame->stages;
        LodBuildOptions build = lod_build_options(*frame->cloud, d, settings.lod);
        build.progress = [&](std::size_t done, std::size_t all) { progress("building the level of detail", done, all); };
        still_lod = stages.time("lod", [&] { return build_lod(*frame->cloud, build); });
        still_points = frame->cloud->size();
        placer.release_still();
        rp = &renderer.render(*still_lod, still_points, &stages);
        lod_report = lod_json(settings.lod, shape_of(*still_lod));
      } else {
        rp = &renderer.render(*frame->cloud, frame->changed, &frame->stages, {}, frame->motion ? &*frame->motion : nullptr);
        if (rp->lod && frame->changed) lod_report = lod_json(settings.lod, shape_of(*rp->lod));
      }
    }
    const FrameReport& r = *rp;
    if (r.holes) holes.add(*r.holes);
    total.add(r.stages);
    nlohmann::json j = frame_json(r);
    if (args.save_frames) {
      char name[48];
      std::snprintf(name, sizeof name, "frames/eia_%04zu.png", first + f);
      const auto tw = std::chrono::steady_clock::now();
      const Status s = write_png(out + name, renderer.eia());
      if (!s.ok()) return fail(s.message());
      j["stages"]["write"] = ms_since(tw);
      total.add("write", ms_since(tw));
    }
    j["frame"] = first + f;
    j["wall_ms"] = ms_since(tf);  // the source's stages, the renderer's and the write
    frame_reports.push_back(std::move(j));
    if (frames > 1) progress("rendering frames", f + 1, frames);
  }

  const Status written = total.time("write", [&]() -> Status {
    PX_RETURN_IF_ERROR(write_png(out + "eia.png", renderer.eia()));
    const ViewSet& views = renderer.views();
    for (ViewId v : saved)
      PX_RETURN_IF_ERROR(write_png(out + "view_" + std::to_string(v.a) + "_" + std::to_string(v.b) + ".png", views.view(v),
                                   views.view_w, views.view_h));
    return ok_status();
  });
  if (!written.ok()) return fail(written.message());

  const FrameReport& last = renderer.report();
  nlohmann::json report = run_json(*source, d, settings, args.render.backend);
  report["points"] = last.points;
  report["points_dropped"] = scan ? scan->dropped : placer.dropped();
  report["points_splatted"] = last.points_splatted.value();  // last frame, summed over the splatted views
  report["lod"] = lod_report;
  const Placement& placement = scan ? scan->placement : placer.placement();
  if (!scan) report["origin"] = placer.file_origin();
  report["fit"] = {{"mode", args.render.fit == FitMode::None ? "none" : "auto"}, {"centre", placement.centre}, {"scale", placement.scale}};
  if (scan) {  // (read out of core: the colour its blocks were given)
    report["color"] = {{"mode", color_mode_name(scan->color.mode)}, {"requested", color_mode_name(args.input.color.color)},
                       {"up", axis_name(scan->color.up)}};
    report["lod_cache"] = {{"path", scan->cache_path}, {"hit", scan->from_cache}, {"note", scan->cache_note}};
  }
  report["frames"] = frames;
  report["stages"] = stages_json(total);
  report["frame_reports"] = frame_reports;
  if (warps(method)) report["holes"] = holes_json(holes);
  if (nlohmann::json stream = stream_json(*source); !stream.is_null()) report["stream"] = stream;
  if (nlohmann::json a = accumulation_json(placer); !a.is_null()) report["accumulate"] = a;
  report["total_ms"] = ms_since(t0);
  if (const Status s = write_text(out + "report.json", report.dump(2) + "\n"); !s.ok()) return fail(s.message());
  if (!args.quiet)
    std::printf("parallax render: %s, %zu points, %zu frame(s) of %d views of %dx%d, EIA %dx%d in %.1f s -> %seia.png\n",
                method_name(method), last.points, frames, d.view_count(), d.lenses_x(), d.lenses_y(), d.panel_px_x, d.panel_px_y,
                report["total_ms"].get<double>() / 1000.0, out.c_str());
  return 0;
}

}  // namespace

Run add_render(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand("render", "Render a point cloud (or the default scene) into an EIA");
  add_input_options(cmd, args->input,
                    "Point cloud (PLY, Draco .drc, PCD, LAS or LAZ, OpenVDB .vdb), or a directory / glob of them, one per frame; default: the animated default scene");
  add_connect_options(cmd, args->input.connect);
  add_drop_chunks_option(cmd, args->input.connect);
  add_display_option(cmd, args->display);
  add_render_options(cmd, args->render, kAllRenderOptions | kCopcLevelsOption);
  cmd->add_option("--save-view", args->save_views, "Also write view A,B (A column from the left, B row from the top) as view_A_B.png")
      ->delimiter(' ');
  cmd->add_option("--out", args->out, "Output directory (eia.png, view_A_B.png, report.json)")->capture_default_str();
  cmd->add_option("--frames", args->frames, "Frames to render (default: 1, or every file of a sequence); frame f fills holes from f-1")
      ->check(CLI::Range(1, 1000000));
  cmd->add_flag("--save-frames", args->save_frames, "Write every frame's EIA as frames/eia_NNNN.png");
  cmd->add_option("--first-frame", args->first_frame, "Start at this frame (time F / 30 s of the default scene, or file F)")
      ->check(CLI::Range(0, 1000000));
  cmd->add_flag("--quiet", args->quiet, "No progress or summary");
  cmd->add_option("--lod-cache", args->lod_cache,
                  "A still binary PLY's level of detail built out of core (a block of points at a time, in bounded memory: "
                  "scans larger than memory) and kept in DIR; later runs with the same file and display read it instead "
                  "(rebuilt when the file changes). Colour: the file's (rgb). docs/large-scans.md")
      ->type_name("DIR");
  return [args] { return run_render(*args); };
}

}  // namespace px::cli
