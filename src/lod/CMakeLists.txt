# PCL and FLANN are private: only neighbors.cpp sees their headers.
add_library(px_lod neighbors.cpp)
target_link_libraries(px_lod PUBLIC px_core
  PRIVATE flann::flann_cpp OpenMP::OpenMP_CXX TBB::tbb ${PCL_COMMON_LIBRARIES} parallax_warnings)
target_include_directories(px_lod SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
