// parallax convert: one point-cloud file to another format, by the output's extension.
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <string>

#include "io/cloud_io.h"
#include "commands.h"

namespace px::cli {
namespace {

struct ConvertArgs {
  std::string in, out;
  int quant_bits = WriteOptions{}.quant_bits;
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

int run_convert(const ConvertArgs& args) {
  // Everything that does not need the input is checked before reading it.
  const std::string ext = lower_extension(args.out);
  if (ext != ".ply" && ext != ".drc" && ext != ".vdb")
    return fail(args.out + ": cannot write this format (use .ply, .drc or .vdb)");
  if (args.quant_bits < 1 || args.quant_bits > 30)
    return fail("--quant-bits " + std::to_string(args.quant_bits) + ": must be 1..30");
  if (same_file(args.in, args.out)) return fail(args.out + ": is the input file; write to another path");

  StatusOr<LoadedCloud> loaded = read_cloud(args.in);
  if (!loaded.ok()) return fail(loaded.status().message());
  const PointCloud& cloud = loaded.value().cloud;
  WriteOptions options;
  options.quant_bits = args.quant_bits;
  if (Status s = write_cloud(args.out, cloud, options); !s.ok()) return fail(s.message());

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
    std::printf("parallax convert: %s (%s) -> %s: %zu points, %ju bytes%s\n", args.in.c_str(),
                format_name(loaded.value().format), args.out.c_str(), cloud.size(), bytes, detail.c_str());
  }
  return 0;
}

}  // namespace

Run add_convert(CLI::App& app) {
  auto args = std::make_shared<ConvertArgs>();
  CLI::App* cmd = app.add_subcommand("convert", "Convert a point cloud to another format, chosen by OUT's extension");
  cmd->add_option("IN", args->in, "Point cloud to read (PLY, Draco .drc, PCD, LAS, OpenVDB .vdb)")->required();
  cmd->add_option("OUT", args->out, "File to write: .ply (binary little-endian), .drc (Draco, sequential, keeps order) or .vdb "
                  "(an OpenVDB PointDataGrid, as Houdini reads them; points in voxel order)")
      ->required();
  cmd->add_option("--quant-bits", args->quant_bits,
                  "Draco position quantization, 1..30 bits over the largest extent (default 14; "
                  "above 24 bits libdraco's encoder needs seconds and GBs)");
  cmd->add_flag("--quiet", args->quiet, "No summary line");
  return [args] { return run_convert(*args); };
}

}  // namespace px::cli
