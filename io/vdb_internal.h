// What parse_vdb's child process sends its parent through the pipe (vdb.cpp): a fixed head,
// then the child's error or the cloud's arrays. Declared here for the fuzz target
// (tests/fuzz/fuzz_vdb_reply.cpp), which gives the parent's side arbitrary bytes: the child
// is where libopenvdb may go wrong, and what it sends is all the parent trusts.
#pragma once

#include "core/point_cloud.h"
#include "core/status.h"

namespace px::vdb_detail {

// Writes the outcome of a parse (the cloud, or its error) to fd. False when a write failed.
bool send_reply(int fd, const StatusOr<PointCloud>& parsed);

// Reads one reply from fd: the cloud, or the child's error; an error with an empty message
// when the bytes end before the reply does or cannot be one.
StatusOr<PointCloud> receive_reply(int fd);

}  // namespace px::vdb_detail
