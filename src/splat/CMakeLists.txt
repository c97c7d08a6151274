add_library(px_splat splat.cpp)
target_link_libraries(px_splat PUBLIC px_display PRIVATE parallax_warnings)
