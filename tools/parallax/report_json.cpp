#include "report_json.h"

#include <cstdio>

#include "core/stats.h"
#include "backends.h"
#include "io/file_io.h"
#include "stream/stream_source.h"

namespace px::cli {

nlohmann::json run_json(const FrameSource& source, const Display& d, const RenderSettings& s, Backend b) {
  nlohmann::json j{{"input", source.describe()},
                   {"color", color_json(source)},
                   {"display", display_json(d)},
                   {"method", method_name(s.method)},
                   {"backend", backend_json(b)},
                   {"supersample", s.supersample},
                   {"quality", quality_name(s.quality)},
                   {"guard_band", s.guard_band}};
  if (const std::optional<CopcReadStats> c = source.copc_read()) {  // what a COPC file's read took of it
    j["copc"] = {{"nodes_read", c->nodes_read}, {"nodes", c->nodes},           {"points_read", c->points_read},
                 {"points", c->points},         {"pages_read", c->pages_read}, {"depth_read", c->depth_read},
                 {"depth", c->depth},           {"spacing", c->spacing}};
    if (c->file_bytes) {  // a remote file: what travelled
      j["copc"]["bytes_fetched"] = c->bytes_fetched;
      j["copc"]["file_bytes"] = c->file_bytes;
    }
  }
  return j;
}

nlohmann::json color_json(const FrameSource& source) {
  return {{"mode", color_mode_name(source.color_use().mode)},
          {"requested", color_mode_name(source.color_policy().mode)},
          {"up", axis_name(source.color_use().up)}};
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
          {"incomplete", s.incomplete},
          {"latency_ms", {{"median", median(s.latency_ms)}, {"p99", percentile(s.latency_ms, 0.99)}}},
          {"bytes_per_point", s.points ? double(s.payload_bytes) / double(s.points) : 0.0},
          {"drop_chunks", stream->dropping()},
          {"chunks_decoded", s.chunks_decoded},
          {"chunks_skipped", s.chunks_skipped},
          {"points_decoded", s.points_decoded},
          {"points_skipped", s.points_skipped},
          {"chunks_early", s.chunks_early},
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

nlohmann::json stages_json(const StageTimer& t) {
  nlohmann::json s = nlohmann::json::object();
  for (const auto& [name, ms] : t.stages()) s[name] = ms;
  return s;
}

nlohmann::json holes_json(const HoleStats& h) {
  return {{"subpixels", h.holes}, {"from_previous_frame", h.from_previous}, {"from_background_side", h.from_side},
          {"background", h.background}, {"copied", h.copied}};
}

nlohmann::json lod_json(const LodPolicy& lod, const std::optional<LodShape>& shape) {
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
  nlohmann::json j = {
      {"ms", r.ms}, {"points", r.points}, {"points_splatted", r.points_splatted.value()}, {"stages", stages_json(r.stages)}};
  if (r.holes) j["holes"] = holes_json(*r.holes);
  if (r.prr) j["prr"] = {{"voxels", r.prr->voxels}, {"runs", r.prr->runs}};
  return j;
}

nlohmann::json display_json(const Display& d) { return nlohmann::json::parse(display_to_json(d)); }

nlohmann::json evaluation_json(const Evaluation& e, const Display& d, const LodPolicy& lod, const std::string& input) {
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
