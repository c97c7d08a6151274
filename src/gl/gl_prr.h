// PRR on the GL backend (render/prr.h; docs/gpu.md): a frame's voxels binned on the GPU
// (shaders/prr_bin.comp, the CPU's arithmetic in double), then every occupied voxel's key
// written into the subsamples the display's table says it lights (prr_retrace.comp, the table
// the CPU's PrrWorkspace built, uploaded when it is new). The backend (gl_backend.cpp) selects
// and uploads the points as for MVR, and box-filters and interleaves the keys with MVR's
// resolve and interleave shaders: a key's colour is its low 24 bits, kEmpty the background.
// llvmpipe has no 64-bit atomics, so the nearest point of a voxel (the CPU's 64-bit min of
// depth_key(q) << 32 | colour) is two 32-bit passes: the least depth key, then the least
// colour among the points that have it. Needs a current GlContext on its thread.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "core/status.h"
#include "gl/program.h"
#include "gl/resources.h"
#include "render/prr_internal.h"

namespace px {

class GlPrr {
 public:
  // Compiles the shaders (an error names the shader and line).
  Status init();
  // max_block: the driver's largest storage block, bytes. A grid whose cells exceed it (4 bytes
  // a cell an accumulator) throws std::length_error (one line through main's handler), as
  // the backend's points do.
  void set_max_block(std::size_t bytes) { max_block_ = bytes; }

  // Bins items points (the selection's segments, bound at binding 8 by the caller with the
  // point buffers at 0 .. 7, splat.comp's) into t's voxels: the table uploaded when it is new,
  // the accumulators grown and cleared when they must be. Then counts() holds {points binned,
  // voxels occupied}, visible to a read back.
  void bin(const PrrTable& t, PrrColor color, double supersample, std::size_t segments, std::size_t items);
  // The same with the segments and items in `counts` (written on the GPU: its words 0 and 1,
  // the dispatch's workgroups from word 2; the backend's choice made there), nothing read back.
  void bin_counted(const PrrTable& t, PrrColor color, double supersample, const GlBuffer& counts);
  const GlBuffer& counts() const { return counts_; }
  // Whether a list of `bound` voxels (an upper bound on those the bin occupies, the host's:
  // the grid's cells)
  // fits the driver's largest storage block; where it does not, the caller reads counts()[1]
  // back and passes that as the bound (list_voxels throws std::length_error where even it does
  // not fit).
  bool fits(std::size_t bound) const { return bound * 16 <= max_block_; }
  // The binned voxels (counts()[1] of them, at most `bound`) as the retrace reads them: each
  // one's table column and row and its key (prr_voxels.comp), once a frame after bin(). The
  // dispatches of the listing, of retrace() (batches of `slots` views, the last of `last`)
  // and of clear() sized on the GPU from counts()[1] (prr_args.comp, glDispatchComputeIndirect),
  // and the frame's counts kept in stats(): nothing read back.
  void list_voxels(const PrrTable& t, PrrColor color, std::size_t bound, std::size_t slots, std::size_t last);
  // Lights `slots` views (ids: binding 13, interleave.comp's (a, b) a slot: list_voxels' slots,
  // or its last) of the binned voxels (list_voxels') into keys (binding 10: each slot's view at
  // S x S subsamples a pixel, filled with kEmpty by the caller).
  void retrace(const PrrTable& t, GlBuffer& keys, std::size_t slots);
  // The accumulators of the frame's voxels back to empty, for the next frame.
  void clear(PrrColor color);
  // The last list_voxels' frame's {points binned, voxels occupied} (two 32-bit words), on the
  // GPU until a caller reads them (GlBuffer::read of 8 bytes).
  const GlBuffer& stats() const { return args_; }

 private:
  // bin's body: counts null, segments and items the host's; else counts'.
  void bin_by(const PrrTable& t, PrrColor color, double supersample, std::size_t segments, std::size_t items, const GlBuffer* counts);
  GlProgram depth_, color_, average_, voxels_nearest_, voxels_average_, retrace_, clear_, args_program_;
  GlProgram depth_counted_, color_counted_, average_counted_;  // (prr_bin.comp COUNTED)
  std::size_t max_block_ = 0;
  // The table as uploaded: its grid and build.
  PrrGrid grid_;
  std::size_t builds_ = 0;
  const void* workspace_table_ = nullptr;
  GlBuffer columns_, rows_, counts_, list_;
  GlBuffer args_;    // prr_args.comp's: the counts kept, then the indirect dispatches' sizes
  std::size_t bound_ = 0, slots_ = 0;  // the last list_voxels' bound and full batch
  GlBuffer voxels_;  // the listed voxels' (table column, table row, key, 0), prr_voxels.comp's
  std::array<GlBuffer, 4> acc_;  // per cell: count; nearest depth key, its colour; or red, green, blue sums
  std::size_t cells_ = 0;        // the accumulators' cells, as cleared
  int mode_ = -1;                // the PrrColor they were cleared for
};

}  // namespace px
