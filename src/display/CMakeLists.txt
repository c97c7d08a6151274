add_library(px_display display.cpp view_reach.cpp)
target_link_libraries(px_display PUBLIC px_core glm::glm PRIVATE nlohmann_json::nlohmann_json parallax_warnings)
