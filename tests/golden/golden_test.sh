#!/usr/bin/env bash
# Golden pixels: small renders of every method through the program, hashed and compared with
# tests/golden/golden.sha256, so that a change meant to move code changes no pixel.
#   golden_test.sh PARALLAX            compare (the ctest "golden.pixels")
#   golden_test.sh PARALLAX --update   rewrite golden.sha256 (only for a change meant to move pixels)
# Covered (at --quality high and --radii auto unless named): each method (PRR among them) on the animated default scene (frames 0-2, so hole filling from the
# previous frame, and --save-view), a file sequence (three PLY files, one a frame), a still
# file rendered twice, --first-frame, every point (--lod-tolerance 0), --fit none, and
# eval's per-method scores, heat maps and worst views. What is hashed is the PNG files and
# eval's SSIM / PSNR figures; timings are not.
set -u
px=$1
mode=${2:-}
here=$(cd "$(dirname "$0")" && pwd)
golden="$here/golden.sha256"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# 24 x 13 lenses of 8 x 8 pixels (64 views), a partial lens row at the bottom.
cat >"$work/display.json" <<JSON
{"panel_px": [192, 108], "lens_px": [8, 8], "fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": 0.3456}
JSON
# Three frames of a small coloured cloud (a wavy sheet in front of a plane) as ASCII PLY.
mkdir -p "$work/seq"
for f in 0 1 2; do
  awk -v f="$f" 'BEGIN {
    n = 0
    for (i = 0; i < 60; i++) for (j = 0; j < 40; j++) n += 2
    print "ply"; print "format ascii 1.0"; print "element vertex " n
    print "property float x"; print "property float y"; print "property float z"
    print "property uchar red"; print "property uchar green"; print "property uchar blue"; print "end_header"
    for (i = 0; i < 60; i++) for (j = 0; j < 40; j++) {
      x = i / 60.0; y = j / 60.0
      printf "%.6f %.6f %.6f %d %d %d\n", x, y, 0.15 * sin(6 * x + 0.4 * f) + 0.1, (i * 4) % 256, (j * 6) % 256, 128
      printf "%.6f %.6f %.6f %d %d %d\n", x, y, -0.1, ((i + j) % 2) * 200 + 30, 60, 60
    }
  }' >"$work/seq/frame_$f.ply"
done

run() {  # run NAME ARGS...: a render into $work/NAME
  local name=$1; shift
  local quality=(--quality high) radii=(--radii auto)
  case " $* " in *" --quality "*) quality=() ;; esac
  case " $* " in *" --radii "*) radii=() ;; esac
  if ! "$px" render --quiet --display "$work/display.json" "${quality[@]}" "${radii[@]}" --out "$work/$name" "$@" 2>"$work/stderr"; then
    echo "FAIL: $name: parallax render $* failed: $(cat "$work/stderr")" >&2
    exit 1
  fi
}

small=(--scene-points 20000)
for m in mvr mdibr mdibr-noholes dibr mdibr-paper prr; do
  run "scene_$m" "${small[@]}" --method "$m" --frames 3 --save-frames --save-view 0,0 --save-view 3,5 --save-view 7,7
done
run seq_mvr --input "$work/seq" --method mvr --save-frames
run seq_mdibr --input "$work/seq/frame_*.ply" --method mdibr --save-frames --save-view 2,6
run still_mdibr --input "$work/seq/frame_1.ply" --method mdibr --frames 2 --save-frames
run still_mvr_fit_none --input "$work/seq/frame_1.ply" --method mvr --fit none
run first_frame "${small[@]}" --method mdibr --first-frame 4 --frames 2 --save-frames
run every_point "${small[@]}" --method mdibr --lod-tolerance 0 --frames 2 --save-frames --save-view 4,4
run supersample2 "${small[@]}" --method mvr --supersample 2 --save-view 1,1
# Fast quality (the live setting, render's default; every other case pins high).
for m in mdibr dibr; do
  run "scene_${m}_fast" "${small[@]}" --method "$m" --quality fast --frames 3 --save-frames --save-view 3,5
done

if ! "$px" eval --quiet --display "$work/display.json" "${small[@]}" --quality high --views-sample 16 --methods mvr,mdibr,mdibr-noholes,dibr,mdibr-paper \
    --sweep 1,2 --out "$work/eval" 2>"$work/stderr"; then
  echo "FAIL: eval failed: $(cat "$work/stderr")" >&2
  exit 1
fi
# eval's scores, one line per method, without the timings.
/usr/bin/python3 - "$work/eval/quality.json" >"$work/eval/scores.txt" <<'PY'
import json, sys
q = json.load(open(sys.argv[1]))
for name in sorted(q["methods"]):
    m = q["methods"][name]
    views = " ".join("%d,%d:%.9f/%.6f" % (v["a"], v["b"], v["ssim"], v["psnr"]) for v in m.get("views", []))
    print(name, "%.9f %.9f %.9f %.6f" % (m["ssim_mean"], m["ssim_min"], m["ssim_p5"], m["psnr_mean"]),
          m["points_splatted"], views)
PY
rm -f "$work/eval/speed_vs_error.png" "$work/eval/speed_vs_error.csv" "$work/eval/quality.json"

(cd "$work" && find . -name '*.png' -o -name 'scores.txt' | LC_ALL=C sort | xargs sha256sum) >"$work/actual.sha256"
if [ "$mode" = --update ]; then
  cp "$work/actual.sha256" "$golden"
  echo "golden: wrote $(wc -l <"$golden") hashes to $golden"
  exit 0
fi
if diff -u "$golden" "$work/actual.sha256" >"$work/diff"; then
  echo "golden: $(wc -l <"$golden") files identical"
  echo "1 passed, 0 failed"
  exit 0
fi
echo "FAIL: golden pixels changed (- expected, + actual):" >&2
grep '^[-+]\.' "$work/diff" >&2 || cat "$work/diff" >&2
if grep -q scores.txt "$work/diff"; then
  echo "eval scores now:" >&2
  cat "$work/eval/scores.txt" >&2
fi
echo "0 passed, 1 failed"
exit 1
