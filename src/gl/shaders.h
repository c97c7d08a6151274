// The compute shaders of shaders/*.comp, built into the program (shaders/embed.cmake).
#pragma once

namespace px {

// The source of shaders/NAME (e.g. "splat.comp"), or null when there is no such shader.
const char* compute_shader_source(const char* name);

}  // namespace px
