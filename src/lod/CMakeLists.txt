# PCL and FLANN are private: only neighbors.cpp and lod_octree.cpp see their headers.
add_library(px_lod neighbors.cpp lod.cpp lod_octree.cpp lod_view.cpp)
target_link_libraries(px_lod PUBLIC px_core px_splat
  PRIVATE flann::flann_cpp OpenMP::OpenMP_CXX TBB::tbb ${PCL_COMMON_LIBRARIES} ${PCL_OCTREE_LIBRARIES} parallax_warnings)
target_include_directories(px_lod SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
