add_executable(parallax main.cpp render_command.cpp)
target_link_libraries(parallax PRIVATE px_render px_scene px_io CLI11::CLI11 nlohmann_json::nlohmann_json parallax_warnings)
