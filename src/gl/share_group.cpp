#include "gl/share_group.h"

namespace px {

GlShareGroup::~GlShareGroup() {
  for (const std::shared_ptr<EiaSlot>& s : slots_) PX_ASSERT(s.use_count() == 1);  // (no handle outlives the group)
}

std::shared_ptr<GlShareGroup::EiaSlot> GlShareGroup::take_eia() {
  std::lock_guard lock(mutex_);
  // Held elsewhere: use_count above 1. A handle is dropped only after its frame was drawn and
  // the window's draw finished (Window::show_buffer ends with glFinish), so a free buffer is
  // no longer read by anyone.
  for (const std::shared_ptr<EiaSlot>& s : slots_)
    if (s.use_count() == 1) return s;
  slots_.push_back(std::make_shared<EiaSlot>());
  return slots_.back();
}

std::size_t GlShareGroup::eia_buffers() const {
  std::lock_guard lock(mutex_);
  return slots_.size();
}

}  // namespace px
