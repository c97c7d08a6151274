#!/usr/bin/env bash
# The stream end to end on this machine (docs/streaming.md): `parallax serve` and
# `parallax render --connect` on loopback, sharing the cores, for one frame size. The client
# renders a small display (8 x 8 views of 60 x 33, MDIBR) so that rendering is not what limits it.
# Usage: [CURVE=1] tools/stream-e2e.sh PARALLAX POINTS [FPS] [FRAMES] [--pre-encoded R] [serve options...]
# (CURVE=1: the stream encrypted and authenticated, keys made by `parallax keygen` for the run).
# WALL="C R c r": the panel is tile (c, r) of a C x R wall of those small displays (480 x 264
# pixels each, whole lenses): serve places the frames for the wall (its --display is the
# panel's tile, which names the wall; --chunk-points auto then picks the wall's 4096) and the
# panel renders its tile; WALL_DISPLAY=wall gives serve the whole wall as one display instead
# (the same placement and level of detail; auto then picks 65,536); DROP=off makes the
# panel decode every chunk (render --drop-chunks off) instead of dropping those outside its
# tile's views. The row then ends with the chunks decoded and skipped and the points decoded,
# each a frame (means over the frames decoded, a stall's frame decoded again among them).
# METHOD=mvr renders MVR instead of MDIBR (a panel drops more for MVR: no reference guard band).
# STAGES=1 ends the row with serve's other stages, medians a frame: make / level of detail /
# split ms.
# --pre-encoded R: first records R frames of the scene (`serve --record`, with the serve
# options, not timed), then serves them as they are (`serve --pre-encoded`, looping) instead
# of making and encoding each frame live.
# Prints one Markdown table row: points made, points sent (fewer with --display), source (live
# or pre-encoded), fps asked, fps sent, fps decoded, latency median and p99, decode ms, bytes
# per point sent, frames received / dropped / superseded / incomplete, render ms, the server's
# encode ms (median a frame), and the load average (1 minute) at the end.
set -euo pipefail
px=$1 points=$2 fps=${3:-30} frames=${4:-100}
shift $(( $# < 4 ? $# : 4 ))
record=0
if [[ ${1:-} == --pre-encoded ]]; then record=$2; shift 2; fi
work=$(mktemp -d)
serve=
trap '[[ -n $serve ]] && kill $serve 2>/dev/null; rm -rf "$work"' EXIT
port=$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
server_keys=() client_keys=()
if [ "${CURVE:-0}" = 1 ]; then
  "$px" keygen --out "$work/keys" --name panel >/dev/null
  server_keys=(--curve-keys "$work/keys") client_keys=(--curve-keys "$work/keys/panel")
fi
small='"panel_px": [480, 270], "lens_px": [8, 8], "fov_deg": 40, "viewing_distance_m": 2.0'
echo "{$small, \"panel_width_m\": 0.3456}" >"$work/small.json"
panel_display=$work/small.json wall_serve=() drop=()
if [[ -n ${WALL:-} ]]; then
  read -r cols rows col row <<<"$WALL"
  # (a tile holds whole lenses: 480 x 264, the same 60 x 33 views)
  wall=$(/usr/bin/python3 -c "print('\"panel_px\": [%d, %d], \"lens_px\": [8, 8], \"fov_deg\": 40, \"viewing_distance_m\": 2.0, \"panel_width_m\": %.4f' % (480 * $cols, 264 * $rows, 0.3456 * $cols))")
  echo "{$wall}" >"$work/wall.json"
  echo "{${small/270/264}, \"panel_width_m\": 0.3456, \"tile\": {\"of\": [$cols, $rows], \"at\": [$col, $row]}}" >"$work/tile.json"
  panel_display=$work/tile.json wall_serve=(--display "$work/tile.json")
  [[ ${WALL_DISPLAY:-} == wall ]] && wall_serve=(--display "$work/wall.json")
fi
[[ -n ${DROP:-} ]] && drop=(--drop-chunks "$DROP")
if (( record > 0 )); then
  "$px" serve --scene-points "$points" --record "$work/rec" --frames "$record" --quiet "${wall_serve[@]}" "$@"
  "$px" serve --input "$work/rec" --pre-encoded --bind "tcp://127.0.0.1:$port" --fps "$fps" "${server_keys[@]}" >"$work/serve.txt" 2>/dev/null &
  source=pre-encoded
else
  "$px" serve --scene-points "$points" --bind "tcp://127.0.0.1:$port" --fps "$fps" "${server_keys[@]}" "${wall_serve[@]}" "$@" >"$work/serve.txt" 2>/dev/null &
  source=live
fi
serve=$!
"$px" render --connect "tcp://127.0.0.1:$port" --connect-timeout 60 --display "$panel_display" \
  --method "${METHOD:-mdibr}" --frames "$frames" --out "$work/out" --quiet "${client_keys[@]}" "${drop[@]}"
kill -TERM "$serve"
wait "$serve" || true
serve=
/usr/bin/python3 - "$work/out/report.json" "$work/serve.txt" "$points" "$source" "$fps" "$(cut -d' ' -f1 /proc/loadavg)" "${WALL:-}" "${STAGES:-0}" <<'PY'
import json, re, statistics, sys
r = json.load(open(sys.argv[1]))
s = r["stream"]
serve = open(sys.argv[2]).read()
sent = re.search(r"\(([\d.]+) fps\)", serve)
made = re.search(r"([\d.]+) points made, ([\d.]+) sent, .*encode ([\d.]+) ms", serve)
stages = re.search(r"make ([\d.]+) ms, level of detail ([\d.]+) ms, split ([\d.]+) ms", serve)
render = statistics.median(f["ms"] for f in r["frame_reports"])
row = "| %s | %s | %s | %s | %s | %.1f | %.0f | %.0f | %.1f | %.2f | %d / %d / %d / %s | %.0f | %s | %s |" % (
    sys.argv[3], made.group(2) if made else "?", sys.argv[4], sys.argv[5], sent.group(1) if sent else "?", s["decoded_fps"],
    s["latency_ms"]["median"], s["latency_ms"]["p99"], s["decode_ms"]["median"], s["bytes_per_point"], s["received"],
    s["dropped"], s["superseded"], s.get("incomplete", "-"), render, made.group(3) if made else "?", sys.argv[6])
if sys.argv[7]:  # a wall's tile: what the panel decoded a frame
    n = max(1, s["decoded"] + s["stalls"])  # a stall decodes the last frame again (counted in the chunks)
    row += " %.1f / %.1f | %.0f |" % (s["chunks_decoded"] / n, s["chunks_skipped"] / n, s["points_decoded"] / n)
if sys.argv[8] == "1":  # STAGES=1: serve's other stages, medians a frame
    row += " %s / %s / %s |" % stages.groups() if stages else " ? |"
print(row)
PY
