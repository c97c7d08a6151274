// The rendering methods: the MVR ground truth, MDIBR and the baselines it is compared with
// (docs/mdibr.md).
#pragma once

#include <cstddef>
#include <optional>
#include <string>

namespace px {

enum class Method {
  Mvr,           // every view splatted directly (the ground truth)
  Mdibr,         // four corner references, two-pass warp, hole filling
  MdibrNoHoles,  // the same without hole filling (holes show the background)
  Dibr,          // one reference at the grid's centre (slope 0, 0), warp and hole filling
  MdibrPaper,    // MDIBR as the paper warps: floor()-truncated shifts, no surface joining
  Prr,           // point retracing: the points binned into the display's voxels, each voxel's EIA pixels from a table (prr.h)
};
inline constexpr Method kMethods[] = {Method::Mvr, Method::Mdibr, Method::MdibrNoHoles, Method::Dibr, Method::MdibrPaper, Method::Prr};

const char* method_name(Method m);  // "mvr", "mdibr", "mdibr-noholes", "dibr", "mdibr-paper", "prr"
std::optional<Method> parse_method(const std::string& name);
// "mvr, mdibr, mdibr-noholes, dibr, mdibr-paper, prr": for help texts and errors.
std::string method_names();

// Reference views a warping method splats: 4 (the corners), 1 (dibr); 0 for MVR and PRR.
std::size_t reference_count(Method m);
// The methods that warp references (MDIBR and its baselines): not MVR, not PRR.
inline bool warps(Method m) { return m != Method::Mvr && m != Method::Prr; }

}  // namespace px
