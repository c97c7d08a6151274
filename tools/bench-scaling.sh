#!/usr/bin/env bash
# How a frame's cost grows (issue 5): `parallax bench --json` for every case of three sweeps,
# one JSON (and the text summary, .txt) per case in OUT_DIR, then the figure and the tables.
#
#   tools/bench-scaling.sh [--build-dir DIR] [OUT_DIR] [FRAMES]
#
#   points-N.json    the default scene at N = 100000, 1008000, 2000000, 5000000 points
#                    (--scene-points), paper display
#   eia-WxH.json     the default scene on EIA 1920x1080, 3840x2160, 7680x4320, 80 x 80 views
#   grid-NxN.json    the default scene on 3840x2160 with 16, 40, 80, 100 views a side
#   memory.json      with MEMORY_FRAMES=N (N > 0): N frames of the default scene at the paper
#                    display, no warm-up, for rss_mb over the frames (1,000 take about 45 min
#                    at 2.5 s a frame)
#   scaling.png, scaling.md   tools/docs/figures.py scaling / scaling-table on OUT_DIR
#
# The paper display with the default scene belongs to all three sweeps: it runs once, as
# points-1008000.json, which is copied to eia-3840x2160.json and grid-80x80.json.
# OUT_DIR: default out/scaling. FRAMES: timed frames per case, default 3.
# Environment: PARALLAX (the program; default DIR/bin/parallax, DIR from --build-dir or
# BUILD_DIR, default build), WARMUP (untimed frames first, default 1), BENCH_ARGS (more
# bench options for every case, e.g. "--method mvr"), MEMORY_FRAMES (default 0: none).
# Progress goes to stderr; a failed case stops the script (exit 1).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${BUILD_DIR:-build}
if [ "${1:-}" = --build-dir ]; then
  build_dir=${2:?--build-dir needs a directory}
  shift 2
fi
out=${1:-out/scaling}
frames=${2:-3}
warmup=${WARMUP:-1}
memory_frames=${MEMORY_FRAMES:-0}
case $build_dir in /*) ;; *) build_dir=$root/$build_dir ;; esac
px=${PARALLAX:-$build_dir/bin/parallax}
read -r -a extra <<<"${BENCH_ARGS:-}"
if [ ! -x "$px" ]; then
  echo "bench-scaling: $px: no such program (build it: cmake --build $build_dir --target parallax, or set PARALLAX / --build-dir)" >&2
  exit 1
fi
case $frames in '' | *[!0-9]* | 0) echo "bench-scaling: FRAMES must be a positive integer (got '$frames')" >&2; exit 1 ;; esac
displays=$root/docs/displays
mkdir -p "$out"

case $memory_frames in '' | *[!0-9]*) echo "bench-scaling: MEMORY_FRAMES must be a number (got '$memory_frames')" >&2; exit 1 ;; esac
case $warmup in '' | *[!0-9]*) echo "bench-scaling: WARMUP must be a number (got '$warmup')" >&2; exit 1 ;; esac

# run_case NAME BENCH-OPTIONS...: bench into OUT/NAME.json and OUT/NAME.txt
cases_done=0
cases_total=11  # 9 run, 2 copied
[ "$memory_frames" -gt 0 ] && cases_total=12
start=$SECONDS
run_case() {
  local name=$1; shift
  local t0=$SECONDS n=$frames w=$warmup
  if [ "$name" = memory ]; then n=$memory_frames; w=0; fi
  cases_done=$((cases_done + 1))
  echo "bench-scaling: [$cases_done/$cases_total] $name: $n frame(s) after $w warm-up ($*)" >&2
  if ! "$px" bench --frames "$n" --warmup "$w" --json "$out/$name.json" "$@" ${extra[@]+"${extra[@]}"} >"$out/$name.txt"; then
    echo "bench-scaling: $name failed (bench $*)" >&2
    exit 1
  fi
  echo "bench-scaling: [$cases_done/$cases_total] $name: $(head -n 1 "$out/$name.txt" | sed 's/^[^:]*: //') ($((SECONDS - t0)) s)" >&2
}
copy_case() {  # copy_case FROM TO: the same case in another sweep
  cp "$out/$1.json" "$out/$2.json"
  cp "$out/$1.txt" "$out/$2.txt"
  cases_done=$((cases_done + 1))
  echo "bench-scaling: [$cases_done/$cases_total] $2: the same case as $1 (copied)" >&2
}

echo "bench-scaling: $px, $frames timed frame(s) after $warmup warm-up per case, into $out" >&2
rm -f "$out"/points-*.json "$out"/eia-*.json "$out"/grid-*.json "$out"/memory.json
for n in 100000 1008000 2000000 5000000; do
  run_case "points-$n" --display paper --scene-points "$n"
done
copy_case points-1008000 eia-3840x2160
run_case eia-1920x1080 --display "$displays/scaling-1920x1080-80x80-partial.json"
run_case eia-7680x4320 --display "$displays/scaling-7680x4320-80x80.json"
copy_case points-1008000 grid-80x80
run_case grid-16x16 --display "$displays/scaling-3840x2160-16x16.json"
run_case grid-40x40 --display "$displays/scaling-3840x2160-40x40.json"
run_case grid-100x100 --display "$displays/scaling-3840x2160-100x100-partial.json"
if [ "$memory_frames" -gt 0 ]; then
  run_case memory --display paper
fi
echo "bench-scaling: $cases_total cases ($((cases_total - 2)) run, 2 copied) in $((SECONDS - start)) s" >&2

py=/usr/bin/python3
if "$py" "$root/tools/docs/figures.py" scaling "$out" "$out/scaling.png" &&
   "$py" "$root/tools/docs/figures.py" scaling-table "$out" >"$out/scaling.md"; then
  echo "bench-scaling: wrote $out/scaling.png and $out/scaling.md" >&2
else
  echo "bench-scaling: the figure or the tables failed (the JSON files are in $out; needs $py with matplotlib)" >&2
  exit 1
fi
