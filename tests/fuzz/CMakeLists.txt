# libFuzzer targets: one executable per fuzz_*.cpp here (tools/fuzz.sh TARGET runs one).
# Built only with -DPARALLAX_FUZZ=ON under clang; the top CMakeLists instruments px_io for coverage.
file(GLOB PX_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src IN LISTS PX_FUZZ_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE px_io parallax_warnings)
endforeach()
