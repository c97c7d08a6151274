add_library(px_render mvr.cpp)
target_link_libraries(px_render PUBLIC px_splat px_interleave PRIVATE TBB::tbb parallax_warnings)
