#include "core/cpu.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

namespace px {

StatusOr<IsaSetting> parse_isa_setting(const char* value) {
  if (!value || !*value) return IsaSetting::Best;
  if (std::strcmp(value, "baseline") == 0) return IsaSetting::Baseline;
  if (std::strcmp(value, "x86-64-v3") == 0) return IsaSetting::X86_64_V3;
  return Status::error(std::string("PARALLAX_ISA=") + value +
                       ": expected baseline or x86-64-v3, or unset for the CPU's best kernels");
}

IsaSetting isa_setting() {
  static const IsaSetting setting = [] {
    const StatusOr<IsaSetting> s = parse_isa_setting(std::getenv("PARALLAX_ISA"));
    if (!s.ok()) {
      // (a kernel may ask first from a worker thread: _Exit runs no destructors under it)
      std::fprintf(stderr, "parallax: %s\n", s.status().message().c_str());
      std::_Exit(2);
    }
    return s.value();
  }();
  return setting;
}

bool cpu_has_x86_64_v4() {
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
  static const bool yes = (__builtin_cpu_init(), __builtin_cpu_supports("x86-64-v4") > 0);
  return yes;
#else
  return false;
#endif
}

bool cpu_has_x86_64_v3() {
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
  static const bool yes = (__builtin_cpu_init(), __builtin_cpu_supports("x86-64-v3") > 0);
  return yes;
#else
  return false;
#endif
}

bool use_x86_64_v4() { return isa_setting() == IsaSetting::Best && cpu_has_x86_64_v4(); }

bool use_x86_64_v3() { return isa_setting() != IsaSetting::Baseline && cpu_has_x86_64_v3(); }

}  // namespace px
