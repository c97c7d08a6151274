// parallax convert: one point-cloud file to another format, by the output's extension.
#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "io/cloud_io.h"
#include "io/copc_writer.h"
#include "io/file_io.h"
#include "io/las.h"
#include "io/las_writer.h"
#include "io/ply.h"
#include "commands.h"

namespace px::cli {
namespace {

struct ConvertArgs {
  std::string in, out;
  int quant_bits = WriteOptions{}.quant_bits;
  bool copc = false;
  bool quiet = false;
};

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (std::filesystem::equivalent(a, b, ec)) return true;  // both exist: hard links, ./x and x, ...
  return std::filesystem::weakly_canonical(a, ec) == std::filesystem::weakly_canonical(b, ec);
}

// Draco stores positions as float32, quantised to quant_bits over the cloud's largest extent
// (libdraco's step: extent / (2^bits - 1), half of it at worst): one line on stderr (with
// --quiet too) where that moves points by more than half the input's resolution
// (position_precision: nearly always), with the error the file has.
void draco_precision_note(const ConvertArgs& args, const PointCloud& cloud) {
  if (cloud.size() == 0) return;
  const PositionPrecision p = position_precision(cloud);
  const auto e = bounds(cloud).extent();
  const double extent = std::max({double(e[0]), double(e[1]), double(e[2])});
  const double quantisation = 0.5 * extent / double((std::uint64_t(1) << args.quant_bits) - 1);
  const double error = quantisation + p.float32_error;
  if (error <= 0.5 * p.resolution) return;
  std::fprintf(stderr,
               "parallax convert: %s: Draco moves points by up to %.3g (the input's units; %d-bit positions: %.3g, float32 "
               "at these coordinates: %.3g) where the input resolves %.3g; --quant-bits sets the bits, a .ply keeps them\n",
               args.out.c_str(), error, args.quant_bits, quantisation, p.float32_error, p.resolution);
}

// LAS and LAZ out (io/las_writer.h): a LAS input's CRS VLRs and GPS-time kind are kept; what
// the writer chose or could not hold exactly is said on stderr (with --quiet too), a line each.
StatusOr<LasKept> kept_of(const ConvertArgs& args, const LoadedCloud& loaded) {
  if (loaded.format != CloudFormat::Las) return LasKept{};
  PX_ASSIGN_OR_RETURN(const MappedFile file, MappedFile::open(args.in));
  StatusOr<LasHeaderInfo> info = read_las_header(file.bytes(), args.in);
  PX_RETURN_IF_ERROR(file.intact());
  PX_RETURN_IF_ERROR(info.status());
  LasKept kept = las_kept_vlrs(file.bytes(), info.value());
  PX_RETURN_IF_ERROR(file.intact());
  return kept;
}

Status write_las_out(const ConvertArgs& args, const LoadedCloud& loaded, const std::string& ext, LasWritePlan& plan) {
  LasWriteOptions options;
  options.compress = ext == ".laz";
  options.nir = true;  // a format 8 or 10 input's NIR kept: format 8
  PX_ASSIGN_OR_RETURN(LasKept kept, kept_of(args, loaded));
  options.vlrs = std::move(kept.vlrs);
  options.global_encoding = kept.global_encoding;
  return write_las(args.out, loaded.cloud, options, &plan);
}

// COPC out (io/copc_writer.h): the same records, kept VLRs and notes as LAZ, as an octree.
Status write_copc_out(const ConvertArgs& args, const LoadedCloud& loaded, CopcWritePlan& plan) {
  CopcWriteOptions options;
  PX_ASSIGN_OR_RETURN(LasKept kept, kept_of(args, loaded));
  options.vlrs = std::move(kept.vlrs);
  options.global_encoding = kept.global_encoding;
  return write_copc(args.out, loaded.cloud, options, &plan);
}

bool ends_with_copc(const std::string& path) {
  std::string name = std::filesystem::path(path).filename().string();
  for (char& c : name) c = char(std::tolower(static_cast<unsigned char>(c)));
  return name.size() > 9 && name.compare(name.size() - 9, 9, ".copc.laz") == 0;
}

void las_notes(const ConvertArgs& args, const LasWritePlan& plan) {
  if (plan.chose_quantization) {
    const Quantization& q = plan.quantization;
    std::fprintf(stderr,
                 "parallax convert: %s: the input has no LAS scale and offset: positions written at scale %g (it resolves %.3g), "
                 "offset %.17g %.17g %.17g (its first point)\n",
                 args.out.c_str(), q.scale[0], plan.resolution, q.offset[0], q.offset[1], q.offset[2]);
  }
  for (const std::string& note : plan.notes) std::fprintf(stderr, "parallax convert: %s: %s\n", args.out.c_str(), note.c_str());
}

int run_convert(const ConvertArgs& args) {
  // Everything that does not need the input is checked before reading it.
  const std::string ext = lower_extension(args.out);
  const bool las = ext == ".las" || ext == ".laz";
  if (ext != ".ply" && ext != ".drc" && ext != ".vdb" && !las)
    return fail(args.out + ": cannot write this format (use .ply, .drc, .vdb, .las, .laz or .copc.laz)");
  if (args.copc && ext != ".laz") return fail("--copc: " + args.out + " is not a .laz file (COPC is LAZ: name it .copc.laz)");
  const bool copc = args.copc || ends_with_copc(args.out);
  if (args.quant_bits < 1 || args.quant_bits > 30)
    return fail("--quant-bits " + std::to_string(args.quant_bits) + ": must be 1..30");
  if (same_file(args.in, args.out)) return fail(args.out + ": is the input file; write to another path");

  StatusOr<LoadedCloud> loaded = read_cloud(args.in);
  if (!loaded.ok()) return fail(loaded.status().message());
  const PointCloud& cloud = loaded.value().cloud;
  LasWritePlan plan;
  CopcWritePlan copc_plan;
  if (copc) {
    if (Status s = write_copc_out(args, loaded.value(), copc_plan); !s.ok()) return fail(s.message());
    plan = copc_plan.las;
  } else if (las) {
    if (Status s = write_las_out(args, loaded.value(), ext, plan); !s.ok()) return fail(s.message());
  } else {
    WriteOptions options;
    options.quant_bits = args.quant_bits;
    if (Status s = write_cloud(args.out, cloud, options); !s.ok()) return fail(s.message());
  }

  if (!args.quiet) {
    std::error_code ec;
    const auto bytes = std::uintmax_t(std::filesystem::file_size(args.out, ec));
    std::string detail;
    if (cloud.dropped) detail = " (" + std::to_string(cloud.dropped) + " with NaN/inf dropped)";
    if (ext == ".drc") {
      char buf[96];
      std::snprintf(buf, sizeof buf, ", %.2f bits per point at %d-bit positions", 8.0 * double(bytes) / double(cloud.size()),
                    args.quant_bits);
      detail += buf;
    }
    if (las) detail += ", LAS 1." + std::to_string(plan.version_minor) + " point format " + std::to_string(plan.format);
    if (copc)
      detail += ", COPC: " + std::to_string(copc_plan.nodes) + " nodes to level " + std::to_string(copc_plan.depth) +
                " (the largest " + std::to_string(copc_plan.largest_node) + " points)";
    std::printf("parallax convert: %s (%s) -> %s: %zu points, %ju bytes%s\n", args.in.c_str(),
                format_name(loaded.value().format), args.out.c_str(), cloud.size(), bytes, detail.c_str());
    std::fflush(stdout);  // the summary before the note below, where both go to one terminal
  }
  // PLY, .vdb and LAS keep what the input resolves (ply.h: doubles where float32 cannot hold the
  // coordinates; .vdb: the origin in the transform, in double); Draco cannot, and says so.
  if (ext == ".drc") draco_precision_note(args, cloud);
  if (las) las_notes(args, plan);
  // NIR (a format 8 or 10 input's) is kept by LAS and LAZ out only, as point format 8.
  if (!cloud.nir.empty() && (copc || !las))
    std::fprintf(stderr, "parallax convert: %s: the input's NIR is not written (%s); .las and .laz keep it (point format 8)\n",
                 args.out.c_str(), copc ? "COPC out writes point formats 6 and 7" : "the format has no NIR");
  return 0;
}

}  // namespace

Run add_convert(CLI::App& app) {
  auto args = std::make_shared<ConvertArgs>();
  CLI::App* cmd = app.add_subcommand("convert", "Convert a point cloud to another format, chosen by OUT's extension");
  cmd->add_option("IN", args->in, "Point cloud to read (PLY, Draco .drc, PCD, LAS or LAZ, OpenVDB .vdb)")->required();
  cmd->add_option("OUT", args->out, "File to write: .ply (binary little-endian; double coordinates where float32 cannot hold the input's, as for a georeferenced scan), .drc (Draco, sequential, keeps order), .vdb "
                  "(an OpenVDB PointDataGrid, as Houdini reads them; points in voxel order), .las or .laz (LAS 1.2 point format 0-3, "
                  "or 1.4 format 6-7 where classes, returns or angles need it; a LAS input's scale, offset and CRS kept; .laz "
                  "compressed as LASzip does), .copc.laz (COPC 1.0: LAZ 1.4 format 6-7 as an octree of nodes, one LAZ chunk "
                  "each, with its hierarchy)")
      ->required();
  cmd->add_option("--quant-bits", args->quant_bits,
                  "Draco position quantization, 1..30 bits over the largest extent (default 14; "
                  "above 24 bits libdraco's encoder needs seconds and GBs)");
  cmd->add_flag("--copc", args->copc, "Write OUT (a .laz) as COPC, whatever its name (a name ending in .copc.laz is COPC without it)");
  cmd->add_flag("--quiet", args->quiet, "No summary line");
  return [args] { return run_convert(*args); };
}

}  // namespace px::cli
