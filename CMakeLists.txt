cmake_minimum_required(VERSION 3.20)
# C is enabled because VTK's MPI check, pulled in through PCL's config, needs it.
project(parallax VERSION 0.1.0 LANGUAGES C CXX)

option(PARALLAX_BUILD_TESTS "Build the test suite" ON)
option(PARALLAX_WARNINGS_AS_ERRORS "Treat warnings in the project's own code as errors" OFF)
option(PARALLAX_FUZZ "Build only the readers' libraries and the libFuzzer targets in tests/fuzz (needs clang; see docs/fuzzing.md)" OFF)
option(PARALLAX_SANITIZE "Build the project's own code with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Dependencies: Debian 12 packages only (tools/install-deps.sh installs them).
set(CMAKE_DISABLE_FIND_PACKAGE_VTK ON)  # keeps VTK and Qt off the link line
find_package(PCL 1.13 REQUIRED COMPONENTS common io kdtree search octree)
find_package(flann CONFIG REQUIRED)
find_package(OpenMP REQUIRED)           # FLANN's multi-core k-NN search
find_package(TBB CONFIG REQUIRED)
find_package(glm CONFIG REQUIRED)
find_package(PNG REQUIRED)
find_package(draco CONFIG REQUIRED)   # Debian libdraco-dev: draco::draco (shared)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Threads REQUIRED)
find_package(cppzmq CONFIG REQUIRED)  # Debian cppzmq-dev: cppzmq (header-only, links libzmq3-dev's libzmq)
find_package(ZLIB REQUIRED)            # the stream's CRC-32
find_package(CURL REQUIRED)            # Debian libcurl4-openssl-dev: HTTP range reads of remote files (io/http_file.cpp)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)  # Debian libzstd-dev: the stream's second payload codec
# Debian libopenvdb-dev ships its find module outside CMake's path (its Imath message about a
# missing Python library is harmless).
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)         # .vdb point files (io/vdb.cpp), the stream's accumulation grid

# Warnings for the project's own targets only.
add_library(parallax_warnings INTERFACE)
target_compile_options(parallax_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>  # GCC 12 false positive in std::string concatenation (GCC bug 105329)
  $<$<BOOL:${PARALLAX_WARNINGS_AS_ERRORS}>:-Werror>)
# Sanitizers, on the same targets (every library, program and test of the project links
# parallax_warnings; dependencies stay uninstrumented). float-cast-overflow is not part of
# GCC's "undefined" group, and it is the check for pixel indices that would wrap. Any report
# aborts the test (tools/test-sanitized.sh; suppressions for system libraries only live in
# tools/sanitizers/).
if(PARALLAX_SANITIZE)
  set(PX_SANITIZE_FLAGS -fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer
      -fno-sanitize-recover=undefined,float-cast-overflow)
  target_compile_options(parallax_warnings INTERFACE ${PX_SANITIZE_FLAGS})
  target_link_options(parallax_warnings INTERFACE ${PX_SANITIZE_FLAGS})
endif()

if(PARALLAX_FUZZ)
  # The readers and what they link, instrumented for coverage and sanitized: io's, the
  # stream's (frame messages, CURVE key files) and the sources' (the .pxlod cache) with the
  # stages those use (display, splat, LOD, scene); no renderer.
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PARALLAX_FUZZ needs clang (CC=clang CXX=clang++); tools/fuzz.sh sets it up")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
  add_subdirectory(src/core)
  add_subdirectory(src/display)
  add_subdirectory(src/splat)
  add_subdirectory(src/lod)
  add_subdirectory(src/scene)
  add_subdirectory(src/source)
  add_subdirectory(src/stream)
  add_subdirectory(io)
  add_subdirectory(tests/fuzz)
  return()
endif()

add_subdirectory(src)
add_subdirectory(io)
add_subdirectory(tools)

if(PARALLAX_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Benchmarks (tests/bench) when Google Benchmark is installed; ctest does not run them.
find_package(benchmark CONFIG QUIET)
if(benchmark_FOUND)
  add_subdirectory(tests/bench)
endif()
