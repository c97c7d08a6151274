#!/usr/bin/env bash
# docs/usage.md's wall picture: one `parallax serve` of the dragon for a 2 x 1 wall of paper
# displays on loopback, and two panels, each `render --connect` with its tile's display; their
# EIAs side by side, scaled to a quarter, in docs/images/wall/wall_2x1.png (needs
# build/bin/parallax and tools/fetch-data.sh's dragon).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
px=build/bin/parallax
out=out/wall
mkdir -p "$out" docs/images/wall
panel='"lens_px": [80, 80], "fov_deg": 40, "viewing_distance_m": 2'
echo "{\"panel_px\": [7680, 2160], $panel, \"panel_width_m\": 0.6912}" > "$out/wall.json"
for at in 0 1; do
  echo "{\"panel_px\": [3840, 2160], $panel, \"panel_width_m\": 0.3456, \"tile\": {\"of\": [2, 1], \"at\": [$at, 0]}}" > "$out/tile$at.json"
done
port=$((20000 + RANDOM % 20000))
$px serve --input .cache/data/dragon_vrip.ply --display "$out/wall.json" --bind tcp://127.0.0.1:$port --fps 5 --turn 0 --quiet &
serve=$!
trap 'kill $serve 2>/dev/null || true' EXIT
for at in 0 1; do
  $px render --connect tcp://127.0.0.1:$port --connect-timeout 60 --display "$out/tile$at.json" --out "$out/panel$at" --quiet
done
/usr/bin/python3 - "$out/panel0/eia.png" "$out/panel1/eia.png" docs/images/wall/wall_2x1.png <<'PY'
import sys
import numpy as np
from skimage import io, transform
a, b = (io.imread(p)[..., :3] for p in sys.argv[1:3])
gap = np.full((a.shape[0], 16, 3), 255, np.uint8)  # a white bar where the panels meet, to show the border
both = np.concatenate([a, gap, b], axis=1)
small = transform.resize(both, (both.shape[0] // 4, both.shape[1] // 4), anti_aliasing=True)
io.imsave(sys.argv[3], (small * 255).round().astype(np.uint8), check_contrast=False)
PY
echo "wrote docs/images/wall/wall_2x1.png"
