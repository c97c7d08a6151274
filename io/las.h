// LAS point clouds (ASPRS LAS 1.0 to 1.4, point data formats 0 to 10), read without a library.
//
// Coordinates are the file's int32 X, Y, Z times the header's scale plus its offset, in
// double precision, stored as float offsets from the first point (the origin), rounded
// once: a georeferenced survey keeps its millimetres; the scale and offset are kept as the
// cloud's quantization. Records longer than the format's minimum (extra bytes) are accepted
// and the extra bytes skipped; so are formats 4, 5, 9 and 10's wave packet descriptors (the
// waveforms themselves are not read). Colour: formats 2, 3, 5, 7, 8 and 10 carry RGB, kept as
// stored in PointCloud::color16 and as 8 bits in PointCloud::color (the high byte; files that
// store 8-bit values in the 16-bit fields are detected and kept as they are); format 8 and
// 10's NIR is kept as stored in PointCloud::nir. Every format's intensity is kept as it is (0..65535) in
// PointCloud::intensity, not turned into colour (scene/color.h decides how to colour), and
// the cloud's up axis is Z.
//
// The LiDAR columns (core/point_cloud.h), from each record:
//   format     classification          flags                   returns        scan angle
//   0-5        byte 15, bits 0-4       bits 5-7 of byte 15     byte 14, 3+3   int8 byte 16, degrees
//   6-10       byte 16, all 8 bits     bits 0-3 of byte 15     byte 14, 4+4   int16 at 18, x 0.006 degrees
// and GPS time (double) at byte 20 (formats 1, 3, 4, 5) or 22 (6-10).
//
// LAZ (the records compressed by LASzip, io/laz.h) is read through LazDecoder: its chunks
// decoded in parallel, each into its thread's scratch of uncompressed records, which convert
// as above into the cloud at the chunk's first point.
//
// The bytes are untrusted: every header value is checked, the point count against the bytes
// that follow the point data offset and the VLRs against the header, before anything is
// allocated. Errors name the file and the byte offset of the offending field.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/point_cloud.h"
#include "core/status.h"
#include "io/laz.h"

namespace px {

// name is used in error messages.
StatusOr<PointCloud> parse_las(std::span<const char> bytes, const std::string& name);

// A variable-length record (VLR, after the header) or an extended one (EVLR, LAS 1.4, after
// the points), as the file lists it.
struct LasVlr {
  std::string user_id;       // "LASF_Projection", "LASF_Spec", "laszip encoded", ...
  std::uint16_t record_id = 0;
  std::string description;
  std::size_t data_offset = 0;  // its payload's first byte in the file
  std::size_t data_bytes = 0;
  bool extended = false;
};

// One field of the extra bytes VLR (LASF_Spec, record 4; LAS 1.4 R15 table 24).
struct LasExtraField {
  std::string name, description;
  int data_type = 0;       // 0: untyped bytes; 1..10: uint8, int8, uint16, int16, uint32, int32, uint64, int64, float, double
  std::size_t bytes = 0;   // bytes it takes in each record
};

// What the public header and the VLRs say, as a LAS user reads them (`parallax info`).
struct LasHeaderInfo {
  int version_major = 1, version_minor = 0;
  int format = 0;                 // point data format, LAZ's compression bits cleared
  bool compressed = false;        // LAZ
  std::size_t record_length = 0;  // bytes of one (uncompressed) record
  std::uint64_t count = 0;
  std::array<std::uint64_t, 15> points_by_return{};  // as the header says (legacy: the first 5)
  Quantization quantization;
  std::array<double, 3> min{}, max{};  // the header's bounds, file coordinates
  std::string system_id, software;
  std::vector<LasVlr> vlrs;             // VLRs then EVLRs, in file order
  std::vector<LasExtraField> extra;     // from the extra bytes VLR, in record order
  std::size_t extra_bytes = 0;          // bytes a record holds beyond its format's minimum
  // The CRS VLR's description: "WKT: NAME" (record 2112: the first quoted name of the WKT)
  // or "GeoTIFF keys: NAME=VALUE, ..." (record 34735: key ids named, values not looked up),
  // or empty when the file has neither.
  std::string crs;
  // LAZ: LASzip's compressor (2 point-wise chunked, 3 layered) and its chunks (io/laz.h).
  int laz_compressor = 0;
  std::size_t laz_chunks = 0;
};

// Reads and checks the header and the VLRs (both kinds): a VLR running past the point data
// (or an EVLR past the file) is an error naming its byte offset. LAZ: also the LASzip VLR and
// the chunk table (LazDecoder::open), nothing decoded.
StatusOr<LasHeaderInfo> read_las_header(std::span<const char> bytes, const std::string& name);

// The header read and checked as read_las_header does (the LASzip VLR and chunk table not
// read), with the facts a LazDecoder opens with: what io/copc.h starts from.
struct LasFile {
  LasHeaderInfo info;
  LasFacts facts;
};
StatusOr<LasFile> open_las(std::span<const char> bytes, const std::string& name);

// LAZ chunks (a COPC hierarchy's nodes, or the chunk table's), decoded by laz in parallel
// and converted as parse_las converts records, into one cloud: the chunks' points one after
// the other, in the order given (so every chunk of the table in its order is parse_las's
// cloud exactly). The origin is the first point, or `origin` where given (the clouds of
// several calls then add up to one call's: a COPC reader's nodes read a few at a time). Each chunk is checked against the file
// (LazDecoder::check) before anything is allocated; errors are the decoder's, one line.
StatusOr<PointCloud> decode_laz_chunks(const LasHeaderInfo& header, const LazDecoder& laz, std::span<const LazChunk> chunks,
                                       const std::array<double, 3>* origin = nullptr);

// The ASPRS LAS 1.4 class name of code c (table 17): "ground", "high vegetation", ...;
// "reserved" for 19..63 and "user defined" for 64..255.
const char* las_class_name(int c);

}  // namespace px
