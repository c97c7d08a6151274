add_library(px_holes holes.cpp)
target_link_libraries(px_holes PUBLIC px_warp PRIVATE parallax_warnings)
