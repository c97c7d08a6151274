// PCD point clouds (PCL's format: DATA ascii, binary and binary_compressed), read from
// memory through PCL's pcl::PCDReader.
//
// Reads fields x, y, z (float or double) and the colour of a packed rgb or rgba field
// (4 bytes, float or uint32, 0x00RRGGBB) when present; other fields are skipped. Positions
// are stored as float offsets from the first finite point (the origin), rounded once from
// double; points with a NaN or infinite coordinate (PCL's "invalid" points) are dropped
// and counted.
//
// PCL trusts its input (it allocates what POINTS says and copies what the sizes say), so
// the header and the body's sizes are checked here first, against the bytes present,
// before PCL sees them; PCL's console messages are silenced and its failures and
// exceptions become one-line errors naming the file and the line (header, ASCII body) or
// byte (binary body).
#pragma once

#include <span>
#include <string>

#include "core/point_cloud.h"
#include "core/status.h"

namespace px {

// name is used in error messages.
StatusOr<PointCloud> parse_pcd(std::span<const char> bytes, const std::string& name);

}  // namespace px
