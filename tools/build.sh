#!/usr/bin/env bash
# Installs what is missing, then configures and builds Parallax.
# Usage: tools/build.sh [BUILD_DIR] [CMAKE_BUILD_TYPE] [extra cmake args...]
# (defaults: build Release). The program lands in BUILD_DIR/bin/parallax.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-build}
type=${2:-Release}
shift $(( $# > 2 ? 2 : $# ))
bash "$root/tools/install-deps.sh"
cd "$root"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE="$type" "$@" >/dev/null
cmake --build "$build" -j"$(nproc)" -- --no-print-directory | grep -vE '^\[ *[0-9]+%\] (Building|Linking|Built)' || true
test -x "$build/bin/parallax"
