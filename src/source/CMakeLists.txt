add_library(px_source frame_source.cpp accumulator.cpp large_scan.cpp copc_view.cpp copc_levels.cpp copc_loader.cpp)
# OpenVDB is private: only accumulator.cpp sees its headers (a minute to compile).
target_link_libraries(px_source PUBLIC px_scene px_core px_lod px_display px_io
                      PRIVATE OpenVDB::openvdb nlohmann_json::nlohmann_json TBB::tbb parallax_warnings)
