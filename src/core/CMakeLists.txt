add_library(px_core cpu.cpp point_cloud.cpp)
target_include_directories(px_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(px_core PRIVATE parallax_warnings)
# Whether the compiler builds a kernel's builds for x86-64-v4 (AVX-512) and x86-64-v3 (AVX2),
# GCC's target pragma (clang ignores it and fails the checks): the warp kernels (src/warp) and
# the LOD's chunk keys (src/lod) are then built for those of the levels that pay and choose at
# run time (cpu.h use_x86_64_v4(), use_x86_64_v3()).
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS -Werror)  # a compiler that ignores the pragma (clang) fails the check
check_cxx_source_compiles([=[
#pragma GCC push_options
#pragma GCC target("arch=x86-64-v4")
static int twice(int x) { return 2 * x; }
#pragma GCC pop_options
int main() { __builtin_cpu_init(); return __builtin_cpu_supports("x86-64-v4") ? twice(0) : 0; }
]=] PX_COMPILER_HAS_X86_64_V4)
check_cxx_source_compiles([=[
#pragma GCC push_options
#pragma GCC target("arch=x86-64-v3")
static int twice(int x) { return 2 * x; }
#pragma GCC pop_options
int main() { __builtin_cpu_init(); return __builtin_cpu_supports("x86-64-v3") ? twice(0) : 0; }
]=] PX_COMPILER_HAS_X86_64_V3)
unset(CMAKE_REQUIRED_FLAGS)
# px_isa_build(TARGET LEVEL FLAG SOURCE...): a kernel's build for LEVEL (v3 or v4), its SOURCEs
# added to TARGET where the compiler targets that level, and FLAG (1, else 0) telling the code
# that chooses at run time whether the build is there.
function(px_isa_build target level flag)
  string(TOUPPER "${level}" upper)
  if(PX_COMPILER_HAS_X86_64_${upper})
    target_sources(${target} PRIVATE ${ARGN})
    target_compile_definitions(${target} PUBLIC ${flag}=1)
  else()
    target_compile_definitions(${target} PUBLIC ${flag}=0)
  endif()
endfunction()
