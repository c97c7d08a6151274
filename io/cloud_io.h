// Reading and writing point clouds in any supported format, chosen by the file's first
// bytes (its magic), else by its extension. Each format's own reader (ply.h, ...) can be
// called directly; this is what the commands use.
#pragma once

#include <memory>
#include <optional>
#include <span>
#include <string>

#include "core/point_cloud.h"
#include "core/progress.h"
#include "core/status.h"
#include "io/file_io.h"
#include "io/http_file.h"

namespace px {

enum class CloudFormat { Ply, Draco, Pcd, Las, Vdb };
const char* format_name(CloudFormat f);  // "ply", "draco", "pcd", "las", "vdb"
// The format a file name's extension names (any case: .ply, .drc, .pcd, .las, .laz, .vdb), if any.
std::optional<CloudFormat> format_from_extension(const std::string& path);
std::string cloud_extensions();  // ".ply, .drc, .pcd, .las, .laz, .vdb"

// The format of bytes (magic first, then the name's extension); an error names the file.
StatusOr<CloudFormat> detect_format(std::span<const char> head, const std::string& name);

struct LoadedCloud {
  CloudFormat format = CloudFormat::Ply;
  PointCloud cloud;
};

// A point-cloud file's bytes for its reader: a local file mapped (file_io.h's MappedFile), or a
// remote one (http://, https://) fetched whole by range requests (http_file.h).
class InputFile {
 public:
  static StatusOr<InputFile> open(const std::string& path);
  InputFile(InputFile&&) noexcept;
  ~InputFile();
  const std::string& name() const { return name_; }
  std::span<const char> bytes() const;
  // The reader is done with the bytes before offset (a local file's pages go back to the kernel).
  void release_before(std::size_t offset);
  // Whether the bytes read are still the file's as opened (a local file: MappedFile::intact;
  // a remote one's bytes are ours, fetched).
  Status intact() const;

 private:
  InputFile();
  std::string name_;
  std::optional<MappedFile> local_;
  std::unique_ptr<HttpFile> remote_;
};

// points_read: told now and then how many points have been read (PLY; the other formats
// say nothing). A local file cut short or changed while it is read is that error
// (MappedFile::intact), whatever the reader made of it.
StatusOr<LoadedCloud> read_cloud(const std::string& path, const Progress& points_read = {});
StatusOr<LoadedCloud> read_cloud(InputFile& file, const Progress& points_read = {});

struct WriteOptions {
  int quant_bits = 14;  // Draco position quantization, 1..30 (ignored for PLY and VDB)
};
// Writes by the extension of path: .ply (binary little-endian), .drc (Draco point cloud),
// .vdb (an OpenVDB PointDataGrid: point order becomes voxel order, io/vdb.h), .las or .laz
// (io/las_writer.h, no VLRs carried over: `convert` passes the input's CRS on).
Status write_cloud(const std::string& path, const PointCloud& cloud, const WriteOptions& options = {});

}  // namespace px
