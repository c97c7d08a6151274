// parallax info: what a point-cloud file holds, without rendering it.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <utility>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "io/cloud_io.h"
#include "io/copc.h"
#include "io/file_io.h"
#include "io/las.h"
#include "progress_line.h"
#include "scene/color.h"

namespace px::cli {
namespace {

// What info says of the points, counted a cloud at a time: the whole file in one, or a COPC
// file's nodes a batch at a time (so that a file of any size costs one batch's memory), the
// same figures either way.
struct PointStats {
  std::size_t points = 0, dropped = 0;
  bool has_file_color = false;
  Axis up = Axis::Z;
  std::array<double, 3> origin{};  // the first cloud's; the bounds are origin + its offsets
  std::array<double, 3> lo{}, hi{};
  // The colour and intensity columns: present in every cloud, and whether a point differs
  // from the first one's.
  bool color = true, color_varies = false, intensity = true, intensity_varies = false;
  Rgba8 color0 = 0;
  float intensity0 = 0.0f, intensity_lo = 0.0f, intensity_hi = 0.0f;
  std::size_t classes[256] = {};
  std::size_t by_number[16] = {}, kinds[5] = {};
  std::optional<std::pair<double, double>> gps_time;
  std::optional<std::pair<float, float>> scan_angle;

  void add(const PointCloud& c) {
    const bool first = points == 0;
    if (first) {
      origin = c.origin, has_file_color = c.has_file_color, up = c.up;
      lo.fill(std::numeric_limits<double>::infinity()), hi.fill(-std::numeric_limits<double>::infinity());
    }
    dropped += c.dropped;
    if (c.size() == 0) return;
    const Bounds b = bounds(c);
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], c.origin[k] + double(b.min[k]));
      hi[k] = std::max(hi[k], c.origin[k] + double(b.max[k]));
    }
    color = color && c.color.size() == c.size();
    if (color) {
      if (first) color0 = c.color[0];
      for (std::size_t i = 0; i < c.size() && !color_varies; ++i)
        color_varies = (c.color[i] & 0x00FFFFFFu) != (color0 & 0x00FFFFFFu);
    }
    intensity = intensity && c.intensity.size() == c.size();
    if (intensity) {
      if (first) intensity0 = intensity_lo = intensity_hi = c.intensity[0];
      for (const float v : c.intensity) {
        intensity_varies = intensity_varies || v != intensity0;
        intensity_lo = std::min(intensity_lo, v), intensity_hi = std::max(intensity_hi, v);
      }
    }
    for (const std::uint8_t k : c.classification) ++classes[k];
    for (std::size_t i = 0; i < c.return_number.size(); ++i) {
      ++by_number[c.return_number[i] & 15];
      ++kinds[int(return_kind(c.return_number[i], c.return_count[i]))];
    }
    if (!c.gps_time.empty()) {
      const auto [l, h] = std::minmax_element(c.gps_time.begin(), c.gps_time.end());
      gps_time = gps_time ? std::pair(std::min(gps_time->first, *l), std::max(gps_time->second, *h)) : std::pair(*l, *h);
    }
    if (!c.scan_angle.empty()) {
      const auto [l, h] = std::minmax_element(c.scan_angle.begin(), c.scan_angle.end());
      scan_angle = scan_angle ? std::pair(std::min(scan_angle->first, *l), std::max(scan_angle->second, *h)) : std::pair(*l, *h);
    }
    points += c.size();
  }

  // A cloud of one or two points whose colour and intensity columns are what scene/color.h
  // would find in all of them (the same channel, the same first value and range), for its
  // descriptions and the colour auto chooses.
  PointCloud channels() const {
    PointCloud c;
    const std::size_t n = std::min<std::size_t>(points, 2);
    for (std::size_t i = 0; i < n; ++i) c.push(0.0f, 0.0f, 0.0f);
    if (color && n) c.color = {color0, color_varies ? (color0 ^ 1u) : color0};
    if (intensity && n)
      c.intensity = {intensity_varies ? intensity_lo : intensity0, intensity_varies ? intensity_hi : intensity0};
    c.color.resize(color ? n : 0), c.intensity.resize(intensity ? n : 0);
    return c;
  }
};

// What a LAS user looks at (LAS only): the header's facts and VLRs, with the classes, returns,
// GPS times and scan angles counted from the points read.
nlohmann::json las_json(const LasHeaderInfo& h, const PointStats& c) {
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
  nlohmann::json classes = nlohmann::json::array();
  for (int k = 0; k < 256; ++k)
    if (c.classes[k]) classes.push_back({{"class", k}, {"name", las_class_name(k)}, {"points", c.classes[k]}});
  j["classes"] = classes;
  const auto& kinds = c.kinds;
  nlohmann::json numbers = nlohmann::json::object();
  for (int r = 0; r < 16; ++r)
    if (c.by_number[r]) numbers[std::to_string(r)] = c.by_number[r];
  j["returns"] = {{"by_number", numbers},
                  {"single", kinds[int(ReturnKind::Single)]},
                  {"first", kinds[int(ReturnKind::First)]},
                  {"intermediate", kinds[int(ReturnKind::Intermediate)]},
                  {"last", kinds[int(ReturnKind::Last)]},
                  {"unset", kinds[int(ReturnKind::Unset)]}};
  j["gps_time"] = nullptr;
  if (c.gps_time) j["gps_time"] = {{"min", c.gps_time->first}, {"max", c.gps_time->second}};
  j["scan_angle"] = nullptr;
  if (c.scan_angle) j["scan_angle"] = {{"min", c.scan_angle->first}, {"max", c.scan_angle->second}};
  j["extra_bytes"] = h.extra_bytes;
  nlohmann::json extra = nlohmann::json::array();
  for (const LasExtraField& f : h.extra)
    extra.push_back({{"name", f.name}, {"data_type", f.data_type}, {"bytes", f.bytes}, {"description", f.description}});
  j["extra_fields"] = extra;
  j["crs"] = h.crs.empty() ? nlohmann::json(nullptr) : nlohmann::json(h.crs);
  nlohmann::json vlrs = nlohmann::json::array();
  for (const LasVlr& v : h.vlrs)
    vlrs.push_back({{"user_id", v.user_id},
                    {"record_id", v.record_id},
                    {"description", v.description},
                    {"bytes", v.data_bytes},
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
  std::printf("  software  %s (system: %s)\n", j["software"].get<std::string>().c_str(),
              j["system_id"].get<std::string>().c_str());
  const auto& s = j["scale"];
  const auto& o = j["offset"];
  std::printf("  scale     %g %g %g\n  offset    %.6f %.6f %.6f\n", s[0].get<double>(), s[1].get<double>(), s[2].get<double>(),
              o[0].get<double>(), o[1].get<double>(), o[2].get<double>());
  std::printf("  classes  ");
  for (const auto& k : j["classes"])
    std::printf(" %d %s: %zu;", k["class"].get<int>(), k["name"].get<std::string>().c_str(), k["points"].get<std::size_t>());
  std::printf("\n");
  const auto& r = j["returns"];
  std::printf("  returns   single %zu, first %zu, intermediate %zu, last %zu, unset %zu; by number:",
              r["single"].get<std::size_t>(), r["first"].get<std::size_t>(), r["intermediate"].get<std::size_t>(),
              r["last"].get<std::size_t>(), r["unset"].get<std::size_t>());
  for (const auto& [n, count] : r["by_number"].items()) std::printf(" %s: %zu", n.c_str(), count.get<std::size_t>());
  std::printf("\n");
  if (!j["gps_time"].is_null())
    std::printf("  gps time  %.6f .. %.6f\n", j["gps_time"]["min"].get<double>(), j["gps_time"]["max"].get<double>());
  if (!j["scan_angle"].is_null())
    std::printf("  scan angle %g .. %g degrees\n", j["scan_angle"]["min"].get<double>(), j["scan_angle"]["max"].get<double>());
  if (!j["extra_fields"].empty()) {
    std::printf("  extra bytes");
    for (const auto& f : j["extra_fields"])
      std::printf(" %s (type %d, %zu bytes);", f["name"].get<std::string>().c_str(), f["data_type"].get<int>(),
                  f["bytes"].get<std::size_t>());
    std::printf("\n");
  }
  if (const auto& k = j.value("copc", nlohmann::json()); !k.is_null())
    std::printf("  copc      %zu nodes in %zu hierarchy pages, levels 0..%zu, spacing %g (root) .. %g, cube %g edge\n",
                k["nodes"].get<std::size_t>(), k["pages"].get<std::size_t>(), k["depth"].get<std::size_t>(),
                k["spacing"].get<double>(), std::ldexp(k["spacing"].get<double>(), -k["depth"].get<int>()),
                2 * k["halfsize"].get<double>());
  std::printf("  crs       %s\n", j["crs"].is_null() ? "none" : j["crs"].get<std::string>().c_str());
  std::printf("  vlrs     ");
  for (const auto& v : j["vlrs"])
    std::printf(" %s %d%s;", v["user_id"].get<std::string>().c_str(), v["record_id"].get<int>(),
                v["extended"].get<bool>() ? " (EVLR)" : "");
  std::printf("\n");
}

struct InfoArgs {
  std::string file;
  JsonOut json;
};

// A COPC file's points, its nodes a batch of about this many points at a time (a node larger
// than that a batch of its own). PARALLAX_INFO_BATCH_POINTS sets it, for the tests that check
// that any batching counts the same.
constexpr std::size_t kInfoBatchPoints = std::size_t(1) << 22;

StatusOr<std::size_t> info_batch_points() {
  const char* v = std::getenv("PARALLAX_INFO_BATCH_POINTS");
  if (!v || !*v) return kInfoBatchPoints;
  char* end = nullptr;
  const unsigned long long n = std::strtoull(v, &end, 10);
  if (*end || n == 0 || v[0] == '-')
    return Status::error(std::string("PARALLAX_INFO_BATCH_POINTS: '") + v + "' is not a positive number of points");
  return std::size_t(n);
}

// The points of a COPC file counted node batch by node batch, in file order, each batch read
// in the first one's origin: the figures of the whole file read at once, in one batch's memory.
// Returns what info says of its hierarchy (las.copc), from the same reading.
StatusOr<nlohmann::json> count_copc(InputFile& input, const std::string& name, PointStats& stats) {
  PX_ASSIGN_OR_RETURN(const std::size_t batch_points, info_batch_points());
  PX_ASSIGN_OR_RETURN(CopcReader copc, CopcReader::open(input.bytes(), name));
  PX_ASSIGN_OR_RETURN(const std::vector<CopcNode> nodes, copc.nodes());
  std::size_t total = 0;
  for (const CopcNode& n : nodes) total += n.points;
  // The first byte any node from i on needs: the pages before it go back to the kernel once
  // the nodes before i are counted, so that the file's pages do not add up either.
  std::vector<std::uint64_t> needed(nodes.size() + 1, std::numeric_limits<std::uint64_t>::max());
  for (std::size_t i = nodes.size(); i-- > 0;) needed[i] = std::min(needed[i + 1], nodes[i].offset);
  ProgressLine progress(true);
  for (std::size_t i = 0; i < nodes.size();) {
    std::size_t j = i, batch = 0;
    while (j < nodes.size() && (j == i || batch + nodes[j].points <= batch_points)) batch += nodes[j++].points;
    PX_ASSIGN_OR_RETURN(const PointCloud c,
                        copc.read(std::span(nodes).subspan(i, j - i), stats.points ? &stats.origin : nullptr));
    stats.add(c);
    progress("reading " + name, stats.points, total);
    if (j < nodes.size()) input.release_before(std::size_t(needed[j]));
    i = j;
  }
  std::vector<std::size_t> per_level(copc.deepest_level() + 1, 0);
  for (const CopcNode& n : nodes) ++per_level[std::size_t(n.key.level)];
  const CopcInfo& info = copc.info();
  return nlohmann::json{{"nodes", nodes.size()}, {"depth", copc.deepest_level()},   {"spacing", info.spacing},
                        {"pages", copc.pages_read()}, {"nodes_per_level", per_level}, {"center", info.center},
                        {"halfsize", info.halfsize}};
}

int run_info(InfoArgs args) {
  // The old spelling, info --json FILE: the file, printed.
  if (args.file.empty() && args.json.wanted() && !args.json.to_stdout()) args.file = std::exchange(args.json.path, std::string());
  if (args.file.empty()) return fail("info: FILE, the point cloud to describe, is required");
  StatusOr<InputFile> input = InputFile::open(args.file);  // local or remote: opened (fetched) once
  if (!input.ok()) return fail(input.status().message());
  PointStats stats;
  CloudFormat cloud_format = CloudFormat::Las;
  const bool is_copc_file = is_copc(input.value().bytes());
  nlohmann::json copc_facts = nullptr;
  if (is_copc_file) {
    StatusOr<nlohmann::json> counted = count_copc(input.value(), args.file, stats);
    if (!counted.ok()) {
      const Status whole = input.value().intact();  // before the reader's words, as read_cloud does
      return fail(whole.ok() ? counted.status().message() : whole.message());
    }
    copc_facts = std::move(counted).value();
  } else {
    StatusOr<LoadedCloud> loaded = read_cloud(input.value());
    if (!loaded.ok()) return fail(loaded.status().message());
    stats.add(loaded.value().cloud);
    cloud_format = loaded.value().format;
  }
  const char* format = format_name(cloud_format);
  // The header and VLRs, read again (mapped: nothing copied); the file checked whole after.
  const auto las_of = [&]() -> StatusOr<nlohmann::json> {
    if (cloud_format != CloudFormat::Las) return nlohmann::json(nullptr);
    PX_ASSIGN_OR_RETURN(const LasHeaderInfo header, read_las_header(input.value().bytes(), args.file));
    nlohmann::json las = las_json(header, stats);
    las["copc"] = copc_facts;
    return las;
  };
  StatusOr<nlohmann::json> las_read = las_of();
  if (const Status whole = input.value().intact(); !whole.ok()) return fail(whole.message());
  if (!las_read.ok()) return fail(las_read.status().message());
  const nlohmann::json las = std::move(las_read).value();
  // The bounding box in the file's own coordinates: origin + offsets, in double.
  const std::array<double, 3>& lo = stats.lo;
  const std::array<double, 3>& hi = stats.hi;
  const PointCloud channels = stats.channels();
  const std::string color = describe_color_channel(channels), intensity = describe_intensity_channel(channels);
  const char* auto_color = color_mode_name(choose_color(channels, ColorMode::Auto).value());
  if (args.json.wanted()) {
    nlohmann::json j;
    j["file"] = args.file;
    j["format"] = format;
    j["points"] = stats.points;
    j["dropped"] = stats.dropped;
    j["has_color"] = stats.has_file_color;
    j["color"] = color;
    j["intensity"] = intensity;
    j["up"] = axis_name(stats.up);
    j["auto_color"] = auto_color;
    j["bbox_min"] = lo;
    j["bbox_max"] = hi;
    j["origin"] = stats.origin;
    j["las"] = las;
    if (const Status s = write_json(args.json, j); !s.ok()) return fail(s.message());
    return 0;
  }
  std::printf("%s: %s, %zu points (%zu dropped as NaN or infinite), %s\n", args.file.c_str(), format, stats.points, stats.dropped,
              stats.has_file_color ? "with colour" : "no colour");
  std::printf("  bbox min  %.6f %.6f %.6f\n  bbox max  %.6f %.6f %.6f\n  origin    %.6f %.6f %.6f\n", lo[0], lo[1], lo[2], hi[0],
              hi[1], hi[2], stats.origin[0], stats.origin[1], stats.origin[2]);
  std::printf("  colour    %s\n  intensity %s\n  up        %s (--up auto)\n  --color auto colours it by %s\n", color.c_str(),
              intensity.c_str(), axis_name(stats.up), auto_color);
  if (!las.is_null()) print_las(las);
  return 0;
}

}  // namespace

Run add_info(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand("info", "Describe a point-cloud file: format, points, colour, bounding box, origin");
  cmd->add_option("FILE", args->file, "Point cloud (PLY, Draco .drc, PCD, LAS or LAZ, OpenVDB .vdb)");
  add_json_option(
      cmd, args->json,
      "what it holds (format, points, has_color, color, intensity, up, auto_color, bbox_min, bbox_max, origin, dropped; "
      "las: a LAS file's version, point_format, compression, scale, offset, classes, returns, gps_time, "
      "scan_angle, extra_fields, crs, vlrs, copc (nodes, depth, spacing, pages, nodes_per_level, center, halfsize, "
      "or null), or null)");
  return [args] { return run_info(*args); };
}

}  // namespace px::cli
