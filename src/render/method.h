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
};
inline constexpr Method kMethods[] = {Method::Mvr, Method::Mdibr, Method::MdibrNoHoles, Method::Dibr, Method::MdibrPaper};

const char* method_name(Method m);  // "mvr", "mdibr", "mdibr-noholes", "dibr", "mdibr-paper"
std::optional<Method> parse_method(const std::string& name);
// "mvr, mdibr, mdibr-noholes, dibr, mdibr-paper": for help texts and errors.
std::string method_names();

// Reference views a warping method splats: 4 (the corners), 1 (dibr); 0 for MVR.
std::size_t reference_count(Method m);
inline bool warps(Method m) { return m != Method::Mvr; }

}  // namespace px
