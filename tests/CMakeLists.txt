find_package(GTest REQUIRED)
include(GoogleTest)

add_library(px_test_support STATIC support/fixtures.cpp)
target_include_directories(px_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(px_test_support PUBLIC px_render px_display px_core GTest::gtest PRIVATE parallax_warnings)

# One test program per stage, mirroring src/ and io/.
function(px_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE px_test_support GTest::gtest_main parallax_warnings ${PX_TEST_LIBS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

set(PX_TEST_LIBS px_display glm::glm)
px_test(display_test display/display_test.cpp)
set(PX_TEST_LIBS px_interleave)
px_test(interleave_test interleave/interleave_test.cpp)
set(PX_TEST_LIBS px_warp)
px_test(warp_test warp/warp_test.cpp)
px_test(area_warp_test warp/area_warp_test.cpp)
set(PX_TEST_LIBS px_holes)
px_test(holes_test holes/holes_test.cpp)
set(PX_TEST_LIBS px_splat px_scene)
px_test(splat_test splat/splat_test.cpp)
set(PX_TEST_LIBS px_render px_scene px_io px_eval TBB::tbb)
px_test(render_test render/mvr_test.cpp render/mdibr_test.cpp render/dragon_test.cpp render/frame_renderer_test.cpp
        render/prr_test.cpp)
# Its own program: it replaces operator new to count allocations (support/counting_new.cpp:
# malloc inside, free in its operator delete, which GCC's -Wmismatched-new-delete misreads
# once inlined).
px_test(stream_test render/stream_test.cpp support/counting_new.cpp)
target_compile_options(stream_test PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-mismatched-new-delete>)
set(PX_TEST_LIBS px_source px_io px_lod px_eval)
px_test(source_test source/frame_source_test.cpp source/accumulator_test.cpp source/large_scan_test.cpp source/copc_view_test.cpp
        source/copc_loader_test.cpp source/copc_levels_test.cpp)
target_compile_definitions(source_test PRIVATE PX_LAZ_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data/laz")
set(PX_TEST_LIBS px_window px_source px_io)
px_test(window_test window/live_renderer_test.cpp)
# The window with the GL backend sharing its context (view --backend gl): needs an X server,
# so the whole program runs under Xvfb (Mesa's llvmpipe) as one test.
set(PX_TEST_LIBS px_window px_gl px_source px_io)
add_executable(window_gl_test window/window_gl_test.cpp)
target_link_libraries(window_gl_test PRIVATE px_test_support GTest::gtest_main parallax_warnings ${PX_TEST_LIBS})
add_test(NAME window.gl_shares_the_eia
         COMMAND xvfb-run -a -s "-screen 0 1280x1024x24" $<TARGET_FILE:window_gl_test>)
set_tests_properties(window.gl_shares_the_eia PROPERTIES TIMEOUT 300)
# Real data fetched by tools/fetch-data.sh (git-ignored cache).
target_compile_definitions(render_test PRIVATE PX_DATA_DIR="${PROJECT_SOURCE_DIR}/.cache/data")
# The Draco tests also encode meshes and other bitstreams with libdraco itself; the PCD
# tests write their files with PCL's own writer.
set(PX_TEST_LIBS px_io draco::draco pcl_io)
px_test(io_test io/ply_test.cpp io/png_test.cpp io/draco_test.cpp io/las_test.cpp io/pcd_test.cpp io/file_io_test.cpp)
target_compile_definitions(io_test PRIVATE PX_DATA_DIR="${PROJECT_SOURCE_DIR}/.cache/data"
                           PX_LAZ_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data/laz"
                           PX_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
# Its own program: OpenVDB's headers cost a minute a file; the tests write with OpenVDB itself.
set(PX_TEST_LIBS px_io OpenVDB::openvdb)
px_test(vdb_test io/vdb_test.cpp)
set(PX_TEST_LIBS px_eval TBB::tbb)
px_test(eval_test eval/metrics_test.cpp eval/host_cpu_test.cpp)
set(PX_TEST_LIBS px_scene)
px_test(scene_test scene/scene_test.cpp scene/neighbors_test.cpp scene/color_test.cpp)
set(PX_TEST_LIBS px_lod px_render px_scene px_io px_eval)
px_test(lod_test lod/lod_test.cpp)
target_compile_definitions(lod_test PRIVATE PX_DATA_DIR="${PROJECT_SOURCE_DIR}/.cache/data")
set(PX_TEST_LIBS px_viewer px_render px_interleave px_eval px_scene)
px_test(viewer_test viewer/viewer_test.cpp)
# Hard cases for numerical stability, through every rendering path (docs/robustness.md).
set(PX_TEST_LIBS px_render px_lod px_scene px_io px_eval px_warp TBB::tbb)
px_test(hard_test hard/hard_support.cpp hard/georef_test.cpp hard/camera_plane_test.cpp hard/depth_test.cpp
        hard/array_test.cpp hard/degenerate_test.cpp hard/property_test.cpp)

# The program as a user runs it: exit codes, one-line errors, files written whole.
add_test(NAME cli.errors_and_outputs
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.sh $<TARGET_FILE:parallax>)
# Its 830 checks took 57 s (Release) and up to 272 s (ASan, with another full build on the two
# cores) in this project's runs: the bound is for a hang, not for a loaded machine.
set_tests_properties(cli.errors_and_outputs PROPERTIES TIMEOUT 900)

# Golden pixels: small renders of every method hashed against tests/golden/golden.sha256,
# so that a change meant to move code changes no pixel (golden_test.sh --update rewrites it).
add_test(NAME golden.pixels
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/golden/golden_test.sh $<TARGET_FILE:parallax>)
set_tests_properties(golden.pixels PROPERTIES TIMEOUT 300)
# The kernels built per level (core/cpu.h: warp, area warp, LOD keys) take their x86-64-v4
# builds on a CPU with AVX-512, so the x86-64-v3 (AVX2) and baseline builds that other CPUs
# run would go untested here: the warp and LOD programs and the golden pixels once more with
# PARALLAX_ISA=x86-64-v3 and once more with PARALLAX_ISA=baseline. In the plain build only:
# the sanitized suite calls each build directly already (Warp.*BuildMatchesTheRule,
# AreaWarpViews.*KernelIs..., AreaWarpViews.BaselineBuild..., Lod.ChunkKeysOfEveryBuild...).
if(NOT PARALLAX_SANITIZE)
  foreach(isa baseline x86-64-v3)
    string(REPLACE "-" "_" name isa_${isa})
    foreach(program warp_test area_warp_test lod_test)
      add_test(NAME ${name}.${program} COMMAND ${program})
    endforeach()
    add_test(NAME ${name}.golden.pixels
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/golden/golden_test.sh $<TARGET_FILE:parallax>)
    set_tests_properties(${name}.warp_test ${name}.area_warp_test ${name}.lod_test ${name}.golden.pixels
                         PROPERTIES ENVIRONMENT PARALLAX_ISA=${isa} TIMEOUT 300)
  endforeach()
  # (and PRR's tests: its retrace's kernels, render/prr_internal.h, built for each level too)
  foreach(isa baseline x86-64-v3)
    string(REPLACE "-" "_" name isa_${isa})
    add_test(NAME ${name}.prr COMMAND render_test --gtest_filter=Prr.*)
    set_tests_properties(${name}.prr PROPERTIES ENVIRONMENT PARALLAX_ISA=${isa} TIMEOUT 300)
  endforeach()
endif()
# The sanitized suite's own options: LeakSanitizer at the exit of a process whose live threads
# hold a dlopen'd module's TLS (tests/sanitizers/dynamic_tls_at_exit.cpp: GCC 12's runtime
# crashed there by chance, in the GL and window tests; tools/test-sanitized.sh's
# intercept_tls_get_addr=0 is the cure, and this test fails without it).
if(PARALLAX_SANITIZE)
  add_library(px_dynamic_tls_module MODULE sanitizers/dynamic_tls_module.cpp)
  target_link_libraries(px_dynamic_tls_module PRIVATE parallax_warnings)
  add_executable(dynamic_tls_at_exit sanitizers/dynamic_tls_at_exit.cpp)
  target_link_libraries(dynamic_tls_at_exit PRIVATE Threads::Threads ${CMAKE_DL_LIBS} parallax_warnings)
  add_test(NAME sanitizers.dynamic_tls_at_exit COMMAND dynamic_tls_at_exit $<TARGET_FILE:px_dynamic_tls_module>)
endif()
# The same input and options through render, view, eval and bench: the same pictures, byte for byte.
add_test(NAME equality.commands
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/equality/equality_test.sh $<TARGET_FILE:parallax>)
set_tests_properties(equality.commands PROPERTIES TIMEOUT 600)  # (9-65 s measured, as the cli checks)
# The network stream on loopback (real ZeroMQ, real Draco; tests/stream).
set(PX_TEST_LIBS px_stream px_source TBB::tbb)
px_test(streaming_test stream/stream_test.cpp stream/curve_test.cpp stream/chunk_test.cpp)
set(PX_TEST_LIBS px_stream px_source px_io)
px_test(pre_encoded_test stream/pre_encoded_test.cpp)
# Its own program: it replaces operator new to count allocations (as stream_test above).
set(PX_TEST_LIBS px_stream)
px_test(stream_alloc_test stream/alloc_test.cpp support/counting_new.cpp)
target_compile_options(stream_alloc_test PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-mismatched-new-delete>)
# A wall's panels on one stream, each dropping the chunks outside its tile, through the renderer.
set(PX_TEST_LIBS px_stream px_source px_render px_lod px_eval)
px_test(wall_test stream/wall_test.cpp)
# The GL backend against the CPU (tests/gl; docs/gpu.md): headless EGL, llvmpipe in CI.
set(PX_TEST_LIBS px_gl px_render px_scene px_io px_eval)
px_test(gl_test gl/gl_test.cpp)
target_compile_definitions(gl_test PRIVATE PX_DATA_DIR="${PROJECT_SOURCE_DIR}/.cache/data")
# The per-frame level of detail built on the GPU against the CPU's builder (gl/gpu_lod.h).
px_test(gpu_lod_test gl/gpu_lod_test.cpp)
target_compile_definitions(gpu_lod_test PRIVATE PX_DATA_DIR="${PROJECT_SOURCE_DIR}/.cache/data")
# The default scene moved on the GPU against the host's motion (gl/gpu_motion.h).
set(PX_TEST_LIBS px_gl px_render px_scene px_source px_eval)
px_test(gpu_motion_test gl/gpu_motion_test.cpp)
target_compile_definitions(gpu_motion_test PRIVATE PX_DATA_DIR="${PROJECT_SOURCE_DIR}/.cache/data")
# Each view's level and chunks chosen on the GPU against the host's choice (shaders/lod_select.comp).
set(PX_TEST_LIBS px_gl px_render px_scene px_lod px_eval)
px_test(gpu_select_test gl/gpu_select_test.cpp)
# Every variant of every compute shader, the 64-bit splat's (KEY64) included, through glslang's
# reference compiler: the GL tests compile only the variants the driver has (llvmpipe: 49 of 53), and
# the test fails where the code compiles a variant the list misses.
add_test(NAME gl.shaders_validate_offline
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/gl/glslang_test.sh ${PROJECT_SOURCE_DIR}/shaders)
# docs/cli.md is every command's --help (tools/docs/cli.sh): stale when an option changes.
add_test(NAME docs.cli_is_current COMMAND bash ${PROJECT_SOURCE_DIR}/tools/docs/cli.sh $<TARGET_FILE:parallax> --check)
# LAZ (io/laz.h, io/laz_writer.h): every LAZ file of ../shared/data/laz (MANIFEST.tsv) decoded to
# its .las twin's records and to the laz-perf oracle's sha256, and written back. Test tools:
# laz_records decodes one file and times it, las_to_laz writes LAZ files of our own.
set(PX_TEST_LIBS px_io)
px_test(laz_test io/laz_test.cpp io/copc_test.cpp)
target_compile_definitions(laz_test PRIVATE PX_LAZ_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data/laz")
# HTTP range reads (io/http_file.h) against Debian's lighttpd, started by the test on a loopback port.
px_test(http_file_test io/http_file_test.cpp)
target_compile_definitions(http_file_test PRIVATE PX_LAZ_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data/laz")
# The LAS and LAZ writer (io/las_writer.h): the data's files round-trip; npm laz-perf@0.0.7
# (tools/fetch-data.sh installs it into .cache/npm; io/laz_perf_read.cjs, run by node) reads what it writes.
px_test(las_write_test io/las_write_test.cpp)
target_compile_definitions(las_write_test PRIVATE PX_LAZ_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data/laz"
                           PX_LAZ_ORACLE="${CMAKE_CURRENT_SOURCE_DIR}/io/laz_perf_read.cjs"
                           PX_LAZ_PERF_MODULES="${PROJECT_SOURCE_DIR}/.cache/npm/node_modules")
# The COPC writer (io/copc_writer.h): written files read back through the hierarchy, by the
# laz-perf oracle, and shown in part by source/copc_view.h.
set(PX_TEST_LIBS px_source px_io px_lod px_eval px_render)
px_test(copc_write_test io/copc_write_test.cpp)
# The streaming writer's tests write the synthetic terrain scan (support/terrain_scan.h, the
# 1 G-point benchmark's scene: tests/bench/copc_terrain.cpp) and read it with `parallax info`.
add_library(px_terrain_scan STATIC support/terrain_scan.cpp)
target_include_directories(px_terrain_scan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(px_terrain_scan PUBLIC px_io PRIVATE TBB::tbb parallax_warnings)
target_link_libraries(copc_write_test PRIVATE px_terrain_scan)
target_compile_definitions(copc_write_test PRIVATE PX_PARALLAX="$<TARGET_FILE:parallax>")
add_dependencies(copc_write_test parallax)
target_compile_definitions(copc_write_test PRIVATE PX_LAZ_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data/laz"
                           PX_LAZ_ORACLE="${CMAKE_CURRENT_SOURCE_DIR}/io/laz_perf_read.cjs"
                           PX_COPC_JS_READ="${CMAKE_CURRENT_SOURCE_DIR}/io/copc_js_read.cjs"
                           PX_LAZ_PERF_MODULES="${PROJECT_SOURCE_DIR}/.cache/npm/node_modules")
add_executable(laz_records io/laz_records.cpp)
target_include_directories(laz_records PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(laz_records PRIVATE px_io Threads::Threads parallax_warnings)
add_executable(las_to_laz io/las_to_laz.cpp)
target_include_directories(las_to_laz PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(las_to_laz PRIVATE px_io parallax_warnings)
