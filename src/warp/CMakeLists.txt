add_library(px_warp warp.cpp area_warp.cpp warp_kernel_base.cpp)
target_link_libraries(px_warp PUBLIC px_core PRIVATE parallax_warnings)
# Both builds of the kernel without contraction into FMA, so they round alike and give the
# same pixels (tests/warp/warp_test.cpp).
set_source_files_properties(warp_kernel_base.cpp warp_kernel_v4.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
# Likewise the area warp and its 8- and 16-lane builds (area_warp_v3.cpp, area_warp_v4.cpp):
# the same pixels as the scalar kernel.
set_source_files_properties(area_warp.cpp area_warp_v3.cpp area_warp_v4.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
# Builds for x86-64-v4 (AVX-512) and x86-64-v3 (AVX2), GCC's target pragma
# (PX_COMPILER_HAS_X86_64_V4 and _V3 from src/core), chosen at run time by CPU
# (warp_internal.h): x86-64-v4's warp kernel about 18% faster a pass here than the
# baseline's, its area warp 4 x; x86-64-v3's area warp 2.5 x the baseline's. The warp
# kernel has no x86-64-v3 build: GCC 12 leaves its two hot loops scalar there ("control flow
# in loop"), and a build of it measured no faster than the baseline's (docs/performance.md).
px_isa_build(px_warp v4 PX_WARP_HAVE_V4 warp_kernel_v4.cpp area_warp_v4.cpp)
px_isa_build(px_warp v3 PX_WARP_HAVE_V3 area_warp_v3.cpp)
