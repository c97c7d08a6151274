#!/usr/bin/env bash
# Quick start, first command: install what is missing, build (Release) and render the
# default scene (1,008,000 points) for the paper's display into out/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash tools/build.sh build Release
build/bin/parallax render --method mvr --out out --save-view 0,0 --save-view 40,40 --save-view 79,0 --save-view 79,79 "$@"
