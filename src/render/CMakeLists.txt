# Whole frames: the frame renderer (frame_renderer.h) and the stages it runs, MVR (mvr.h) and
# the warping methods (mdibr.h), over a frame's points (frame_points.h).
add_library(px_render method.cpp mvr.cpp warp_plan.cpp mdibr.cpp frame_points.cpp frame_renderer.cpp)
target_link_libraries(px_render PUBLIC px_splat px_lod px_interleave px_holes px_warp PRIVATE TBB::tbb parallax_warnings)
