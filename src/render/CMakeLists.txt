# Whole frames: the frame renderer (frame_renderer.h), the warp plan it makes for either
# backend (warp_plan.h), the stages it runs on the CPU, MVR (mvr.h) and the warping methods
# (mdibr.h), point retracing (prr.h), over a frame's points (frame_points.h), and the backend interface
# (frame_backend.h).
add_library(px_render method.cpp mvr.cpp warp_plan.cpp mdibr.cpp prr.cpp frame_points.cpp frame_renderer.cpp)
target_link_libraries(px_render PUBLIC px_splat px_lod px_interleave px_holes px_warp PRIVATE TBB::tbb parallax_warnings)
