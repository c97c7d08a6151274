add_library(px_viewer preview.cpp quilt.cpp)
target_link_libraries(px_viewer PUBLIC px_render px_display px_interleave px_core PRIVATE parallax_warnings)
