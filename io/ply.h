// PLY point clouds (ASCII, binary little- and big-endian).
//
// Reads the "vertex" element's x, y, z (any numeric type, any property order) and its
// colour when present (red/green/blue, r/g/b or diffuse_*, as uchar, ushort or float) and
// its intensity when present ("intensity" or "scalar_intensity", any case, any numeric type:
// PointCloud::intensity, values as stored); other properties and elements (faces, cameras, ...) are skipped. Positions are read in
// double precision and stored as float offsets from the first finite point (the origin),
// rounded once: georeferenced coordinates keep a float ulp of the scan's extent (0.06 mm
// for a 1 km scan), however far from zero they lie. Points with
// a NaN or infinite coordinate, or an offset beyond float range, are dropped and counted
// (PointCloud::dropped). The up axis is Y (PointCloud::up): PLY has no common convention
// for naming another in its header, so `--up` says so for a Z-up PLY.
//
// Speed (tests/bench/io_bench.cpp): the usual binary layout (float x y z, uchar colour, host
// byte order) has its own loop, and ASCII numbers a fast exact scanner (std::from_chars for
// the rest); both give what the general code gives.
//
// The bytes are untrusted: every count in the header is checked against the bytes that
// remain before anything is allocated. Errors name the file and the line (header, ASCII)
// or byte offset (binary) where the problem is.
#pragma once

#include <cstddef>
#include <functional>
#include <span>
#include <string>

#include "core/point_cloud.h"
#include "core/progress.h"
#include "core/status.h"

namespace px {

// Maps the file (file_io.h MappedFile) and hands its pages back as the parse passes them:
// peak memory is about the cloud's, not the file's plus the cloud's.
StatusOr<PointCloud> read_ply(const std::string& path);

// Told, now and then, an offset into the bytes below which the parse will not read again.
using ConsumedFn = std::function<void(std::size_t offset)>;

// The same from memory; name is used in error messages. consumed, when set, is called as
// above (read_ply releases those pages of the mapping); points_read, when set, with the
// vertices read of the vertex count (core/progress.h).
StatusOr<PointCloud> parse_ply(std::span<const char> bytes, const std::string& name, const ConsumedFn& consumed = {},
                               const Progress& points_read = {});

// The vertices of a binary PLY in blocks of at most block_points, in file order, each handed
// to `block` (a cloud of its own: its origin is its first point; has_file_color and up as
// read_ply's), the mapped pages released as the read passes them: memory is one block's,
// however large the file, for a level of detail built out of core. total_points, when set,
// is told the vertex count before the first block. ASCII PLY is refused (an error naming
// the file); a block's error stops the read and is returned.
using PlyBlockFn = std::function<Status(PointCloud& block)>;
Status read_ply_blocks(const std::string& path, std::size_t block_points, const PlyBlockFn& block,
                       std::size_t* total_points = nullptr);

// How well float32 holds a cloud's world coordinates (origin + offset, in double), for a
// writer that would store them as float: float32_error is the largest rounding of any
// point's x, y or z (cloud units); resolution is the input's own, the caller's (a LAS
// file's scale) where it is given (> 0), else the float offsets' (the float step at the
// cloud's largest offset, onto which the reader rounded them). float32 holds the cloud when
// it moves no coordinate by more than half of that: a cloud near the origin, never a
// georeferenced one (float32 keeps 7 digits: 0.03 ft at autzen's eastings near 637,000 ft).
struct PositionPrecision {
  double float32_error = 0;
  double resolution = 0;
  bool float32_holds() const { return float32_error <= 0.5 * resolution; }
};
PositionPrecision position_precision(const PointCloud& cloud, double resolution = 0);

// Binary little-endian PLY: x y z as float where float32 holds the world coordinates
// (position_precision, with resolution as there), else as double (24 bytes a point instead
// of 12), so a conversion moves no point by more than the input resolves; and, when the
// cloud has them, uchar red green blue and float intensity. Whole or not at all.
Status write_ply(const std::string& path, const PointCloud& cloud, double resolution = 0);

}  // namespace px
