#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer (and LeakSanitizer):
# the project's own code instrumented (-DPARALLAX_SANITIZE=ON), built into build-asan at -O1
# with line tables (ccache as usual), then every ctest test, the command-line checks included.
# Any report fails its test. Suppressions (tools/sanitizers/) name system libraries only.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash tools/build.sh build-asan RelWithDebInfo -DPARALLAX_SANITIZE=ON -DPARALLAX_WARNINGS_AS_ERRORS=ON \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG"
bash tools/fetch-data.sh
supp="$root/tools/sanitizers"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$supp/ubsan.supp"
export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0"
# Every test runs as in the normal suite (the slowest, the command-line checks, took up to
# 272 s here, with another full build on the two cores); PX_HARD_CASES can lower or raise the number of random cases of
# tests/hard/property_test.cpp (60 by default).
ctest --test-dir build-asan --output-on-failure -j"$(nproc)" --output-junit ctest-junit.xml
