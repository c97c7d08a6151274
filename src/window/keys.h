// What the window's settings keys do to the live renderer's settings (docs/usage.md: the window's
// keys), apart from the window so that a test drives them without one.
#pragma once

#include <optional>

#include "render/render_settings.h"

namespace px {

// key (GLFW's code): M the next method (kMethods' order, the first after the last); [ and ] the
// level-of-detail tolerance halved and doubled, within 1/64 to 64 px, the level of detail
// turned on. nullopt: not a settings key.
std::optional<RenderSettings> settings_after_key(const RenderSettings& settings, int key);

}  // namespace px
