# PCL and FLANN are private: only neighbors.cpp sees their headers.
add_library(px_scene default_scene.cpp scene.cpp color.cpp neighbors.cpp)
target_link_libraries(px_scene PUBLIC px_display
  PRIVATE flann::flann_cpp OpenMP::OpenMP_CXX TBB::tbb ${PCL_COMMON_LIBRARIES} parallax_warnings)
target_include_directories(px_scene SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
