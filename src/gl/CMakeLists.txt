# The GL backend (docs/gpu.md): a headless OpenGL 4.5 context through EGL, the compute
# shaders of shaders/*.comp built in, the GL plumbing (buffers, dispatches, timestamp
# queries) and every method's stages on the GPU behind FrameBackend.
# EGL and GL come through libepoxy, which loads them only when a context is created, so
# linking this does not make the CPU backend need a GL driver.
find_package(PkgConfig REQUIRED)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
set(PX_COMPUTE_SHADERS ${PROJECT_SOURCE_DIR}/shaders/splat.comp ${PROJECT_SOURCE_DIR}/shaders/resolve.comp
    ${PROJECT_SOURCE_DIR}/shaders/interleave.comp ${PROJECT_SOURCE_DIR}/shaders/reference.comp
    ${PROJECT_SOURCE_DIR}/shaders/warp.comp ${PROJECT_SOURCE_DIR}/shaders/holes.comp ${PROJECT_SOURCE_DIR}/shaders/warp_resolve.comp
    ${PROJECT_SOURCE_DIR}/shaders/area_downsample.comp ${PROJECT_SOURCE_DIR}/shaders/area_split.comp
    ${PROJECT_SOURCE_DIR}/shaders/area_warp.comp ${PROJECT_SOURCE_DIR}/shaders/area_resolve.comp ${PROJECT_SOURCE_DIR}/shaders/prepare.comp
    ${PROJECT_SOURCE_DIR}/shaders/prr_bin.comp ${PROJECT_SOURCE_DIR}/shaders/prr_voxels.comp ${PROJECT_SOURCE_DIR}/shaders/prr_retrace.comp ${PROJECT_SOURCE_DIR}/shaders/prr_clear.comp ${PROJECT_SOURCE_DIR}/shaders/prr_args.comp
    ${PROJECT_SOURCE_DIR}/shaders/lod_keys.comp ${PROJECT_SOURCE_DIR}/shaders/lod_sort.comp ${PROJECT_SOURCE_DIR}/shaders/lod_scan.comp
    ${PROJECT_SOURCE_DIR}/shaders/lod_cells.comp ${PROJECT_SOURCE_DIR}/shaders/scene_motion.comp ${PROJECT_SOURCE_DIR}/shaders/warp_plan.comp
    ${PROJECT_SOURCE_DIR}/shaders/lod_select.comp)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/compute_shaders_embedded.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/compute_shaders_embedded.cpp "-DINPUTS=${PX_COMPUTE_SHADERS}"
          -DHEADER=gl/shaders.h -DFUNCTION=compute_shader_source -P ${PROJECT_SOURCE_DIR}/shaders/embed.cmake
  DEPENDS ${PX_COMPUTE_SHADERS} ${PROJECT_SOURCE_DIR}/shaders/embed.cmake VERBATIM)
add_library(px_gl context.cpp program.cpp resources.cpp share_group.cpp gl_backend.cpp gl_prr.cpp gpu_lod.cpp gpu_motion.cpp ${CMAKE_CURRENT_BINARY_DIR}/compute_shaders_embedded.cpp)
target_link_libraries(px_gl PUBLIC px_render px_scene PRIVATE PkgConfig::EPOXY TBB::tbb parallax_warnings)
