// Draco (.drc) point clouds and meshes, through Google's libdraco.
//
// Reading decodes every bitstream libdraco decodes (point clouds up to 2.3, meshes up to
// 2.2; sequential, kd-tree and edgebreaker), a mesh giving its vertices as the points. The
// POSITION attribute (any component type) is read in double and stored as float offsets
// from the first finite point, as ply.h does; points with a NaN or infinite coordinate, or
// so far from the first that an offset is beyond float's range, are dropped and counted. A COLOR attribute with 3 or 4 components of uint8, uint16 or float
// (0..1) becomes the cloud's file colour; other colour types are ignored.
//
// The bytes are untrusted and libdraco allocates what a header declares before it reads
// the data behind it, so before decoding the reader checks the header itself: magic,
// version, geometry type, method, and the counts that size its allocations (points and
// attribute sizes of a point cloud, faces and vertices of an edgebreaker mesh) against the
// file's size. Errors are one line naming the file.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "core/point_cloud.h"
#include "core/status.h"

namespace px {

StatusOr<PointCloud> read_draco(const std::string& path);
// The same from memory; name is used in error messages. expect_points: when not 0, the
// point count the Draco header must declare (checked before libdraco allocates anything:
// a stream's frame header and its payload must agree). A GENERIC float attribute named
// "radius" by its metadata (encode_draco writes it) becomes the cloud's radius.
StatusOr<PointCloud> parse_draco(std::span<const char> bytes, const std::string& name, std::size_t expect_points = 0);

// What a Draco file declares in its header, read without decoding it (the checks parse_draco
// makes first, the same errors): the point count and whether it carries the attributes
// encode_draco writes for a stream frame: POSITION float x 3, COLOR uint8 x 3 and the GENERIC
// float radius its metadata names. Takes microseconds whatever the points (a stream serving
// files encoded beforehand checks each with it).
struct DracoLayout {
  std::size_t points = 0;   // a point cloud's (0 for a mesh)
  bool mesh = false;
  bool sequential = false;  // sequential coding (point order kept), not the kd-tree
  bool position = false, color = false, radius = false;
};
StatusOr<DracoLayout> inspect_draco(std::span<const char> bytes, const std::string& name);

// How encode_draco compresses. quant_bits: POSITION quantized to 1..30 bits over the cloud's
// largest extent. speed: libdraco's 0 (smallest, slowest) to 10 (fastest); for sequential
// point clouds it picks the prediction and entropy coder. radius: also write the per-point
// radius (when the cloud has one) as a GENERIC float quantized to radius_bits over its range.
struct DracoEncoding {
  int quant_bits = 16;
  int speed = 5;  // libdraco's default
  bool radius = false;
  int radius_bits = 8;
};

// A Draco point cloud in memory (what write_draco writes, with the encoding's options);
// name is used in error messages.
StatusOr<std::vector<char>> encode_draco(const PointCloud& cloud, const DracoEncoding& encoding, const std::string& name);

// A Draco point cloud: POSITION as float (world = origin + offset, rounded to float: use a
// small origin) quantized to quant_bits (1..30) over the cloud's largest extent, and, when
// the cloud has colour, COLOR as uint8 RGB. Sequential encoding, so point order is kept.
// Whole or not at all. libdraco's encoder takes time and memory in 2^quant_bits whatever
// the cloud's size (a histogram of the residuals): 0.1 s at 16 bits, 0.5 s and 70 MB at
// 24, 9 s and 1 GB at 28, 43 s and 4 GB at 30; decoding does not.
Status write_draco(const std::string& path, const PointCloud& cloud, int quant_bits);

}  // namespace px
