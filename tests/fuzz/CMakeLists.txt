# libFuzzer targets: one executable per fuzz_*.cpp here (tools/fuzz.sh TARGET runs one).
# Built only with -DPARALLAX_FUZZ=ON under clang; the top CMakeLists instruments the libraries
# they call for coverage. Each links what it reads with: px_io by default, the stream's and
# the sources' libraries for their formats.
set(PX_FUZZ_LIBS_fuzz_frame px_stream)
set(PX_FUZZ_LIBS_fuzz_curve_keys px_stream)
set(PX_FUZZ_LIBS_fuzz_pxlod px_source px_lod px_display)
file(GLOB PX_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src IN LISTS PX_FUZZ_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE ${PX_FUZZ_LIBS_${name}} px_io parallax_warnings)
endforeach()
# Valid inputs of the formats only the project writes (frames, key files, caches, the .vdb
# reader's reply): tools/fuzz.sh seeds those targets' corpora with it.
add_executable(px_fuzz_seeds make_seeds.cpp)
target_link_libraries(px_fuzz_seeds PRIVATE px_stream px_source px_lod px_io parallax_warnings)
