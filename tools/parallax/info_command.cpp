// parallax info: what a point-cloud file holds, without rendering it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "io/cloud_io.h"
#include "io/copc.h"
#include "io/file_io.h"
#include "io/las.h"
#include "scene/color.h"

namespace px::cli {
namespace {

// What a LAS user looks at (LAS only): the header's facts and VLRs, with the classes, returns,
// GPS times and scan angles counted from the points read.
nlohmann::json las_json(const LasHeaderInfo& h, const PointCloud& c) {
  nlohmann::json j;
  j["version"] = std::to_string(h.version_major) + "." + std::to_string(h.version_minor);
  j["point_format"] = h.format;
  j["record_length"] = h.record_length;
  j["compression"] = h.compressed ? "laz" : "none";
  j["laz_compressor"] = h.compressed ? nlohmann::json(h.laz_compressor) : nlohmann::json(nullptr);
  j["chunks"] = h.compressed ? nlohmann::json(h.laz_chunks) : nlohmann::json(nullptr);
  j["points"] = h.count;
  j["scale"] = h.quantization.scale;
  j["offset"] = h.quantization.offset;
  j["header_bounds"] = {{"min", h.min}, {"max", h.max}};
  j["system_id"] = h.system_id;
  j["software"] = h.software;
  std::size_t counts[256] = {};
  for (const std::uint8_t k : c.classification) ++counts[k];
  nlohmann::json classes = nlohmann::json::array();
  for (int k = 0; k < 256; ++k)
    if (counts[k]) classes.push_back({{"class", k}, {"name", las_class_name(k)}, {"points", counts[k]}});
  j["classes"] = classes;
  std::size_t by_number[16] = {}, kinds[5] = {};
  for (std::size_t i = 0; i < c.return_number.size(); ++i) {
    ++by_number[c.return_number[i] & 15];
    ++kinds[int(return_kind(c.return_number[i], c.return_count[i]))];
  }
  nlohmann::json numbers = nlohmann::json::object();
  for (int r = 0; r < 16; ++r)
    if (by_number[r]) numbers[std::to_string(r)] = by_number[r];
  j["returns"] = {{"by_number", numbers},
                  {"single", kinds[int(ReturnKind::Single)]},
                  {"first", kinds[int(ReturnKind::First)]},
                  {"intermediate", kinds[int(ReturnKind::Intermediate)]},
                  {"last", kinds[int(ReturnKind::Last)]},
                  {"unset", kinds[int(ReturnKind::Unset)]}};
  j["gps_time"] = nullptr;
  if (!c.gps_time.empty()) {
    const auto [lo, hi] = std::minmax_element(c.gps_time.begin(), c.gps_time.end());
    j["gps_time"] = {{"min", *lo}, {"max", *hi}};
  }
  j["scan_angle"] = nullptr;
  if (!c.scan_angle.empty()) {
    const auto [lo, hi] = std::minmax_element(c.scan_angle.begin(), c.scan_angle.end());
    j["scan_angle"] = {{"min", *lo}, {"max", *hi}};
  }
  j["extra_bytes"] = h.extra_bytes;
  nlohmann::json extra = nlohmann::json::array();
  for (const LasExtraField& f : h.extra)
    extra.push_back({{"name", f.name}, {"data_type", f.data_type}, {"bytes", f.bytes}, {"description", f.description}});
  j["extra_fields"] = extra;
  j["crs"] = h.crs.empty() ? nlohmann::json(nullptr) : nlohmann::json(h.crs);
  nlohmann::json vlrs = nlohmann::json::array();
  for (const LasVlr& v : h.vlrs)
    vlrs.push_back({{"user_id", v.user_id}, {"record_id", v.record_id}, {"description", v.description}, {"bytes", v.data_bytes},
                    {"extended", v.extended}});
  j["vlrs"] = vlrs;
  return j;
}

// The same as lines under the summary.
void print_las(const nlohmann::json& j) {
  std::string compression = "uncompressed";
  if (j["compression"] == "laz")
    compression = "LAZ (LASzip compressor " + std::to_string(j["laz_compressor"].get<int>()) + ", " +
                  std::to_string(j["chunks"].get<std::size_t>()) + " chunks)";
  std::printf("  LAS %s, point format %d (%zu-byte records, %zu extra bytes), %s\n", j["version"].get<std::string>().c_str(),
              j["point_format"].get<int>(), j["record_length"].get<std::size_t>(), j["extra_bytes"].get<std::size_t>(),
              compression.c_str());
  std::printf("  software  %s (system: %s)\n", j["software"].get<std::string>().c_str(), j["system_id"].get<std::string>().c_str());
  const auto& s = j["scale"];
  const auto& o = j["offset"];
  std::printf("  scale     %g %g %g\n  offset    %.6f %.6f %.6f\n", s[0].get<double>(), s[1].get<double>(), s[2].get<double>(),
              o[0].get<double>(), o[1].get<double>(), o[2].get<double>());
  std::printf("  classes  ");
  for (const auto& k : j["classes"])
    std::printf(" %d %s: %zu;", k["class"].get<int>(), k["name"].get<std::string>().c_str(), k["points"].get<std::size_t>());
  std::printf("\n");
  const auto& r = j["returns"];
  std::printf("  returns   single %zu, first %zu, intermediate %zu, last %zu, unset %zu; by number:", r["single"].get<std::size_t>(),
              r["first"].get<std::size_t>(), r["intermediate"].get<std::size_t>(), r["last"].get<std::size_t>(),
              r["unset"].get<std::size_t>());
  for (const auto& [n, count] : r["by_number"].items()) std::printf(" %s: %zu", n.c_str(), count.get<std::size_t>());
  std::printf("\n");
  if (!j["gps_time"].is_null())
    std::printf("  gps time  %.6f .. %.6f\n", j["gps_time"]["min"].get<double>(), j["gps_time"]["max"].get<double>());
  if (!j["scan_angle"].is_null())
    std::printf("  scan angle %g .. %g degrees\n", j["scan_angle"]["min"].get<double>(), j["scan_angle"]["max"].get<double>());
  if (!j["extra_fields"].empty()) {
    std::printf("  extra bytes");
    for (const auto& f : j["extra_fields"])
      std::printf(" %s (type %d, %zu bytes);", f["name"].get<std::string>().c_str(), f["data_type"].get<int>(), f["bytes"].get<std::size_t>());
    std::printf("\n");
  }
  if (const auto& k = j.value("copc", nlohmann::json()); !k.is_null())
    std::printf("  copc      %zu nodes in %zu hierarchy pages, levels 0..%zu, spacing %g (root) .. %g, cube %g edge\n",
                k["nodes"].get<std::size_t>(), k["pages"].get<std::size_t>(), k["depth"].get<std::size_t>(), k["spacing"].get<double>(),
                std::ldexp(k["spacing"].get<double>(), -k["depth"].get<int>()), 2 * k["halfsize"].get<double>());
  std::printf("  crs       %s\n", j["crs"].is_null() ? "none" : j["crs"].get<std::string>().c_str());
  std::printf("  vlrs     ");
  for (const auto& v : j["vlrs"])
    std::printf(" %s %d%s;", v["user_id"].get<std::string>().c_str(), v["record_id"].get<int>(), v["extended"].get<bool>() ? " (EVLR)" : "");
  std::printf("\n");
}

struct InfoArgs {
  std::string file;
  JsonOut json;
};

int run_info(InfoArgs args) {
  // The old spelling, info --json FILE: the file, printed.
  if (args.file.empty() && args.json.wanted() && !args.json.to_stdout()) args.file = std::exchange(args.json.path, std::string());
  if (args.file.empty()) return fail("info: FILE, the point cloud to describe, is required");
  StatusOr<InputFile> input = InputFile::open(args.file);  // local or remote: opened (fetched) once
  if (!input.ok()) return fail(input.status().message());
  StatusOr<LoadedCloud> loaded = read_cloud(input.value());
  if (!loaded.ok()) return fail(loaded.status().message());
  const PointCloud& c = loaded.value().cloud;
  const char* format = format_name(loaded.value().format);
  // The header and VLRs, read again (mapped: nothing copied); the file checked whole after.
  const auto las_of = [&]() -> StatusOr<nlohmann::json> {
    if (loaded.value().format != CloudFormat::Las) return nlohmann::json(nullptr);
    PX_ASSIGN_OR_RETURN(const LasHeaderInfo header, read_las_header(input.value().bytes(), args.file));
    nlohmann::json las = las_json(header, c);
    las["copc"] = nullptr;
    if (is_copc(input.value().bytes())) {
      PX_ASSIGN_OR_RETURN(CopcReader copc, CopcReader::open(input.value().bytes(), args.file));
      PX_ASSIGN_OR_RETURN(const std::vector<CopcNode> nodes, copc.nodes());
      std::vector<std::size_t> per_level(copc.deepest_level() + 1, 0);
      for (const CopcNode& n : nodes) ++per_level[std::size_t(n.key.level)];
      const CopcInfo& i = copc.info();
      las["copc"] = {{"nodes", nodes.size()}, {"depth", copc.deepest_level()}, {"spacing", i.spacing}, {"pages", copc.pages_read()},
                     {"nodes_per_level", per_level}, {"center", i.center}, {"halfsize", i.halfsize}};
    }
    return las;
  };
  StatusOr<nlohmann::json> las_read = las_of();
  if (const Status whole = input.value().intact(); !whole.ok()) return fail(whole.message());
  if (!las_read.ok()) return fail(las_read.status().message());
  const nlohmann::json las = std::move(las_read).value();
  const Bounds b = bounds(c);
  // The bounding box in the file's own coordinates: origin + offsets, in double.
  std::array<double, 3> lo, hi;
  for (int k = 0; k < 3; ++k) {
    lo[k] = c.origin[k] + double(b.min[k]);
    hi[k] = c.origin[k] + double(b.max[k]);
  }
  if (args.json.wanted()) {
    nlohmann::json j;
    j["file"] = args.file;
    j["format"] = format;
    j["points"] = c.size();
    j["dropped"] = c.dropped;
    j["has_color"] = c.has_file_color;
    j["color"] = describe_color_channel(c);
    j["intensity"] = describe_intensity_channel(c);
    j["up"] = axis_name(c.up);
    j["auto_color"] = color_mode_name(choose_color(c, ColorMode::Auto).value());
    j["bbox_min"] = lo;
    j["bbox_max"] = hi;
    j["origin"] = c.origin;
    j["las"] = las;
    if (const Status s = write_json(args.json, j); !s.ok()) return fail(s.message());
    return 0;
  }
  std::printf("%s: %s, %zu points (%zu dropped as NaN or infinite), %s\n", args.file.c_str(), format, c.size(), c.dropped,
              c.has_file_color ? "with colour" : "no colour");
  std::printf("  bbox min  %.6f %.6f %.6f\n  bbox max  %.6f %.6f %.6f\n  origin    %.6f %.6f %.6f\n", lo[0], lo[1], lo[2],
              hi[0], hi[1], hi[2], c.origin[0], c.origin[1], c.origin[2]);
  std::printf("  colour    %s\n  intensity %s\n  up        %s (--up auto)\n  --color auto colours it by %s\n",
              describe_color_channel(c).c_str(), describe_intensity_channel(c).c_str(), axis_name(c.up),
              color_mode_name(choose_color(c, ColorMode::Auto).value()));
  if (!las.is_null()) print_las(las);
  return 0;
}

}  // namespace

Run add_info(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand("info", "Describe a point-cloud file: format, points, colour, bounding box, origin");
  cmd->add_option("FILE", args->file, "Point cloud (PLY, Draco .drc, PCD, LAS or LAZ, OpenVDB .vdb)");
  add_json_option(cmd, args->json,
                  "what it holds (format, points, has_color, color, intensity, up, auto_color, bbox_min, bbox_max, origin, dropped; "
                  "las: a LAS file's version, point_format, compression, scale, offset, classes, returns, gps_time, "
                  "scan_angle, extra_fields, crs, vlrs, copc (nodes, depth, spacing, pages, nodes_per_level, center, halfsize, "
                  "or null), or null)");
  return [args] { return run_info(*args); };
}

}  // namespace px::cli
