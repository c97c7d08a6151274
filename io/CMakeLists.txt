# io/: file formats. px_io reads and writes point clouds (cloud_io.h: PLY, Draco, PCD, LAS) and images (PNG).
add_library(px_io file_io.cpp cloud_io.cpp ply.cpp draco.cpp png_io.cpp)
target_include_directories(px_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(px_io PUBLIC px_core PRIVATE PNG::PNG draco::draco parallax_warnings)
