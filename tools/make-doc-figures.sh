#!/usr/bin/env bash
# Regenerates the pictures in docs/images/ from a fresh render (needs build/bin/parallax:
# run tools/quickstart.sh first).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
px=build/bin/parallax
$px render --out out/docs-default --save-view 0,0 --save-view 40,40 --save-view 79,79 --quiet
/usr/bin/python3 tools/docs/figures.py hero out/docs-default docs/images/default_scene.png
/usr/bin/python3 tools/docs/figures.py geometry docs/images/geometry.png
echo "wrote docs/images/default_scene.png docs/images/geometry.png"
