# Google Benchmark programs (speed is measured here, never in timed tests; ctest does not
# run them). Real data fetched by tools/fetch-data.sh; benchmarks without it skip.
function(px_bench name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE benchmark::benchmark parallax_warnings ${PX_BENCH_LIBS})
  target_compile_definitions(${name} PRIVATE PX_DATA_DIR="${PROJECT_SOURCE_DIR}/.cache/data")
endfunction()

set(PX_BENCH_LIBS px_io)
px_bench(px_io_bench io_bench.cpp)             # the readers
target_compile_definitions(px_io_bench PRIVATE PX_LAZ_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data/laz")
set(PX_BENCH_LIBS px_lod px_render px_scene px_io TBB::tbb)
px_bench(px_lod_bench lod_bench.cpp)           # level-of-detail builders
set(PX_BENCH_LIBS px_splat px_warp px_interleave px_scene)
px_bench(px_render_bench render_bench.cpp)     # splatter, warp passes, interleave
# Not a Google Benchmark: the stream's table of bits, milliseconds and SSIM (docs/streaming.md).
add_executable(px_stream_sweep stream_sweep.cpp)
target_link_libraries(px_stream_sweep PRIVATE px_stream px_render px_eval px_source parallax_warnings)
# Not a Google Benchmark either: where a live stream's time goes, stage by stage (docs/streaming.md).
add_executable(px_stream_stages stream_stages.cpp)
target_link_libraries(px_stream_stages PRIVATE px_stream px_source px_lod px_io parallax_warnings)
# The EIA onto the window: read back and uploaded, or drawn from the GL buffer (under xvfb-run).
set(PX_BENCH_LIBS px_window px_gl)
px_bench(px_window_bench window_bench.cpp)
# Not a Google Benchmark: the streaming COPC writer on the synthetic terrain scan, 1 G points
# at depth 8 (docs/io-lod.md "COPC out"); the scan is the tests' too (tests/CMakeLists.txt).
if(NOT TARGET px_terrain_scan)
  add_library(px_terrain_scan STATIC ${PROJECT_SOURCE_DIR}/tests/support/terrain_scan.cpp)
  target_include_directories(px_terrain_scan PUBLIC ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(px_terrain_scan PUBLIC px_io PRIVATE TBB::tbb parallax_warnings)
endif()
add_executable(px_copc_terrain copc_terrain.cpp)
target_link_libraries(px_copc_terrain PRIVATE px_terrain_scan parallax_warnings)
