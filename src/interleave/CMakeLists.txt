add_library(px_interleave interleave.cpp)
target_link_libraries(px_interleave PUBLIC px_display PRIVATE TBB::tbb parallax_warnings)
