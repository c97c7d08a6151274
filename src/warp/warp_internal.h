// The warp kernel's builds for each instruction set (warp_kernel.inc): the baseline one and,
// on x86-64 where the compiler can target it, one for x86-64-v4 (AVX-512), which
// warp_lines() uses when the CPU has it. Declared here so the tests can run both.
#pragma once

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
// Whether this CPU runs the x86-64-v4 build (false where it was not compiled).
bool have_v4();

}  // namespace px::warp_isa
