add_library(px_source frame_source.cpp)
target_link_libraries(px_source PUBLIC px_scene px_core PRIVATE px_io parallax_warnings)
