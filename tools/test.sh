#!/usr/bin/env bash
# Quick start, second command: install what is missing, fetch the test data (cached in
# .cache/data), build (warnings in the project's code are errors) and run the whole test
# suite with ctest; then the same suite under AddressSanitizer + UndefinedBehaviorSanitizer
# (tools/test-sanitized.sh, build-asan/). PARALLAX_SKIP_SANITIZED=1 runs the first part only.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash tools/build.sh build Release -DPARALLAX_WARNINGS_AS_ERRORS=ON
bash tools/fetch-data.sh
ctest --test-dir build --output-on-failure -j"$(nproc)"
if [ "${PARALLAX_SKIP_SANITIZED:-0}" != 1 ]; then
  bash tools/test-sanitized.sh
fi
