# The window: GLFW + OpenGL 3.3 through libepoxy (4.5 through EGL when it shares the GL
# backend's objects), shaders from shaders/ built in, and the
# frames rendered on a thread of their own (live_renderer.h, no GL).
find_package(glfw3 3.3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
set(PX_SHADERS ${PROJECT_SOURCE_DIR}/shaders/present.vert ${PROJECT_SOURCE_DIR}/shaders/present.frag)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/shaders_embedded.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/shaders_embedded.cpp "-DINPUTS=${PX_SHADERS}"
          -P ${PROJECT_SOURCE_DIR}/shaders/embed.cmake
  DEPENDS ${PX_SHADERS} ${PROJECT_SOURCE_DIR}/shaders/embed.cmake VERBATIM)
add_library(px_window window.cpp live_renderer.cpp keys.cpp screen.cpp ${CMAKE_CURRENT_BINARY_DIR}/shaders_embedded.cpp)
target_link_libraries(px_window PUBLIC px_render px_source px_viewer PRIVATE glfw PkgConfig::EPOXY Threads::Threads parallax_warnings)
