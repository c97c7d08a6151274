#!/usr/bin/env bash
# Regenerates docs/images/viewer/ (docs/viewer.md): the preview model, eye sweeps through
# the paper display's EIA of the default scene and the dragon, and a Looking Glass quilt.
# Needs build/bin/parallax and .cache/data/dragon_vrip.ply (tools/fetch-data.sh).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cd "$root"
px=build/bin/parallax
py=/usr/bin/python3
img=docs/images/viewer
work=out/viewer
mkdir -p "$img" "$work"

$py tools/docs/viewer.py model "$img/model.png"

# The paper display's EIAs (3840 x 2160, 80 x 80 views of 48 x 27).
[ -s "$work/default/eia.png" ] || $px render --out "$work/default" --quiet
[ -s "$work/dragon/eia.png" ] || $px render --input .cache/data/dragon_vrip.ply --out "$work/dragon" --quiet

for scene in default dragon; do
  # Sideways at the viewing distance D = 2 m: the viewing zone is |X| <= D tan 20 deg = 0.728 m.
  items=()
  for x in -0.9 -0.7 -0.5 -0.3 -0.1 0.1 0.3 0.5 0.7 0.9; do
    $px preview --eia "$work/$scene/eia.png" --eye "$x,0,2" --scale 6 --out "$work/$scene/x_$x.png" >/dev/null
    items+=("X = $x m, Z = 2 m=$work/$scene/x_$x.png")
  done
  $py tools/docs/viewer.py sweep "$img/sweep_x_$scene.png" "$img/sweep_x_$scene.gif" "${items[@]}"
  # On the axis, nearer and farther than D.
  items=()
  for z in 0.25 0.5 1 2 8; do
    $px preview --eia "$work/$scene/eia.png" --eye "0,0,$z" --scale 6 --out "$work/$scene/z_$z.png" >/dev/null
    items+=("X = 0, Z = $z m=$work/$scene/z_$z.png")
  done
  # Off the axis and near: the left lenses show right views and the right ones fall out of the zone.
  for x in -0.1 0.1; do
    $px preview --eia "$work/$scene/eia.png" --eye "$x,0.05,0.3" --scale 6 --out "$work/$scene/near_$x.png" >/dev/null
    items+=("X = $x, Y = 0.05, Z = 0.3 m=$work/$scene/near_$x.png")
  done
  $py tools/docs/viewer.py sweep "$img/sweep_z_$scene.png" "$work/sweep_z_$scene.gif" "${items[@]}"
done

ls -l "$img"
