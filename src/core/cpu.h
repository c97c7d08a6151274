// What the CPU running the program can do, for kernels built twice (the x86-64 baseline and
// x86-64-v4) that choose their build at run time, and the setting that overrides the choice.
//
// PARALLAX_ISA (environment variable), read once, the first time a kernel chooses:
//   unset or empty  each kernel takes the best build this CPU runs;
//   baseline        only the x86-64 baseline builds: what a CPU without AVX-512 runs, so that
//                   a machine with AVX-512 tests the fallbacks (tools/test.sh runs the warp
//                   and LOD tests and the golden pixels once more so).
// Any other value is an error, so that a misspelt setting cannot pass the vector kernels off
// as the baseline ones: parallax says so in one line and exits 1 before any work; another
// program (a test, a benchmark) stops with that line and exit status 2 when a kernel first
// chooses.
#pragma once

#include "core/status.h"

namespace px {

enum class IsaSetting { Best, Baseline };

// The setting a PARALLAX_ISA value asks for (nullptr: unset), or an error naming the value.
StatusOr<IsaSetting> parse_isa_setting(const char* value);

// PARALLAX_ISA's setting for this process; an unknown value stops it (above).
IsaSetting isa_setting();

// Whether this CPU runs x86-64-v4 code (AVX-512 F/BW/CD/DQ/VL), whatever the setting: false
// off x86-64 and with compilers other than GCC (whose __builtin_cpu_supports knows the
// level's name). Tests of an x86-64-v4 kernel called directly ask this.
bool cpu_has_x86_64_v4();

// Whether a kernel built twice takes its x86-64-v4 build: the CPU runs it and PARALLAX_ISA
// allows it. Every run-time choice of a kernel's build asks this, and only this.
bool use_x86_64_v4();

}  // namespace px
