# Whole frames: the frame renderer (frame_renderer.h), the warp plan it makes for either
# backend (warp_plan.h), the stages it runs on the CPU, MVR (mvr.h) and the warping methods
# (mdibr.h), point retracing (prr.h), over a frame's points (frame_points.h), and the backend interface
# (frame_backend.h).
add_library(px_render method.cpp mvr.cpp warp_plan.cpp mdibr.cpp prr.cpp prr_kernel_base.cpp frame_points.cpp frame_renderer.cpp)
target_link_libraries(px_render PUBLIC px_splat px_lod px_interleave px_holes px_warp PRIVATE px_scene TBB::tbb parallax_warnings)
# PRR's write kernels built three times, as the area warp (src/warp/CMakeLists.txt): the
# baseline and, where the compiler targets them (src/core's check), x86-64-v4 and x86-64-v3,
# chosen at run time (prr.cpp, prr_internal.h).
px_isa_build(px_render v4 PX_PRR_HAVE_V4 prr_kernel_v4.cpp)
px_isa_build(px_render v3 PX_PRR_HAVE_V3 prr_kernel_v3.cpp)
