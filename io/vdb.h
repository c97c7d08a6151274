// OpenVDB point files (.vdb): the PointDataGrids Houdini, OpenVDB's own tools and other
// VDB-points writers store, read and written through libopenvdb.
//
// Reading takes every PointDataGrid of the file (other grids, such as level sets, are
// skipped), whatever its transform and attribute codecs: "P" (required; fixed-point or float
// voxel offsets, turned to world space in double), "Cd" (colour, vec3 float in 0..1 or
// half, Houdini's convention) and "intensity" (float) when present. Positions are stored as
// float offsets from the first finite point, as the other readers do; points with a NaN or
// infinite coordinate are dropped and counted. A PointDataGrid orders its points by voxel,
// so point order is the file's voxel order, not the writer's. The up axis is Y (Houdini's),
// unless the grid's "parallax_up" metadata (which write_vdb sets) says otherwise.
//
// The bytes are untrusted, and libopenvdb trusts the sizes a file gives (a flipped byte in a
// buffer count overruns its heap). So the parse runs in a child process (fork) that sends the
// cloud back through a pipe: libopenvdb's exceptions, a read past the end, an allocation a
// corrupt count asks for and a crash of the child all become one-line errors naming the file.
#pragma once

#include <span>
#include <string>

#include "core/point_cloud.h"
#include "core/status.h"

namespace px {

// name is used in error messages.
StatusOr<PointCloud> parse_vdb(std::span<const char> bytes, const std::string& name);

// One PointDataGrid named "points": the cloud's origin is the grid's translation, so
// georeferenced clouds keep their precision; voxels hold about 8 points; "P" is stored as
// 32-bit float voxel offsets (exact to about 1e-7 of a voxel), "Cd" as vec3 float when the
// cloud has colour, "intensity" when it has one. Whole or not at all.
Status write_vdb(const std::string& path, const PointCloud& cloud);

}  // namespace px
