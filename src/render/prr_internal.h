// PRR's write kernels (prr.cpp's retrace), built for each instruction set (prr_kernel.inc): the
// baseline one and, on x86-64 where the compiler can target them, one for x86-64-v4 (AVX-512)
// and one for x86-64-v3 (AVX2), which the retrace takes when core/cpu.h use_x86_64_v4(), else
// use_x86_64_v3(), says so. Declared here so the tests can run each. Integer arithmetic only:
// every build writes the same keys and pixels.
//
// A task of the retrace (prr.cpp) writes one band of the EIA's rows for one view row; it lights
// and filters one view column a at a time, its keys laid out
//
//   keys[m width + x_origin + l]:  subsampled row m of the band (0 .. S x its lens rows),
//                                  subsampled lens column l (0 .. fl = S lenses)
//
// (a few KB, held in L1 while every voxel row that reaches the band lights it). A row holds
// every column a voxel of the grid reaches in any view, [-x_origin, width - x_origin - 16),
// and 16 more, so that no run is clipped and a vector may run past a run's end. The voxels of
// one voxel row that touch one another light consecutive lens columns, one further each: a
// run of adjacent keys, a vector min.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>

#include "core/point_cloud.h"
#include "render/prr.h"

namespace px::prr_isa {

// A key as prr.cpp writes it: the voxel's slab in the alpha byte, its colour below; kEmpty
// where nothing lit a subsample.
inline constexpr std::uint32_t kEmpty = 0xffffffffu;

// A view column's shift for one slab: voxel column i lights lens column i + shift alone
// (clipped to [0, fl)), or kIrregular where some voxel column lights another span (then the
// table's spans say which, pixel by pixel).
inline constexpr std::int32_t kIrregular = std::numeric_limits<std::int32_t>::min();

// Voxel columns [i0, i0 + n) of one voxel row with their keys at keys[key .. key + n) (kEmpty
// in the gaps a run bridges: a min with kEmpty changes nothing), and kEmpty after them to the
// next multiple of 16.
struct Run {
  std::int32_t i0 = 0, n = 0;
  std::uint32_t key = 0;
};

// One voxel row's share of a band: its subsampled row there (lens column 0 at keys + row), its
// slab, its runs [run0, run1), and the voxel row itself (k nv + j).
struct BandRow {
  std::uint32_t row = 0, slab = 0, run0 = 0, run1 = 0, voxel_row = 0;
};

// The kernels, built once for each instruction set (prr_kernel.inc; the v3 and v4 builds
// exist where PX_PRR_HAVE_V3 / _V4 say so):
// - light_view lights one view column's keys with the runs of rows[0 .. n): voxel column i of
//   a row of slab k lights key row.row + i + shift[k] by a min; slabs whose shift is
//   kIrregular are skipped (prr.cpp lights them span by span).
// - filter_view makes the EIA pixels of one view column in lens_rows lens rows from its keys
//   (S subsampled rows a lens row, laid out as above): out[m out_step + l rx] for lens row m
//   and lens l, the box filter of its S x S subsamples (background where nothing lit one),
//   rounded as MVR's resolve_view. It resets those rows to kEmpty, whole. scratch: 2 fl
//   words. S in [1, 16].
#define PX_PRR_KERNELS                                                                                                 \
  void light_view(std::uint32_t* keys, const BandRow* rows, std::size_t n, const std::int32_t* shift, const Run* runs, \
                  const std::uint32_t* run_keys);                                                                      \
  void filter_view(std::uint32_t* keys, int width, int x_origin, int fl, int S, int lens_rows, int lenses, int rx,     \
                   Rgba8 background, std::uint32_t* scratch, Rgba8* out, std::size_t out_step);
namespace base {
PX_PRR_KERNELS
}  // namespace base
#if PX_PRR_HAVE_V4
namespace v4 {
PX_PRR_KERNELS
}  // namespace v4
#endif
#if PX_PRR_HAVE_V3
namespace v3 {
PX_PRR_KERNELS
}  // namespace v3
#endif
#undef PX_PRR_KERNELS

// Whether the retrace takes the x86-64-v4 build: compiled, and core/cpu.h use_x86_64_v4().
bool have_v4();
// Whether it takes the x86-64-v3 build: compiled, core/cpu.h use_x86_64_v3(), and have_v4()
// false.
bool have_v3();

}  // namespace px::prr_isa

namespace px {

// A frame's table for a second implementation of the voxels and the retrace (the GL backend,
// gl/gl_prr.h): the grid the frame needs, built or grown in w as render_prr_eia builds it
// (stage "table"), its pixel lists, and the margin its points are selected with (the binning's
// ViewPoints::select at slopes 0). Valid until w prepares another frame.
struct PrrTable {
  const PrrGrid* grid = nullptr;
  const Display* fine = nullptr;  // the subsampled display (S x the lenses) the spans are in
  int S = 1;
  std::span<const PrrSpan> columns;  // [(k nu + i) nx + a], nx = fine->views_x()
  std::span<const PrrSpan> rows;     // [b (nk nv) + (k nv + j)]
  std::size_t builds = 0;            // PrrWorkspace::table_builds(): a new table when it changes
  Margin margin;
};
PrrTable prr_table(PrrWorkspace& w, const ViewPoints& points, const Display& d, int S, double voxel_px, StageTimer& timer);

}  // namespace px
