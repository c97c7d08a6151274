# One library target per pipeline stage; each header is that stage's manual.
add_subdirectory(core)        # px_core: point cloud, image, status, timing
add_subdirectory(display)     # px_display: display model, camera array, projection
add_subdirectory(lod)         # px_lod: the level-of-detail octree and each view's choice of level
add_subdirectory(scene)       # px_scene: default scene, fitting, colour and radius rules, k-NN neighbourhoods
add_subdirectory(splat)       # px_splat: CPU splatting of one view
add_subdirectory(warp)        # px_warp: two-pass 1-D warping between views
add_subdirectory(holes)       # px_holes: hole filling from the previous frame or the first-frame rule
add_subdirectory(interleave)  # px_interleave: views <-> EIA
add_subdirectory(render)      # px_render: the frame renderer: whole frames by MVR, MDIBR and the baselines; the warp plan
add_subdirectory(source)      # px_source: frame sources (default scene, files, sequences) and placement
add_subdirectory(stream)      # px_stream: frames over ZeroMQ, Draco-compressed: the message, publisher, subscriber, stream source
add_subdirectory(eval)        # px_eval: SSIM, PSNR, evaluations and their pictures, bench
add_subdirectory(window)      # px_window: the window (GLFW, OpenGL) and frames rendered live for it
add_subdirectory(gl)          # px_gl: the GL backend: headless EGL context, compute shaders, every method on the GPU
add_subdirectory(viewer)      # px_viewer: what a viewer sees through the lenses (preview), Looking Glass quilts
