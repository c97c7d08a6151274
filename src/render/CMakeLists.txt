add_library(px_render mvr.cpp mdibr.cpp frame_points.cpp)
target_link_libraries(px_render PUBLIC px_splat px_lod px_interleave px_holes PRIVATE px_warp TBB::tbb parallax_warnings)
