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
# intercept_tls_get_addr=0: GCC 12's runtime reads a dynamic TLS block that happens to start 16
# bytes into a page as one with a glibc 2.19 header, and LeakSanitizer's tracer then crashes at
# exit ("Tracer caught signal 11") in processes that dlopen libraries with TLS (Mesa's driver):
# by chance, in the GL and window tests. Dynamic TLS is still scanned, through each thread's DTV.
# ctest's sanitizers.dynamic_tls_at_exit fails without it.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1:intercept_tls_get_addr=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$supp/ubsan.supp"
export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0"
# Every test runs as in the normal suite (the slowest, the command-line checks, took up to
# 272 s here, with another full build on the two cores); PX_HARD_CASES can lower or raise the number of random cases of
# tests/hard/property_test.cpp (60 by default).
ctest --test-dir build-asan --output-on-failure -j"$(nproc)" --output-junit ctest-junit.xml
