# Google Benchmark programs (not run by ctest): build/bin/px_io_bench for the readers.
add_executable(px_io_bench io_bench.cpp)
target_link_libraries(px_io_bench PRIVATE px_io benchmark::benchmark parallax_warnings)
# Real data fetched by tools/fetch-data.sh (git-ignored cache); benchmarks without it skip.
target_compile_definitions(px_io_bench PRIVATE PX_DATA_DIR="${PROJECT_SOURCE_DIR}/.cache/data")
