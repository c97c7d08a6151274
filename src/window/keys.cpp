#include "window/keys.h"

#include <GLFW/glfw3.h>

#include <algorithm>
#include <iterator>

namespace px {

std::optional<RenderSettings> settings_after_key(const RenderSettings& settings, int key) {
  RenderSettings s = settings;
  switch (key) {
    case GLFW_KEY_LEFT_BRACKET: case GLFW_KEY_RIGHT_BRACKET:
      s.lod.enabled = true;
      s.lod.view.tolerance_px = std::clamp(s.lod.view.tolerance_px * (key == GLFW_KEY_RIGHT_BRACKET ? 2.0 : 0.5), 1.0 / 64, 64.0);
      return s;
    case GLFW_KEY_M: s.method = kMethods[(std::size_t(s.method) + 1) % std::size(kMethods)]; return s;
    default: return std::nullopt;
  }
}

}  // namespace px
