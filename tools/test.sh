#!/usr/bin/env bash
# Quick start, second command: install what is missing, fetch the test data (cached in
# .cache/data), build and run the whole test suite with ctest.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash tools/build.sh build Release
bash tools/fetch-data.sh
ctest --test-dir build --output-on-failure -j"$(nproc)"
