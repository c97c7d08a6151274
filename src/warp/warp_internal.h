// The warp kernel's builds for each instruction set (warp_kernel.inc): the baseline one and,
// on x86-64 where the compiler can target it, one for x86-64-v4 (AVX-512), which
// warp_lines() uses when the CPU has it (no x86-64-v3 build: it measured no faster than the
// baseline's, src/warp/CMakeLists.txt). Declared here so the tests can run both.
#pragma once

#include <vector>

#include "warp/area_warp.h"
#include "warp/warp.h"

namespace px::warp_isa {

namespace base {
void warp_lines_isa(const WarpSource& a, const WarpSource& b, float weight_b, int n, float join_dq, WarpScratch& scratch,
                    float* out_q, Rgba8* out_color);
}
#if PX_WARP_HAVE_V4
namespace v4 {
void warp_lines_isa(const WarpSource& a, const WarpSource& b, float weight_b, int n, float join_dq, WarpScratch& scratch,
                    float* out_q, Rgba8* out_color);
}
#endif
// The area warp of up to kAreaViews views at once (area_warp.h area_warp_views). The
// baseline's: area_warp_lines for one view after another (the fallback). x86-64-v4's: one
// AVX-512 lane a view; x86-64-v3's: one AVX2 lane a view, 8 at a time (two passes for 16).
// Both give what area_warp_lines gives each view, bit for bit.
namespace base {
void area_warp_views_isa(const AreaSource& a, const AreaSource& b, const float* shift_a, const float* shift_b,
                         const float* weight_b, int views, int n, int f, float join_dq, AreaScratch& scratch,
                         float* const* out_q, Premul* const* out_color);
}
#if PX_WARP_HAVE_V4
namespace v4 {
void area_warp_views_isa(const AreaSource& a, const AreaSource& b, const float* shift_a, const float* shift_b,
                         const float* weight_b, int views, int n, int f, float join_dq, std::vector<float>& lanes,
                         float* const* out_q, Premul* const* out_color);
}
#endif
#if PX_WARP_HAVE_V3
namespace v3 {
void area_warp_views_isa(const AreaSource& a, const AreaSource& b, const float* shift_a, const float* shift_b,
                         const float* weight_b, int views, int n, int f, float join_dq, std::vector<float>& lanes,
                         float* const* out_q, Premul* const* out_color);
}
#endif
// Whether the dispatch takes the x86-64-v4 build: compiled, and core/cpu.h use_x86_64_v4()
// (the CPU runs it, PARALLAX_ISA allows it).
bool have_v4();
// Whether area_warp_views takes the x86-64-v3 build: compiled, core/cpu.h use_x86_64_v3(),
// and have_v4() false.
bool have_v3();

}  // namespace px::warp_isa
