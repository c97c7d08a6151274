add_library(px_warp warp.cpp area_warp.cpp warp_kernel_base.cpp)
target_link_libraries(px_warp PUBLIC px_core PRIVATE parallax_warnings)
# Both builds of the kernel without contraction into FMA, so they round alike and give the
# same pixels (tests/warp/warp_test.cpp).
set_source_files_properties(warp_kernel_base.cpp warp_kernel_v4.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
# Likewise the area warp and its 16-lane build (area_warp_v4.cpp): the same pixels as the scalar kernel.
set_source_files_properties(area_warp.cpp area_warp_v4.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
# A second build for x86-64-v4 (AVX-512; GCC's target pragma), chosen at run time by CPU:
# about 18% faster a warp pass here (docs/performance.md).
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS -Werror)  # a compiler that ignores the pragma (clang) fails the check
check_cxx_source_compiles([=[
#pragma GCC push_options
#pragma GCC target("arch=x86-64-v4")
static int twice(int x) { return 2 * x; }
#pragma GCC pop_options
int main() { __builtin_cpu_init(); return __builtin_cpu_supports("x86-64-v4") ? twice(0) : 0; }
]=] PX_COMPILER_HAS_X86_64_V4)
unset(CMAKE_REQUIRED_FLAGS)
if(PX_COMPILER_HAS_X86_64_V4)
  target_sources(px_warp PRIVATE warp_kernel_v4.cpp area_warp_v4.cpp)
  target_compile_definitions(px_warp PUBLIC PX_WARP_HAVE_V4=1)
else()
  target_compile_definitions(px_warp PUBLIC PX_WARP_HAVE_V4=0)
endif()
