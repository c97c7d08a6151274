// LAS point clouds (ASPRS LAS 1.0 to 1.4, point data formats 0 to 3), read without a library.
//
// Coordinates are the file's int32 X, Y, Z times the header's scale plus its offset, in
// double precision, stored as float offsets from the first point (the origin), rounded
// once: a georeferenced survey keeps its millimetres. Records longer than the format's
// minimum (extra bytes) are accepted and the extra bytes skipped. Colour: formats 2 and 3
// carry RGB (16-bit nominally; files that store 8-bit values are detected and kept as
// is); formats 0 and 1 have none. Every format's intensity is kept as it is (0..65535) in
// PointCloud::intensity, not turned into colour (scene/color.h decides how to colour), and
// the cloud's up axis is Z. LAZ (compressed LAS) is recognised and refused.
//
// The bytes are untrusted: every header value is checked, and the point count against the
// bytes that follow the point data offset, before anything is allocated. Errors name the
// file and the byte offset of the offending header field.
#pragma once

#include <span>
#include <string>

#include "core/point_cloud.h"
#include "core/status.h"

namespace px {

// name is used in error messages.
StatusOr<PointCloud> parse_las(std::span<const char> bytes, const std::string& name);

}  // namespace px
