add_library(px_core cpu.cpp point_cloud.cpp)
target_include_directories(px_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(px_core PRIVATE parallax_warnings)
