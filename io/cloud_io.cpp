#include "io/cloud_io.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string_view>

#include "io/copc.h"
#include "io/draco.h"
#include "io/file_io.h"
#include "io/las.h"
#include "io/las_writer.h"
#include "io/pcd.h"
#include "io/ply.h"
#include "io/vdb.h"

namespace px {
namespace {

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

// The format table: each format's name and file extension (lower case).
struct FormatEntry {
  CloudFormat format;
  const char* name;
  const char* extension;
};
constexpr FormatEntry kFormats[] = {{CloudFormat::Ply, "ply", ".ply"},
                                    {CloudFormat::Draco, "draco", ".drc"},
                                    {CloudFormat::Pcd, "pcd", ".pcd"},
                                    {CloudFormat::Las, "las", ".las"},
                                    {CloudFormat::Las, "las", ".laz"},
                                    {CloudFormat::Vdb, "vdb", ".vdb"}};

bool starts_with(std::span<const char> head, std::string_view magic) {
  return head.size() >= magic.size() && std::memcmp(head.data(), magic.data(), magic.size()) == 0;
}

// Every node of a COPC file through its hierarchy (io/copc.h: its pages checked), in file
// order: the points the LAZ reader reads.
StatusOr<PointCloud> read_copc(std::span<const char> bytes, const std::string& path) {
  PX_ASSIGN_OR_RETURN(CopcReader copc, CopcReader::open(bytes, path));
  PX_ASSIGN_OR_RETURN(const std::vector<CopcNode> nodes, copc.nodes());
  return copc.read(nodes);
}

}  // namespace

const char* format_name(CloudFormat f) {
  for (const FormatEntry& e : kFormats)
    if (e.format == f) return e.name;
  return "?";
}

std::optional<CloudFormat> format_from_extension(const std::string& path) {
  const std::string ext = lower_extension(path);
  for (const FormatEntry& e : kFormats)
    if (ext == e.extension) return e.format;
  return std::nullopt;
}

std::string cloud_extensions() {
  std::string s;
  for (const FormatEntry& e : kFormats) s += (s.empty() ? "" : ", ") + std::string(e.extension);
  return s;
}

StatusOr<CloudFormat> detect_format(std::span<const char> head, const std::string& name) {
  if (starts_with(head, "ply")) return CloudFormat::Ply;
  if (starts_with(head, "DRACO")) return CloudFormat::Draco;
  if (starts_with(head, "LASF")) return CloudFormat::Las;
  // OpenVDB's magic, 0x56444220 as a little-endian 64-bit integer.
  if (starts_with(head, std::string_view(" BDV\0\0\0\0", 8))) return CloudFormat::Vdb;
  if (const std::optional<CloudFormat> f = format_from_extension(name)) return *f;
  // PCD has no fixed magic: a comment line or its first header keyword.
  if (starts_with(head, "# .PCD") || starts_with(head, "VERSION") || starts_with(head, "FIELDS"))
    return CloudFormat::Pcd;
  return Status::error(name + ": not a point-cloud format parallax reads (PLY, Draco .drc, PCD, LAS or LAZ, OpenVDB .vdb)");
}

InputFile::InputFile() = default;
InputFile::InputFile(InputFile&&) noexcept = default;
InputFile::~InputFile() = default;

StatusOr<InputFile> InputFile::open(const std::string& path) {
  InputFile f;
  f.name_ = path;
  if (is_http_url(path)) {
    PX_ASSIGN_OR_RETURN(f.remote_, HttpFile::open(path));
    PX_RETURN_IF_ERROR(f.remote_->fetch(ByteRange{0, f.remote_->size()}));
  } else {
    PX_ASSIGN_OR_RETURN(MappedFile mapped, MappedFile::open(path));
    f.local_.emplace(std::move(mapped));
  }
  return f;
}

std::span<const char> InputFile::bytes() const { return remote_ ? remote_->bytes() : local_->bytes(); }

void InputFile::release_before(std::size_t offset) {
  if (local_) local_->release_before(offset);
}

Status InputFile::intact() const { return local_ ? local_->intact() : ok_status(); }

StatusOr<LoadedCloud> read_cloud(const std::string& path, const Progress& points_read) {
  // Mapped, not read: the readers pass through the bytes once, and peak memory stays the cloud's.
  PX_ASSIGN_OR_RETURN(InputFile file, InputFile::open(path));
  return read_cloud(file, points_read);
}

namespace {

// The reader of the bytes' format, on them.
StatusOr<LoadedCloud> read_bytes(InputFile& file, const Progress& points_read) {
  const std::span<const char> bytes = file.bytes();
  const std::string& path = file.name();
  PX_ASSIGN_OR_RETURN(CloudFormat format, detect_format(bytes, path));
  LoadedCloud out;
  out.format = format;
  switch (format) {
    case CloudFormat::Ply: {
      PX_ASSIGN_OR_RETURN(out.cloud, parse_ply(bytes, path, [&](std::size_t offset) { file.release_before(offset); }, points_read));
      break;
    }
    case CloudFormat::Draco: { PX_ASSIGN_OR_RETURN(out.cloud, parse_draco(bytes, path)); break; }
    case CloudFormat::Pcd: { PX_ASSIGN_OR_RETURN(out.cloud, parse_pcd(bytes, path)); break; }
    case CloudFormat::Las: { PX_ASSIGN_OR_RETURN(out.cloud, is_copc(bytes) ? read_copc(bytes, path) : parse_las(bytes, path)); break; }
    case CloudFormat::Vdb: { PX_ASSIGN_OR_RETURN(out.cloud, parse_vdb(bytes, path)); break; }
  }
  return out;
}

}  // namespace

StatusOr<LoadedCloud> read_cloud(InputFile& file, const Progress& points_read) {
  StatusOr<LoadedCloud> read = read_bytes(file, points_read);
  PX_RETURN_IF_ERROR(file.intact());  // before the reader's own words: they may be about the zeros past a cut
  return read;
}

Status write_cloud(const std::string& path, const PointCloud& cloud, const WriteOptions& options) {
  const std::string ext = lower_extension(path);
  if (ext == ".ply") return write_ply(path, cloud);
  if (ext == ".drc") return write_draco(path, cloud, options.quant_bits);
  if (ext == ".vdb") return write_vdb(path, cloud);
  if (ext == ".las" || ext == ".laz") {
    LasWriteOptions las;
    las.compress = ext == ".laz";
    las.nir = true;  // (format 8 where the cloud has NIR)
    return write_las(path, cloud, las);
  }
  return Status::error(path + ": cannot write this format (use .ply, .drc, .vdb, .las or .laz)");
}

}  // namespace px
