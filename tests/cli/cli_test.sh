#!/usr/bin/env bash
# The parallax program as a user meets it: --help, one-line errors with a non-zero exit and
# nothing written on bad input, and a complete small render.
set -u
px=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
pass=0

check() {  # check NAME CONDITION-COMMAND...
  local name=$1; shift
  if "$@"; then pass=$((pass + 1)); else echo "FAIL: $name" >&2; failures=$((failures + 1)); fi
}

# expect_error NAME PATTERN ARGS...: non-zero exit, exactly one line on stderr matching
# PATTERN, and no file in the output directory.
expect_error() {
  local name=$1 pattern=$2; shift 2
  local out="$work/out_$name"
  "$px" "$@" --out "$out" >"$work/stdout" 2>"$work/stderr"
  local rc=$?
  check "$name: exit code non-zero (got $rc)" test "$rc" -ne 0
  check "$name: one line on stderr (got: $(cat "$work/stderr"))" test "$(wc -l <"$work/stderr")" -eq 1
  check "$name: message matches '$pattern' (got: $(cat "$work/stderr"))" grep -q -- "$pattern" "$work/stderr"
  check "$name: nothing written" test -z "$(ls -A "$out" 2>/dev/null)"
}

check "--help exits 0" "$px" --help >/dev/null
check "render --help exits 0" "$px" render --help >/dev/null
"$px" render --help | grep -q -- "--save-view" || { echo "FAIL: render --help lists --save-view" >&2; failures=$((failures + 1)); }

# A small display so a render takes well under a second.
cat >"$work/small.json" <<JSON
{"panel_px": [240, 135], "lens_px": [5, 5], "fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": 0.3456}
JSON
printf 'not a point cloud\n' >"$work/text.ply"
printf 'ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty float x\nproperty float y\nproperty float z\nend_header\n0123456789' >"$work/trunc.ply"

expect_error missing_file "/nonexistent/cloud.ply: cannot open" render --input /nonexistent/cloud.ply --display "$work/small.json"
expect_error not_ply "text.ply: not a PLY file" render --input "$work/text.ply" --display "$work/small.json"
expect_error truncated "trunc.ply: byte [0-9]*: element \"vertex\" declares 1000 entries.*truncated" render --input "$work/trunc.ply" --display "$work/small.json"
expect_error bad_fit "fit" render --fit sideways --display "$work/small.json"
expect_error bad_view "--save-view 5,0" render --save-view 5,0 --display "$work/small.json"
expect_error bad_method "unknown method" render --method magic --display "$work/small.json"
expect_error bad_display "cannot open display description" render --display "$work/none.json"
printf '{"panel_px": [240, 135], "lens_px": [5, 5], "fov_deg": 190, "viewing_distance_m": 2, "panel_width_m": 0.3}' >"$work/wide.json"
expect_error wide_fov "wide.json: fov_deg must be in" render --display "$work/wide.json"
expect_error unknown_option "--frobnicate" render --frobnicate --display "$work/small.json"

# A good render: every promised file, complete, and the report's keys.
out="$work/good"
"$px" render --display "$work/small.json" --save-view 0,0 --save-view 4,4 --out "$out" --quiet 2>"$work/stderr"
check "good render exits 0 ($(cat "$work/stderr"))" test $? -eq 0
for f in eia.png view_0_0.png view_4_4.png report.json; do check "good render wrote $f" test -s "$out/$f"; done
check "no temporary files left" test -z "$(ls "$out" | grep tmp)"
for key in '"panel_px"' '"lens_px"' '"views"' '"fov_deg"' '"viewing_distance_m"' '"panel_width_m"' '"points"' '"method"' '"stages"' '"splat"'; do
  check "report.json has $key" grep -q "$key" "$out/report.json"
done
check "eia.png is 240x135" test "$(od -An -tu1 -j16 -N8 "$out/eia.png" | tr -s ' ')" = " 0 0 0 240 0 0 0 135"
check "view_0_0.png is 48x27" test "$(od -An -tu1 -j16 -N8 "$out/view_0_0.png" | tr -s ' ')" = " 0 0 0 48 0 0 0 27"

echo "cli: $pass passed, $failures failed"
[ "$failures" -eq 0 ]
