# One library target per pipeline stage; each header is that stage's manual.
add_subdirectory(core)        # px_core: point cloud, image, status, timing
add_subdirectory(display)     # px_display: display model, camera array, projection
add_subdirectory(lod)         # px_lod: neighbourhoods (k-NN spacing, normals)
add_subdirectory(scene)       # px_scene: default scene, fitting, colour rules
add_subdirectory(splat)       # px_splat: CPU splatting of one view
add_subdirectory(interleave)  # px_interleave: views <-> EIA
add_subdirectory(render)      # px_render: whole frames (MVR)
