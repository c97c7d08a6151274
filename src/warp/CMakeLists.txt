add_library(px_warp warp.cpp)
target_link_libraries(px_warp PUBLIC px_core PRIVATE parallax_warnings)
