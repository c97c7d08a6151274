add_executable(parallax main.cpp options.cpp backends.cpp report_json.cpp progress_line.cpp render_command.cpp lod_cache.cpp eval_command.cpp info_command.cpp convert_command.cpp
  bench_command.cpp view_command.cpp preview_command.cpp quilt_command.cpp serve_command.cpp
  keygen_command.cpp compare_command.cpp)
target_link_libraries(parallax PRIVATE px_window px_gl glfw px_stream px_render px_viewer px_source px_scene px_eval px_io CLI11::CLI11
  nlohmann_json::nlohmann_json TBB::tbb parallax_warnings)
