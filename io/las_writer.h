// LAS and LAZ out: a PointCloud's columns as LAS point records (ASPRS LAS 1.2 / 1.4), written
// uncompressed or compressed by LASzip's scheme (io/laz_writer.h), without a library.
//
// Positions: each axis's integer is round((origin + offset - the file's offset) / scale), with
// the cloud's quantization where it has one (a LAS or LAZ input's scale and offset: a scan
// read by io/las.h comes back with its own integers), else a scale chosen to hold what the
// cloud resolves (the float step at its largest offset, rounded down to a power of ten) and
// the cloud's origin as offset (LasWritePlan says which). A point whose integer falls outside
// int32 is an error, nothing written.
//
// The point format is the smallest that holds what the cloud carries:
//   formats 0-3 (LAS 1.2) when every return number and count is at most 7, every class at
//   most 31, no point has the overlap flag and every scan angle is a whole degree in
//   -128..127: 0, plus 1 with GPS time, plus 2 with colour;
//   else formats 6 or 7 (LAS 1.4; 7 with colour): returns to 15, classes to 255, the four
//   class flags, scan angles in steps of 0.006 degrees (a whole-degree angle that is no
//   multiple of 0.006 degrees is rounded to one: LasWritePlan's notes say so);
//   format 8 (LAS 1.4, RGB and NIR) whenever the cloud has NIR and LasWriteOptions::nir asks
//   for it (a format 8 or 10 input, read by io/las.h, round-trips with its NIR).
// A cloud of more than 2^32 - 1 points is written as LAS 1.4 whatever its format.
//
// Each column, where the cloud has it (else 0): intensity (16-bit integers as they are; other
// values mapped linearly onto 0..65535, noted), classification, class flags, return number and
// count, scan angle, GPS time, colour (PointCloud::color16 as stored, else the 8-bit colour as
// v * 257, which io/las.h reads back as v). Not kept by the cloud, so written as 0: user data,
// point source id, scan direction and edge-of-flight-line bits, the scanner channel, NIR
// unless LasWriteOptions::nir (without it format 8 comes back as 7), extra bytes, wave packets. The header's bounds are those of the
// written integers, its counts by return those of the return numbers 1 to 15 (legacy: 1 to 5).
// VLRs: the LASzip VLR for LAZ, and those the caller passes on (LasWriteOptions::vlrs: the
// input's CRS, las_kept_vlrs).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/point_cloud.h"
#include "core/status.h"
#include "io/las.h"

namespace px {

// A VLR to write as it is (user id and description at most 16 and 32 bytes, data under 64 KiB).
struct LasVlrBytes {
  std::string user_id;
  std::uint16_t record_id = 0;
  std::string description;
  std::vector<char> data;
};

struct LasWriteOptions {
  bool compress = false;              // LAZ: LASzip's compressor 2 (items v2) for formats 0-3, 3 (items v3) for 6-7
  std::uint32_t chunk_size = 50000;   // LAZ: points a chunk
  std::vector<LasVlrBytes> vlrs;      // written after the header, in order
  std::uint16_t global_encoding = 0;  // the header's bits: bit 0, GPS time is adjusted standard time (the input's)
  bool las14 = false;                 // formats 6-7 (LAS 1.4) whatever the cloud holds (COPC's formats)
  // Format 8 (LAS 1.4: RGB and NIR; LAZ: RGBNIR14) where the cloud has NIR (PointCloud::nir)
  // for every point. Off: NIR is not written (io/copc_writer.h writes 6 and 7).
  bool nir = false;
};

// What the writer chose, for the caller to tell the user.
struct LasWritePlan {
  int format = 0;                   // point data format: 0-3 or 6-8
  int version_minor = 2;            // LAS 1.2 or 1.4
  std::size_t record_length = 0;
  Quantization quantization;        // as written
  bool chose_quantization = false;  // the cloud had none: chosen as above
  double resolution = 0;            // then, what the cloud resolves (the scale is at most this)
  std::vector<std::string> notes;   // what the records do not hold exactly, one line each
};

// The file's bytes, whole (name is used in error messages).
StatusOr<std::vector<char>> encode_las(const PointCloud& cloud, const LasWriteOptions& options, const std::string& name,
                                       LasWritePlan* plan = nullptr);

// Writes path whole or not at all (io/file_io.h's write_file_atomic); errors name path.
Status write_las(const std::string& path, const PointCloud& cloud, const LasWriteOptions& options = {},
                 LasWritePlan* plan = nullptr);

// For writers of files made of LAS records (io/copc_writer.h): the records encode_las writes,
// uncompressed and in the cloud's order, with what the header says of them.
struct LasRecords {
  LasWritePlan plan;
  std::uint64_t count = 0;                  // points: the cloud's
  std::vector<char> records;                // count x plan.record_length bytes (the caller may free them)
  std::array<std::int64_t, 3> lo{}, hi{};   // the written integers' bounds, per axis
  std::array<std::uint64_t, 15> by_return{};  // points of return number 1 to 15
};
// options.compress and chunk_size are not looked at (the caller compresses).
StatusOr<LasRecords> las_records(const PointCloud& cloud, const LasWriteOptions& options, const std::string& name);
// The public header of a file of r's records and its VLRs (options.vlrs in order, then
// laszip_vlr where not empty: it sets the point format's compression bit): all that comes
// before the point data, which starts right after. EVLRs: none (a LAS 1.4 caller that adds
// some sets the header's bytes 235 and 243).
std::vector<char> las_head(const LasRecords& r, const LasWriteOptions& options, std::span<const char> laszip_vlr);

// What a conversion keeps of a LAS or LAZ file beyond its points: the CRS VLRs (user id
// LASF_Projection: OGC WKT 2111 and 2112, GeoTIFF keys 34735, doubles 34736 and ASCII 34737)
// and the header's GPS-time bit. file is the whole file, info its read_las_header; VLRs over
// 65,535 bytes (EVLRs) are not kept.
struct LasKept {
  std::vector<LasVlrBytes> vlrs;
  std::uint16_t global_encoding = 0;
};
LasKept las_kept_vlrs(std::span<const char> file, const LasHeaderInfo& info);

}  // namespace px
