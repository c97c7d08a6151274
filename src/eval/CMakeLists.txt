# Measurement: image metrics and the pictures (metrics, chart), an evaluation of methods
# against the ground truth (evaluation), timing whole frames (bench).
add_library(px_eval metrics.cpp chart.cpp evaluation.cpp bench.cpp host_cpu.cpp)
target_link_libraries(px_eval PUBLIC px_core px_render px_source PRIVATE TBB::tbb parallax_warnings)
