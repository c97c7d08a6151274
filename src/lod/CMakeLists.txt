# One file a builder (lod.cpp chooses one), the cells they share in lod_cells.cpp.
# PCL is private: only lod_octree.cpp sees its headers.
add_library(px_lod lod.cpp lod_cells.cpp lod_hash.cpp lod_sort.cpp lod_chunk_keys_base.cpp lod_streaming.cpp
  lod_octree.cpp lod_view.cpp)
target_link_libraries(px_lod PUBLIC px_core px_splat
  PRIVATE TBB::tbb ${PCL_COMMON_LIBRARIES} ${PCL_OCTREE_LIBRARIES} parallax_warnings)
target_include_directories(px_lod SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
# The chunk keys built for each level, as the warp kernels (src/warp/CMakeLists.txt): the
# baseline and, where the compiler targets them (src/core's checks), x86-64-v4 and x86-64-v3,
# chosen at run time (lod_sort.cpp chunk_keys_build). All without contraction into FMA, so
# they round alike.
set_source_files_properties(lod_chunk_keys_base.cpp lod_chunk_keys_v3.cpp lod_chunk_keys_v4.cpp
  PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
px_isa_build(px_lod v4 PX_LOD_HAVE_V4 lod_chunk_keys_v4.cpp)
px_isa_build(px_lod v3 PX_LOD_HAVE_V3 lod_chunk_keys_v3.cpp)
