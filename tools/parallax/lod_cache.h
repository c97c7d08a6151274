// render --lod-cache DIR: a still binary PLY's level of detail, read from the cache or built
// out of core (source/large_scan.h), with the options that cannot go with it refused in one line.
#pragma once

#include <string>

#include "options.h"
#include "progress_line.h"
#include "source/large_scan.h"

namespace px::cli {

// input: the still file (--input FILE.ply); render: --fit, and --radii / --lod-method, which
// must be left to the cache; lod: the level of detail's policy (its tolerance); progress: the
// passes over the file.
StatusOr<LargeScan> open_lod_cache(const std::string& dir, const InputArgs& input, const RenderOptions& render, const Display& d,
                                   const LodPolicy& lod, ProgressLine& progress);

}  // namespace px::cli
