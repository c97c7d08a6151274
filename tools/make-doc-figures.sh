#!/usr/bin/env bash
# Regenerates the pictures in docs/images/ from fresh renders (needs build/bin/parallax:
# run tools/quickstart.sh first, and tools/fetch-data.sh for the dragon).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
px=build/bin/parallax
py=/usr/bin/python3
fig=docs/displays/figure-9x9-480x270.json  # 9 x 9 views of 480 x 270 over the paper's 40 degrees

# README: the default scene's EIA and three of its views.
$px render --method mvr --out out/docs-default --save-view 0,0 --save-view 40,40 --save-view 79,79 --quiet
$py tools/docs/figures.py hero out/docs-default docs/images/default_scene.png
$py tools/docs/figures.py geometry docs/images/geometry.png
$py tools/docs/architecture.py docs/images/architecture.png

# docs/mdibr.md: one dragon view (3, 5) by every method.
for m in mvr mdibr mdibr-paper mdibr-noholes dibr; do
  $px render --input .cache/data/dragon_vrip.ply --display $fig --method $m --save-view 3,5 --out out/fig-methods/$m --quiet
done
$py tools/docs/figures.py methods docs/images/methods_dragon.png view_3_5.png \
  "Stanford dragon, view (3, 5) of 9 x 9 at 480 x 270" out/fig-methods/{mvr,mdibr,mdibr-paper,mdibr-noholes,dibr}

# docs/mdibr.md: hole filling over frames (default scene, frame 2; its torus and cubes hide
# parts of the backdrop from all four references): no filling, the first-frame rule, and
# the previous-frame rule after frames 0 and 1.
$px render --display $fig --method mvr --first-frame 2 --save-view 8,4 --out out/fig-holes/mvr --quiet
$px render --display $fig --method mdibr-noholes --first-frame 2 --save-view 8,4 --out out/fig-holes/noholes --quiet
$px render --display $fig --method mdibr --first-frame 2 --save-view 8,4 --out out/fig-holes/first-frame --quiet
$px render --display $fig --method mdibr --frames 3 --save-view 8,4 --out out/fig-holes/previous-frame --quiet
$py tools/docs/figures.py methods docs/images/holes_frames.png view_8_4.png \
  "Default scene, frame 2, view (8, 4) of 9 x 9 at 480 x 270: MDIBR hole filling" \
  out/fig-holes/{mvr,noholes,first-frame,previous-frame}
# docs/io-lod.md: the dragon at the paper display (48 x 27 views), MVR from every point
# against MVR from the level of detail at three tolerances (view pixels).
for t in 0 0.25 0.5 1; do
  $px render --input .cache/data/dragon_vrip.ply --method mvr --lod-tolerance $t --save-view 40,40 --out out/fig-lod/lod-$t --quiet
done
rm -rf out/fig-lod/every-point && mv out/fig-lod/lod-0 out/fig-lod/every-point
$py tools/docs/figures.py methods docs/images/lod_dragon.png view_40_40.png \
  "Stanford dragon, view (40, 40) of the paper display (48 x 27): level of detail at 0.25, 0.5, 1 px" \
  out/fig-lod/{every-point,lod-0.25,lod-0.5,lod-1}

# docs/performance.md: the benchmarked settings at the paper display's own view size
# (48 x 27): MDIBR and MVR from the level of detail beside MVR from every point (the ground
# truth), in the view where eval found MDIBR worst, for the default scene and the dragon.
for scene in default dragon; do
  if [ $scene = default ]; then in=(); v=23,60; else in=(--input .cache/data/dragon_vrip.ply); v=45,75; fi
  $px render "${in[@]}" --method mvr --lod-tolerance 0 --save-view $v --out out/fig-perf/$scene/mvr --quiet
  $px render "${in[@]}" --method mvr --save-view $v --out out/fig-perf/$scene/mvr-lod --quiet
  $px render "${in[@]}" --method mdibr --save-view $v --out out/fig-perf/$scene/mdibr --quiet
  $px render "${in[@]}" --method mdibr-noholes --save-view $v --out out/fig-perf/$scene/mdibr-noholes --quiet
  $py tools/docs/figures.py methods docs/images/perf/${scene}48_view.png view_${v/,/_}.png \
    "$scene, view ($v) of the paper display (48 x 27), one frame: the benchmarked settings" \
    out/fig-perf/$scene/{mvr,mvr-lod,mdibr,mdibr-noholes}
done

# docs/robustness.md: two hard cases, as the tests render them (tests/hard/depth_test.cpp
# writes the views when PX_ROBUSTNESS_FIGURES names a directory).
rm -rf out/fig-robustness
PX_ROBUSTNESS_FIGURES=out/fig-robustness build/bin/hard_test \
  --gtest_filter='Depth.SurfacesOneMillimetreApart*:Depth.FromTheNearPlaneToTenKilometres' >/dev/null
$py tools/docs/figures.py robustness out/fig-robustness docs/images/robustness/depth.png
echo "wrote docs/images/{default_scene,geometry,methods_dragon,holes_frames,lod_dragon}.png, docs/images/perf/{default,dragon}48_view.png, docs/images/robustness/depth.png"
