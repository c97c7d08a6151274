#include "lod_options.h"

namespace px::cli {

void add_lod_options(CLI::App* cmd, LodArgs& args) {
  cmd->add_option("--lod-tolerance", args.tolerance,
                  "Level of detail: splat the coarsest level whose cells project to at most this many view pixels "
                  "(0: off, every point in every view)")
      ->check(CLI::Range(0.0, 64.0))->capture_default_str();
  cmd->add_option("--lod-budget", args.budget, "Most points one view may splat (coarser levels beyond it; 0: none)")
      ->capture_default_str();
  cmd->add_option("--lod-method", args.method,
                  "LOD builder: octree (PCL's octree), sort (radix sort), hash (hashed cells); a still cloud gets the "
                  "whole hierarchy, frames that change (and hash) only the levels the display shows; auto: octree for a "
                  "still cloud, sort for frames that change")
      ->check(CLI::IsMember({"auto", "octree", "sort", "hash"}))->capture_default_str();
}

LodOptions lod_options(const LodArgs& args, bool animated) {
  LodOptions o;
  o.enabled = args.tolerance > 0;
  o.view.tolerance_px = args.tolerance;
  o.view.budget = args.budget;
  // A still cloud gets PCL's octree, once; frames that change the radix sort (the fastest
  // per-frame builder measured: tests/bench/lod_bench.cpp), only the levels the display shows.
  if (args.method == "auto") o.method = animated ? LodMethod::Sort : LodMethod::Octree;
  else o.method = args.method == "sort" ? LodMethod::Sort : args.method == "hash" ? LodMethod::Hash : LodMethod::Octree;
  o.per_frame = animated || o.method == LodMethod::Hash;
  return o;
}

}  // namespace px::cli
