add_library(px_warp warp.cpp area_warp.cpp warp_kernel_base.cpp)
target_link_libraries(px_warp PUBLIC px_core PRIVATE parallax_warnings)
# Both builds of the kernel without contraction into FMA, so they round alike and give the
# same pixels (tests/warp/warp_test.cpp).
set_source_files_properties(warp_kernel_base.cpp warp_kernel_v4.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
# Likewise the area warp and its 16-lane build (area_warp_v4.cpp): the same pixels as the scalar kernel.
set_source_files_properties(area_warp.cpp area_warp_v4.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
# A second build for x86-64-v4 (AVX-512; GCC's target pragma; PX_COMPILER_HAS_X86_64_V4 from
# src/core), chosen at run time by CPU: about 18% faster a warp pass here (docs/performance.md).
if(PX_COMPILER_HAS_X86_64_V4)
  target_sources(px_warp PRIVATE warp_kernel_v4.cpp area_warp_v4.cpp)
  target_compile_definitions(px_warp PUBLIC PX_WARP_HAVE_V4=1)
else()
  target_compile_definitions(px_warp PUBLIC PX_WARP_HAVE_V4=0)
endif()
