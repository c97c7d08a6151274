add_library(px_eval metrics.cpp chart.cpp)
target_link_libraries(px_eval PUBLIC px_core PRIVATE parallax_warnings)
