#!/usr/bin/env bash
# The same input with the same options through every command that renders gives the same
# pictures, byte for byte: render's EIA and --save-view, view's screenshot (Xvfb), eval's saved
# views and bench's last frame (--save-eia). Covered: the animated default scene and a still file
# without radii (bench --still), at --quality high and fast, MDIBR and MVR, and the file with
# options other than the defaults (--radii auto: the level of detail's radii; --guard-band off,
# --lod-method octree, --supersample 3).
#   equality_test.sh PARALLAX
set -u
px=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pass=0
failures=0

# 24 x 13 lenses of 8 x 8 pixels (64 views), a partial lens row at the bottom (golden_test.sh's).
cat >"$work/display.json" <<JSON
{"panel_px": [192, 108], "lens_px": [8, 8], "fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": 0.3456}
JSON
# A wavy coloured sheet in front of a plane, 80,000 random points, ASCII PLY without radii:
# dense enough for this display that --radii auto leaves the radii to the level of detail's
# cells (no level 0), sparse enough that its pictures differ from --radii knn's (every view).
awk 'BEGIN {
  srand(3)
  print "ply"; print "format ascii 1.0"; print "element vertex 80000"
  print "property float x"; print "property float y"; print "property float z"
  print "property uchar red"; print "property uchar green"; print "property uchar blue"; print "end_header"
  for (k = 0; k < 40000; k++) {
    x = rand(); y = 0.6 * rand()
    printf "%.6f %.6f %.6f %d %d %d\n", x, y, 0.15 * sin(6 * x + 0.4) + 0.1, int(x * 500) % 256, int(y * 700) % 256, 128
    x = rand(); y = 0.6 * rand()
    printf "%.6f %.6f %.6f %d %d %d\n", x, y, -0.1, ((int(x * 30) + int(y * 30)) % 2) * 200 + 30, 60, 60
  }
}' >"$work/sheet.ply"

same() {  # same NAME A B: the two files exist and are equal byte for byte
  if [ -s "$2" ] && [ -s "$3" ] && cmp -s "$2" "$3"; then
    pass=$((pass + 1))
  else
    echo "FAIL: $1: $(basename "$2") and $(basename "$3") differ (or one is missing)" >&2
    failures=$((failures + 1))
  fi
}
ran() {  # ran NAME COMMAND...: the command exits 0
  local name=$1; shift
  if ! "$@" >/dev/null 2>"$work/stderr"; then
    echo "FAIL: $name: $* failed: $(cat "$work/stderr")" >&2
    failures=$((failures + 1))
    return 1
  fi
}

# case_ NAME METHOD INPUT-OPTIONS... -- RENDER-OPTIONS...: every command, the same options
# (eval takes the method as --methods).
case_() {
  local name=$1 method=$2; shift 2
  local input=() opts=()
  while [ "$1" != -- ]; do input+=("$1"); shift; done
  shift
  opts=("$@")
  local d="$work/$name" base=(--display "$work/display.json" "${input[@]}" "${opts[@]}")
  local common=("${base[@]}" --method "$method") still=()
  case " ${input[*]} " in *" --input "*) still=(--still) ;; esac
  mkdir -p "$d"
  # Frame 0: render's EIA and views 3,5 and 4,4 (where the guard band shows); eval's (MVR with
  # the level of detail: mvr-lod).
  ran "$name: render" "$px" render --quiet "${common[@]}" --save-view 3,5 --save-view 4,4 --out "$d/render1" || return
  ran "$name: eval" "$px" eval --quiet "${base[@]}" --methods "$method" --sweep '' --views-sample 1 --save-view 3,5 --save-view 4,4 \
    --out "$d/eval" || return
  local case_name=$method v
  [ "$method" = mvr ] && case_name=mvr-lod
  for v in 3_5 4_4; do
    same "$name: eval's view $v is render's" "$d/render1/view_$v.png" "$d/eval/saved/$case_name/view_$v.png"
  done
  # Two frames (the second fills holes from the first): render, view's screenshot, bench's last.
  ran "$name: render --frames 2" "$px" render --quiet "${common[@]}" --frames 2 --out "$d/render2" || return
  if ran "$name: view" xvfb-run -a -s "-screen 0 1280x1024x24" "$px" view "${common[@]}" --frames 2 --screenshot "$d/view.png"; then
    same "$name: view's screenshot is render's EIA" "$d/render2/eia.png" "$d/view.png"
  fi
  if [ ${#still[@]} -gt 0 ]; then  # a still file stays still: its last frame is frame 0's
    ran "$name: bench --still" "$px" bench --quiet "${common[@]}" --still --warmup 1 --frames 2 --save-eia "$d/bench.png" &&
      same "$name: bench --still's last frame is render's frame 0" "$d/render1/eia.png" "$d/bench.png"
  else
    ran "$name: bench" "$px" bench --quiet "${common[@]}" --warmup 1 --frames 1 --save-eia "$d/bench.png" &&
      same "$name: bench's last frame is render's frame 1" "$d/render2/eia.png" "$d/bench.png"
  fi
}

scene=(--scene-points 20000)
file=(--input "$work/sheet.ply")
for q in high fast; do
  case_ "scene_mdibr_$q" mdibr "${scene[@]}" -- --quality "$q"
  case_ "file_mdibr_$q" mdibr "${file[@]}" -- --quality "$q"
done
case_ scene_mvr mvr "${scene[@]}" --
case_ file_mvr mvr "${file[@]}" --
case_ file_options mdibr "${file[@]}" -- --quality high --radii knn --guard-band off --lod-method octree --supersample 3
case_ file_radii_auto mdibr "${file[@]}" -- --radii auto
case_ file_radii_auto_fast mdibr "${file[@]}" -- --radii auto --quality fast
# (and that case is the one the issue found: render's radii from the cells, no level 0, a
# picture other than knn's, which every command must follow)
if python3 -c "import json, sys; r = json.load(open(sys.argv[1])); sys.exit(not (r['lod']['levels'][0]['cell_m'] > 0))" \
    "$work/file_radii_auto/render1/report.json" && ! cmp -s "$work/file_radii_auto/render1/eia.png" "$work/file_mdibr_fast/render1/eia.png"; then
  pass=$((pass + 1))
else
  echo "FAIL: file_radii_auto: the file got radii of its own (level 0), or auto's picture is knn's: the case does not test the cells' radii" >&2
  failures=$((failures + 1))
fi

echo "equality: $pass passed, $failures failed"
[ "$failures" -eq 0 ]
