// The GLSL sources of shaders/, built into the program (shaders/embed.cmake).
#pragma once

namespace px {

// The source of shaders/NAME (e.g. "present.frag"), or null when there is no such shader.
const char* shader_source(const char* name);

}  // namespace px
