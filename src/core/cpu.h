// What the CPU running the program can do, for kernels built twice (the x86-64 baseline and
// x86-64-v4) that choose their build at run time.
#pragma once

namespace px {

// Whether this CPU runs x86-64-v4 code (AVX-512 F/BW/CD/DQ/VL): false off x86-64 and with
// compilers other than GCC (whose __builtin_cpu_supports knows the level's name).
inline bool cpu_has_x86_64_v4() {
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
  static const bool yes = (__builtin_cpu_init(), __builtin_cpu_supports("x86-64-v4") > 0);
  return yes;
#else
  return false;
#endif
}

}  // namespace px
