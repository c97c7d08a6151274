add_library(px_scene default_scene.cpp scene.cpp)
target_link_libraries(px_scene PUBLIC px_display PRIVATE px_lod parallax_warnings)
