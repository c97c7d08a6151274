// A GL test program's one context (GlContext: one per process), made on first use; a failure
// to make it fails the test that asked, in GlContext::create's words.
#pragma once

#include <memory>

#include <gtest/gtest.h>

#include "gl/context.h"

namespace px::test {

inline std::shared_ptr<GlContext> context() {
  static StatusOr<std::shared_ptr<GlContext>> ctx = GlContext::create();
  if (!ctx.ok()) ADD_FAILURE() << ctx.status().message();
  return ctx.ok() ? ctx.value() : nullptr;
}

}  // namespace px::test
