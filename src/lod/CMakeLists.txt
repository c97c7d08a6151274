# PCL is private: only lod_octree.cpp sees its headers.
add_library(px_lod lod.cpp lod_octree.cpp lod_view.cpp)
target_link_libraries(px_lod PUBLIC px_core px_splat
  PRIVATE TBB::tbb ${PCL_COMMON_LIBRARIES} ${PCL_OCTREE_LIBRARIES} parallax_warnings)
target_include_directories(px_lod SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
