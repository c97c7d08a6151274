// What the CPU running the program can do, for kernels built for more than one instruction-set
// level (the x86-64 baseline and x86-64-v4; the area warp, the LOD's chunk keys and PRR's
// retrace x86-64-v3 too, where it pays: docs/performance.md) that choose their build at run
// time, and the setting that overrides the choice.
//
// PARALLAX_ISA (environment variable), read once, the first time a kernel chooses:
//   unset or empty  each kernel takes the best build this CPU runs;
//   x86-64-v3       at most the x86-64-v3 builds (AVX2, FMA, BMI2; no AVX-512): what most
//                   CPUs without AVX-512 run (Intel's laptop and desktop parts, AMD before
//                   Zen 4), so that a machine with AVX-512 tests them;
//   baseline        only the x86-64 baseline builds: what a CPU without AVX2 runs.
// tools/test.sh runs the warp, LOD and PRR tests and the golden pixels once more with each.
// Any other value is an error, so that a misspelt setting cannot pass the vector kernels off
// as the capped ones: parallax says so in one line and exits 1 before any work; another
// program (a test, a benchmark) stops with that line and exit status 2 when a kernel first
// chooses.
#pragma once

#include "core/status.h"

namespace px {

enum class IsaSetting { Best, X86_64_V3, Baseline };

// The setting a PARALLAX_ISA value asks for (nullptr: unset), or an error naming the value.
StatusOr<IsaSetting> parse_isa_setting(const char* value);

// PARALLAX_ISA's setting for this process; an unknown value stops it (above).
IsaSetting isa_setting();

// Whether this CPU runs x86-64-v4 code (AVX-512 F/BW/CD/DQ/VL), or x86-64-v3 code (AVX2,
// FMA, BMI1/2, F16C, LZCNT, MOVBE), whatever the setting: false off x86-64 and with
// compilers other than GCC (whose __builtin_cpu_supports knows the levels' names). Tests of a
// kernel's build called directly ask these.
bool cpu_has_x86_64_v4();
bool cpu_has_x86_64_v3();

// Whether a kernel takes its x86-64-v4 build: the CPU runs it and PARALLAX_ISA allows it.
bool use_x86_64_v4();
// Whether a kernel may take its x86-64-v3 build: the CPU runs it and PARALLAX_ISA allows it
// (true with use_x86_64_v4() too: a dispatch asks that first, then this, else the baseline).
// Every run-time choice of a kernel's build asks these, and only these.
bool use_x86_64_v3();

}  // namespace px
