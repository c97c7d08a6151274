add_library(px_source frame_source.cpp accumulator.cpp)
# OpenVDB is private: only accumulator.cpp sees its headers (a minute to compile).
target_link_libraries(px_source PUBLIC px_scene px_core PRIVATE px_io px_lod OpenVDB::openvdb parallax_warnings)
