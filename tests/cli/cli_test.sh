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

# exits_0 NAME: right after a command, checks that it exited 0 (its stderr, in $work/stderr
# where the command wrote it, goes into the failure message). The status is taken before
# anything else runs: a command substitution in a check's name would reset $? to 0.
exits_0() {
  local rc=$?
  check "$1 exits 0 (got $rc: $(cat "$work/stderr" 2>/dev/null))" test "$rc" -eq 0
}
# exits_1 NAME: the same for a command that must fail with exit status 1 (a one-line error,
# not a crash or a sanitizer's abort).
exits_1() {
  local rc=$?
  check "$1 exits 1 (got $rc)" test "$rc" -eq 1
}
# exits_error NAME: the command failed with an error status of its own, 1..127 (CLI11's
# option errors are 105-109), not a signal (128 + N: a crash, a sanitizer's abort).
exits_error() {
  local rc=$?
  check "$1 fails with an error status (got $rc)" test "$rc" -ge 1 -a "$rc" -le 127
}

# Self-test: a failing command fails its check, a succeeding one passes, whatever the
# check's name expands to; and exits_1 and exits_error tell a crash (134, an abort) from an
# error.
self_test() {
  local before_f=$failures before_p=$pass
  echo "self-test stderr" >"$work/stderr"
  sh -c 'exit 3'; exits_0 "self-test: exit 3" 2>/dev/null
  false; exits_0 "self-test: false" 2>/dev/null
  { sh -c 'kill -ABRT $$'; exits_1 "self-test: abort" 2>/dev/null; } 2>/dev/null
  { sh -c 'kill -ABRT $$'; exits_error "self-test: abort" 2>/dev/null; } 2>/dev/null
  true; exits_error "self-test: exit 0" 2>/dev/null
  true; exits_0 "self-test: true"
  sh -c 'exit 1'; exits_1 "self-test: exit 1"
  sh -c 'exit 105'; exits_error "self-test: exit 105"
  local f=$((failures - before_f)) p=$((pass - before_p))
  failures=$before_f pass=$before_p
  if [ "$f" -ne 5 ] || [ "$p" -ne 3 ]; then
    echo "FAIL: self-test: exits_0/exits_1/exits_error counted $f failures and $p passes (want 5 and 3)" >&2
    exit 1
  fi
}
self_test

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
"$px" render --help >"$work/help.txt" 2>"$work/stderr"
exits_0 "render --help (to a file)"
check "render --help lists --save-view" grep -q -- "--save-view" "$work/help.txt"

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
expect_error bad_method "--method: magic not in {mvr,mdibr," render --method magic --display "$work/small.json"
expect_error bad_display "cannot open display description" render --display "$work/none.json"
printf '{"panel_px": [240, 135], "lens_px": [5, 5], "fov_deg": 190, "viewing_distance_m": 2, "panel_width_m": 0.3}' >"$work/wide.json"
expect_error wide_fov "wide.json: fov_deg must be in" render --display "$work/wide.json"
expect_error unknown_option "--frobnicate" render --frobnicate --display "$work/small.json"
# PARALLAX_ISA (core/cpu.h) knows only baseline and x86-64-v3: anything else is an error before
# any work (avx2 among them: the level's name, not an extension's).
PARALLAX_ISA=avx9 expect_error unknown_isa "PARALLAX_ISA=avx9: expected baseline or x86-64-v3, or unset" render --display "$work/small.json"
PARALLAX_ISA=avx2 expect_error unknown_isa_avx2 "PARALLAX_ISA=avx2: expected baseline or x86-64-v3, or unset" render --display "$work/small.json"

# Bad display descriptions (docs/robustness.md): each a one-line error naming the field, a
# non-zero exit, and nothing written.
display() {  # display NAME JSON-BODY: writes $work/NAME.json
  printf '{%s}' "$2" >"$work/$1.json"
}
ok='"fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": 0.3456'
display zero_panel '"panel_px": [0, 135], "lens_px": [5, 5], '"$ok"
expect_error zero_panel "zero_panel.json: panel_px must be positive" render --display "$work/zero_panel.json"
display negative_lens '"panel_px": [240, 135], "lens_px": [-5, 5], '"$ok"
expect_error negative_lens "negative_lens.json: lens_px must be positive" render --display "$work/negative_lens.json"
for w in 0 -0.3 1e-12; do
  display "width_$w" '"panel_px": [240, 135], "lens_px": [5, 5], "fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": '"$w"
done
expect_error zero_width "width_0.json: panel_width_m must be positive" render --display "$work/width_0.json"
expect_error negative_width "width_-0.3.json: panel_width_m must be positive" render --display "$work/width_-0.3.json"
expect_error tiny_pitch "width_1e-12.json: panel_width_m gives a pixel pitch under" render --display "$work/width_1e-12.json"
for f in 180 0 -10 360; do
  display "fov_$f" '"panel_px": [240, 135], "lens_px": [5, 5], "fov_deg": '"$f"', "viewing_distance_m": 2, "panel_width_m": 0.3'
  expect_error "fov_$f" "fov_$f.json: fov_deg must be in (0, 180)" render --display "$work/fov_$f.json"
done
for dist in 0 -2 0.02; do
  display "distance_$dist" '"panel_px": [240, 135], "lens_px": [5, 5], "fov_deg": 40, "viewing_distance_m": '"$dist"', "panel_width_m": 0.3'
  expect_error "distance_$dist" "distance_$dist.json: viewing_distance_m must" render --display "$work/distance_$dist.json"
done
display big_lens '"panel_px": [240, 135], "lens_px": [300, 5], '"$ok"
expect_error big_lens "big_lens.json: lens_px (300x5, 1500 views) is larger than the panel (240x135)" render --display "$work/big_lens.json"
display more_views '"panel_px": [40, 40], "lens_px": [80, 80], '"$ok"
expect_error more_views_than_pixels "more_views.json: lens_px (80x80, 6400 views) is larger than the panel (40x40)" render --display "$work/more_views.json"
display views_mismatch '"panel_px": [240, 135], "lens_px": [5, 5], "views": [6, 5], '"$ok"
display tile_outside '"panel_px": [240, 135], "lens_px": [5, 5], "tile": {"of": [2, 1], "at": [2, 0]}, '"$ok"
expect_error tile_outside 'tile_outside.json: tile "at" \[2, 0\] is outside its 2 x 1 wall' render --display "$work/tile_outside.json"
expect_error views_mismatch '"views" must equal "lens_px"' render --display "$work/views_mismatch.json"
display huge_panel '"panel_px": [100000, 100000], "lens_px": [5, 5], '"$ok"
expect_error huge_panel "huge_panel.json: panel_px (100000x100000) is too large" render --display "$work/huge_panel.json"
display wrapping_int '"panel_px": [4294967536, 135], "lens_px": [5, 5], '"$ok"
expect_error wrapping_int '"panel_px" holds 4294967536, out of range' render --display "$work/wrapping_int.json"
display fractional '"panel_px": [240.5, 135], "lens_px": [5, 5], '"$ok"
expect_error fractional '"panel_px" must be an array of two integers' render --display "$work/fractional.json"
display no_fov '"panel_px": [240, 135], "lens_px": [5, 5], "viewing_distance_m": 2, "panel_width_m": 0.3'
expect_error missing_fov 'missing "fov_deg"' render --display "$work/no_fov.json"
printf '{"panel_px": [240, 135], ' >"$work/broken.json"
expect_error broken_json "broken.json: not valid JSON" render --display "$work/broken.json"
expect_error eval_bad_display "more_views.json: lens_px (80x80, 6400 views)" eval --display "$work/more_views.json"

# Hard but valid camera arrays render by every method (a small cloud, so each run is short):
# the EIA has the panel's size. The renders themselves are checked in tests/hard.
awk 'BEGIN { print "ply\nformat ascii 1.0\nelement vertex 1600\nproperty float x\nproperty float y\nproperty float z\nend_header";
             for (j = 0; j < 40; j++) for (i = 0; i < 40; i++) printf "%g %g %g\n", i / 40, j / 40, ((i - 20) ^ 2 + (j - 20) ^ 2 < 64) ? 0.2 : 0 }' >"$work/bump.ply"
png_size() {  # png_size FILE: "W H" from the IHDR chunk
  set -- $(od -An -tu1 -j16 -N8 "$1")
  echo "$(( ($1 << 24) | ($2 << 16) | ($3 << 8) | $4 )) $(( ($5 << 24) | ($6 << 16) | ($7 << 8) | $8 ))"
}
good_display() {  # good_display NAME "PW PH" "LX LY" DISTANCE
  local name=$1 panel=($2) lens=($3) dist=$4
  display "$name" '"panel_px": ['"${panel[0]}, ${panel[1]}"'], "lens_px": ['"${lens[0]}, ${lens[1]}"'], "fov_deg": 40, "viewing_distance_m": '"$dist"', "panel_width_m": 0.1'
  for m in mvr mdibr; do
    "$px" render --input "$work/bump.ply" --display "$work/$name.json" --method $m --out "$work/out_$name-$m" --quiet 2>"$work/stderr"
    exits_0 "$name $m renders"
    check "$name $m EIA is ${panel[0]}x${panel[1]}" test "$(png_size "$work/out_$name-$m/eia.png")" = "${panel[0]} ${panel[1]}"
  done
}
good_display views_1x1 "16 9" "1 1" 2
good_display views_2x2 "32 18" "2 2" 2
good_display views_1x80 "16 720" "1 80" 2
good_display views_80x1 "1280 9" "80 1" 2
good_display views_100x100 "400 300" "100 100" 2
good_display parallel "160 90" "5 5" null
good_display short_distance "160 90" "5 5" 0.3
good_display unequal_pitch "216 80" "9 5" 2
good_display partial_lenses "163 94" "5 5" 2
check "a parallel array reports viewing_distance_m null" grep -q '"viewing_distance_m": null' "$work/out_parallel-mvr/report.json"

# A good render: every promised file, complete, and the report's keys.
out="$work/good"
"$px" render --display "$work/small.json" --method mvr --save-view 0,0 --save-view 4,4 --out "$out" --quiet 2>"$work/stderr"
exits_0 "good render"
for f in eia.png view_0_0.png view_4_4.png report.json; do check "good render wrote $f" test -s "$out/$f"; done
check "no temporary files left" test -z "$(ls "$out" | grep tmp)"
for key in '"panel_px"' '"lens_px"' '"views"' '"fov_deg"' '"viewing_distance_m"' '"panel_width_m"' '"points"' '"method"' '"stages"' '"splat"'; do
  check "report.json has $key" grep -q "$key" "$out/report.json"
done
check "eia.png is 240x135" test "$(od -An -tu1 -j16 -N8 "$out/eia.png" | tr -s ' ')" = " 0 0 0 240 0 0 0 135"
check "view_0_0.png is 48x27" test "$(od -An -tu1 -j16 -N8 "$out/view_0_0.png" | tr -s ' ')" = " 0 0 0 48 0 0 0 27"
# The default method is prr on every command that renders, on either backend.
"$px" render --display "$work/small.json" --scene-points 5000 --out "$work/default_method" --quiet 2>"$work/stderr"
exits_0 "render with the default method"
check "render's default method is prr" python3 -c "import json,sys; sys.exit(json.load(open(sys.argv[1]))['method'] != 'prr')" "$work/default_method/report.json"
check "render --method prr: report.json's frame counts the voxels and the runs retraced" \
  python3 -c "import json,sys; p=json.load(open(sys.argv[1]))['frame_reports'][0]['prr']; sys.exit(not (0 < p['runs'] <= p['voxels']))" "$work/default_method/report.json"
"$px" bench --backend gl --display "$work/small.json" --scene-points 5000 --frames 1 --warmup 0 --quiet --json "$work/default_method_gl.json" 2>"$work/stderr"
exits_0 "bench --backend gl with the default method"
check "bench --backend gl's default method is prr" python3 -c "import json,sys; sys.exit(json.load(open(sys.argv[1]))['method'] != 'prr')" "$work/default_method_gl.json"

# Warped methods over frames, a sequence of files, and the evaluation.
out="$work/frames"
"$px" render --display "$work/small.json" --method mdibr --frames 2 --save-frames --out "$out" --quiet 2>"$work/stderr"
exits_0 "mdibr frames"
check "frame 0 written" test -s "$out/frames/eia_0000.png"
check "frame 1 written" test -s "$out/frames/eia_0001.png"
check "report has per-frame timings" grep -q '"frame_reports"' "$out/report.json"
check "report has hole counts" grep -q '"from_previous_frame"' "$out/report.json"
mkdir -p "$work/seq"
for i in 0 1 2; do
  printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 %s\n1 0 0\n0 1 0\n' "0.$i" >"$work/seq/f$i.ply"
done
"$px" render --display "$work/small.json" --method dibr --input "$work/seq" --out "$work/seqout" --quiet 2>"$work/stderr"
exits_0 "sequence renders"
check "a directory is three frames" grep -q '"frames": 3' "$work/seqout/report.json"
"$px" render --display "$work/small.json" --input "$work/seq/f*.ply" --frames 2 --out "$work/globout" --quiet 2>"$work/stderr"
exits_0 "a glob of files renders"
check "a glob is a sequence" grep -q '"frames": 2' "$work/globout/report.json"
expect_error long_sequence "the sequence has only 3 files" render --display "$work/small.json" --input "$work/seq" --frames 5

check "eval --help exits 0" "$px" eval --help >/dev/null
ev="$work/eval"
"$px" eval --display "$work/small.json" --views-sample 4 --sweep 2 --out "$ev" --quiet 2>"$work/stderr"
exits_0 "eval"
for f in quality.json speed_vs_error.csv speed_vs_error.png ssim_mdibr.png ssim_dibr.png ssim_mdibr-noholes.png; do
  check "eval wrote $f" test -s "$ev/$f"
done
for key in '"ssim_mean"' '"ssim_min"' '"ssim_p5"' '"psnr_mean"' '"psnr_min"' '"frame_ms"' '"stages"' '"views"' '"view_size"'; do
  check "quality.json has $key" grep -q "$key" "$ev/quality.json"
done
check "eval dumped worst views and their ground truth" test "$(ls "$ev/views" | grep -c '^mvr_')" -ge 1
check "csv has the sweep" grep -q '^mdibr@2,' "$ev/speed_vs_error.csv"
# Both qualities by default: mdibr (the live setting, fast) and mdibr-high, each with its heat
# map and sweep.
check "eval wrote ssim_mdibr-high.png" test -s "$ev/ssim_mdibr-high.png"
check "quality.json scores mdibr-high" grep -q '"mdibr-high"' "$ev/quality.json"
check "csv has the high sweep" grep -q '^mdibr-high@2,' "$ev/speed_vs_error.csv"
expect_error eval_bad_fast "--methods mvr-fast: unknown method" eval --display "$work/small.json" --methods mvr-fast
expect_error eval_bad_high "--methods mvr-high: unknown method" eval --display "$work/small.json" --methods mvr-high
# --quality: fast by default (and report.json says so), high by name, a wrong value is one line.
"$px" render --display "$work/small.json" --method mdibr --save-view 2,2 --out "$work/fast" --quiet 2>"$work/stderr"
exits_0 "render (fast by default)"
check "report.json says quality fast" grep -q '"quality": "fast"' "$work/fast/report.json"
"$px" render --display "$work/small.json" --method mdibr --quality high --save-view 2,2 --out "$work/high" --quiet 2>"$work/stderr"
check "report.json says quality high" grep -q '"quality": "high"' "$work/high/report.json"
check "report.json says the guard band is on by default" grep -q '"guard_band": true' "$work/high/report.json"
check "fast and high give different views" sh -c '! cmp -s "$1" "$2"' _ "$work/fast/view_2_2.png" "$work/high/view_2_2.png"
"$px" render --display "$work/small.json" --method mdibr --quality fast --save-view 2,2 --out "$work/fast2" --quiet 2>"$work/stderr"
check "--quality fast is the default" cmp -s "$work/fast/view_2_2.png" "$work/fast2/view_2_2.png"
expect_error bad_quality "--quality" render --display "$work/small.json" --quality best
# --view-size samples the same physical display more finely: same panel width, more lenses.
"$px" eval --view-size 96x54 --views-sample 1 --methods dibr --sweep "" --out "$work/eval96" --quiet 2>"$work/stderr"
exits_0 "eval at 96x54"
check "eval keeps the panel's physical width" grep -q '"panel_width_m": 0.3456' "$work/eval96/quality.json"
check "eval views are 96 lenses wide (panel 96 x 80 px)" grep -q '7680' "$work/eval96/quality.json"
expect_error eval_size "--view-size 10: expected WxH" eval --display "$work/small.json" --view-size 10
expect_error eval_memory "--views-sample all: .*evaluate a sample" eval --view-size 1920x1080
expect_error eval_method "unknown method" eval --display "$work/small.json" --methods splat
expect_error eval_sample "--views-sample 0" eval --display "$work/small.json" --views-sample 0

# info: what a file holds, in the file's own coordinates.
printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n500000.5 4000000.25 10 1 2 3\n500002.5 4000001.25 12 4 5 6\nnan 0 0 7 8 9\n' >"$work/geo.ply"
"$px" info --json "$work/geo.ply" >"$work/info.json" 2>"$work/stderr"
exits_0 "info"
for key in '"format": "ply"' '"points": 2' '"has_color": true' '"dropped": 1' '"bbox_min"' '"bbox_max"' '"origin"'; do
  check "info --json has $key" grep -q "$key" "$work/info.json"
done
check "info bbox is in file coordinates" grep -q '500002.5' "$work/info.json"
"$px" info "$work/geo.ply" >"$work/stdout" 2>"$work/stderr"
exits_0 "info (summary)"
check "info prints a summary" grep -q '2 points' "$work/stdout"
"$px" info /nonexistent.ply >/dev/null 2>"$work/stderr"
exits_1 "info on a missing file"
check "info on a missing file fails with one line" test "$(wc -l <"$work/stderr")" -eq 1

# convert: by OUT's extension; a PLY -> Draco -> PLY round trip keeps the points; on any
# error exit 1, one line, and OUT not created.
check "convert --help exits 0" "$px" convert --help >/dev/null
"$px" convert --help >"$work/stdout" 2>"$work/stderr"
exits_0 "convert --help (to a file)"
check "convert --help gives the default quantization" grep -q 'default 14' "$work/stdout"
"$px" convert "$work/geo.ply" "$work/geo.drc" --quant-bits 16 >"$work/stdout" 2>"$work/stderr"
exits_0 "convert ply->drc"
check "convert prints one summary line" test "$(wc -l <"$work/stdout")" -eq 1
check "convert summary has points, bytes and bits per point" grep -q "2 points, [0-9]* bytes.*bits per point" "$work/stdout"
check "convert wrote no temporary file" test -z "$(ls "$work" | grep tmp-)"
"$px" info --json "$work/geo.drc" >"$work/info_drc.json" 2>"$work/stderr"
exits_0 "info on a .drc"
for key in '"format": "draco"' '"points": 2' '"has_color": true'; do
  check "info --json on .drc has $key" grep -q "$key" "$work/info_drc.json"
done
"$px" info "$work/geo.drc" >"$work/stdout" 2>"$work/stderr"
exits_0 "info on a .drc (summary)"
check "info prints a .drc summary" grep -q 'draco, 2 points' "$work/stdout"
"$px" convert "$work/geo.drc" "$work/back.ply" --quiet >"$work/stdout" 2>"$work/stderr"
exits_0 "convert drc->ply"
check "convert --quiet prints nothing" test ! -s "$work/stdout"
"$px" info --json "$work/back.ply" >"$work/stdout" 2>"$work/stderr"
exits_0 "info on the round-tripped .ply"
check "drc->ply keeps 2 points" grep -q '"points": 2' "$work/stdout"

convert_error() {  # convert_error NAME PATTERN OUT ARGS...: exit 1, one line matching PATTERN, OUT absent
  local name=$1 pattern=$2 out=$3; shift 3
  "$px" convert "$@" >"$work/stdout" 2>"$work/stderr"
  local rc=$?
  check "convert $name: exit code 1 (got $rc)" test "$rc" -eq 1
  check "convert $name: one line on stderr (got: $(cat "$work/stderr"))" test "$(wc -l <"$work/stderr")" -eq 1
  check "convert $name: message matches '$pattern' (got: $(cat "$work/stderr"))" grep -q -- "$pattern" "$work/stderr"
  check "convert $name: $out not created" test ! -e "$out"
  check "convert $name: no temporary file left" test -z "$(ls "$work" | grep tmp-)"
}
convert_error quant_high "--quant-bits 31: must be 1..30" "$work/q.drc" "$work/geo.ply" "$work/q.drc" --quant-bits 31
convert_error quant_zero "--quant-bits 0: must be 1..30" "$work/q.drc" "$work/geo.ply" "$work/q.drc" --quant-bits 0
convert_error unknown_ext "out.xyz: cannot write this format (use .ply, .drc, .vdb, .las, .laz or .copc.laz)" "$work/out.xyz" "$work/geo.ply" "$work/out.xyz"
convert_error missing_in "/nonexistent/in.ply: cannot open" "$work/m.drc" /nonexistent/in.ply "$work/m.drc"
convert_error not_a_cloud "text.ply: not a PLY file" "$work/t.drc" "$work/text.ply" "$work/t.drc"
printf 'DRACO\002\002\000\000\000\000garbage' >"$work/bad.drc"
convert_error bad_draco "bad.drc: " "$work/b.ply" "$work/bad.drc" "$work/b.ply"
head -c 40 "$work/geo.drc" >"$work/cut.drc"
convert_error truncated_draco "cut.drc: " "$work/c.ply" "$work/cut.drc" "$work/c.ply"
cp "$work/geo.ply" "$work/geo_copy.ply"
"$px" convert "$work/geo.ply" "$work/./geo.ply" >"$work/stdout" 2>"$work/stderr"
exits_1 "convert OUT == IN"
check "convert refuses OUT == IN" grep -q "is the input file" "$work/stderr"
check "convert OUT == IN leaves the input alone" cmp -s "$work/geo.ply" "$work/geo_copy.ply"
"$px" info "$work/cut.drc" >/dev/null 2>"$work/stderr"
exits_1 "info on a truncated .drc"
check "info on a truncated .drc fails with one line naming it" sh -c "test \$(wc -l <'$work/stderr') -eq 1 && grep -q 'cut.drc: ' '$work/stderr'"

# OpenVDB points (.vdb), the fifth format: PLY -> VDB -> PLY keeps the points (as a set: VDB
# orders them by voxel), info names it, render reads it, and a cut or flipped file is one line.
"$px" convert "$work/geo.ply" "$work/geo.vdb" >"$work/stdout" 2>"$work/stderr"
exits_0 "convert ply->vdb"
check "convert ply->vdb prints one summary line" grep -q "(ply) -> .*geo.vdb: 2 points" "$work/stdout"
"$px" info --json "$work/geo.vdb" >"$work/info_vdb.json" 2>"$work/stderr"
exits_0 "info on a .vdb"
for key in '"format": "vdb"' '"points": 2' '"has_color": true'; do
  check "info --json on .vdb has $key" grep -q "$key" "$work/info_vdb.json"
done
"$px" convert "$work/geo.vdb" "$work/back_vdb.ply" --quiet >"$work/stdout" 2>"$work/stderr"
exits_0 "convert vdb->ply"
"$px" info --json "$work/back_vdb.ply" >"$work/stdout" 2>"$work/stderr"
check "vdb->ply keeps 2 points" grep -q '"points": 2' "$work/stdout"
"$px" render --input "$work/geo.vdb" --display "$work/small.json" --out "$work/vdb_render" --quiet >"$work/stdout" 2>"$work/stderr"
exits_0 "render --input a .vdb"
check "render of a .vdb wrote the EIA" test -s "$work/vdb_render/eia.png"
head -c 300 "$work/geo.vdb" >"$work/cut.vdb"
convert_error truncated_vdb "cut.vdb: " "$work/cv.ply" "$work/cut.vdb" "$work/cv.ply"
python3 - "$work/geo.vdb" "$work/flipped.vdb" <<'PY'
import sys
b = bytearray(open(sys.argv[1], 'rb').read())
for i in range(200, len(b), 97): b[i] ^= 0xFF
open(sys.argv[2], 'wb').write(b)
PY
"$px" info "$work/flipped.vdb" >/dev/null 2>"$work/stderr"
rc=$?
check "info on a bit-flipped .vdb: no crash (exit 0 or 1, got $rc)" test "$rc" -le 1
check "info on a bit-flipped .vdb: at most one line on stderr" test "$(wc -l <"$work/stderr")" -le 1

# expect_info_error NAME FILE PATTERN: info fails with one line on stderr matching PATTERN.
expect_info_error() {
  "$px" info "$2" >/dev/null 2>"$work/stderr"
  local rc=$?
  check "$1: exit code non-zero (got $rc)" test "$rc" -ne 0
  check "$1: one line on stderr (got: $(cat "$work/stderr"))" test "$(wc -l <"$work/stderr")" -eq 1
  check "$1: message matches '$3' (got: $(cat "$work/stderr"))" grep -q -- "$3" "$work/stderr"
}

# LAS, built byte by byte: le N VALUE writes VALUE's N low bytes, little-endian.
le() { local i; for ((i = 0; i < $1; i++)); do printf "\\x$(printf %02x $(( ($2 >> (8 * i)) & 255 )))"; done; }
zeros() { head -c "$1" /dev/zero; }
las_file() {  # las_file FORMAT_BYTE: LAS 1.2, point format 2 (RGB), scale 0.001, offset 500000 4000000 0
  printf 'LASF'; zeros 20; le 1 1; le 1 2; zeros 68
  le 2 227; le 4 227; le 4 0; le 1 "$1"; le 2 26; le 4 2; zeros 20
  le 8 0x3f50624dd2f1a9fc; le 8 0x3f50624dd2f1a9fc; le 8 0x3f50624dd2f1a9fc  # scale 0.001 (IEEE bits)
  le 8 0x411e848000000000; le 8 0x414e848000000000; le 8 0                   # offset 500000 4000000 0
  zeros 48
  le 4 1250; le 4 500; le 4 10000; zeros 8; le 2 65535; le 2 0; le 2 0       # 500001.25 4000000.5 10, red
  le 4 3500; le 4 -250; le 4 12500; zeros 8; le 2 0; le 2 65535; le 2 0      # 500003.5 3999999.75 12.5, green
}
las_file 2 >"$work/survey.las"
check "the hand-built LAS is 279 bytes" test "$(wc -c <"$work/survey.las")" -eq 279
"$px" info --json "$work/survey.las" >"$work/las.json" 2>"$work/stderr"
exits_0 "info on LAS"
for key in '"format": "las"' '"points": 2' '"has_color": true' '"dropped": 0'; do
  check "LAS info --json has $key" grep -q "$key" "$work/las.json"
done
check "LAS bbox is in the file's coordinates" test "$(tr -d ' \n' <"$work/las.json" | grep -o '"bbox_max":\[[^]]*\]')" = '"bbox_max":[500003.5,4000000.5,12.5]'
check "LAS bbox min" test "$(tr -d ' \n' <"$work/las.json" | grep -o '"bbox_min":\[[^]]*\]')" = '"bbox_min":[500001.25,3999999.75,10.0]'
check "LAS origin is the first point" test "$(tr -d ' \n' <"$work/las.json" | grep -o '"origin":\[[^]]*\]')" = '"origin":[500001.25,4000000.5,10.0]'
# convert keeps a georeferenced scan's resolution (docs/io-lod.md): the same survey with its
# first point at 500001.251 (float32 holds 500001.25 or 500001.28125 there) is written as
# double x, y, z and reads back to the millimetre; a cloud near the origin stays float.
{ head -c 227 "$work/survey.las"; le 4 1251; tail -c +232 "$work/survey.las"; } >"$work/survey_mm.las"
"$px" convert "$work/survey_mm.las" "$work/survey_mm.ply" >"$work/stdout" 2>"$work/stderr"
exits_0 "convert las->ply"
check "convert las->ply says nothing on stderr (got: $(cat "$work/stderr"))" test ! -s "$work/stderr"
check "convert writes a georeferenced PLY as doubles" grep -aq "property double x" "$work/survey_mm.ply"
"$px" info --json "$work/survey_mm.ply" >"$work/survey_mm.json" 2>"$work/stderr"
exits_0 "info on the converted PLY"
check "the converted PLY keeps the millimetre (got: $(tr -d ' \n' <"$work/survey_mm.json" | grep -o '"bbox_min":\[[^]]*\]'))" \
  test "$(tr -d ' \n' <"$work/survey_mm.json" | grep -o '"bbox_min":\[[^,]*')" = '"bbox_min":[500001.251'
printf 'ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\nproperty double z\nend_header\n0.5 1.25 -2\n0.75 1.5 -2.125\n' >"$work/local.ply"
"$px" convert "$work/local.ply" "$work/near_origin.ply" --quiet 2>"$work/stderr"
exits_0 "convert ply->ply"
check "convert keeps float coordinates where float32 holds them" grep -aq "property float x" "$work/near_origin.ply"
"$px" convert "$work/survey_mm.las" "$work/survey_mm.drc" --quiet >"$work/stdout" 2>"$work/stderr"
exits_0 "convert las->drc"
check "convert to Draco says on stderr what its quantisation moves (got: $(cat "$work/stderr"))" \
  grep -q "survey_mm.drc: Draco moves points by up to .* where the input resolves" "$work/stderr"
check "convert's Draco note is one line" test "$(wc -l <"$work/stderr")" -eq 1
# LAS and LAZ out (io/las_writer.h): the survey through LAZ and back to LAS keeps its records
# byte for byte (its 52 bytes of records after the 227-byte header), its scale and format.
"$px" convert "$work/survey_mm.las" "$work/survey_mm.laz" >"$work/stdout" 2>"$work/stderr"
exits_0 "convert las->laz"
check "convert las->laz says nothing on stderr (got: $(cat "$work/stderr"))" test ! -s "$work/stderr"
check "convert las->laz names the LAS version and format (got: $(cat "$work/stdout"))" grep -q "2 points, [0-9]* bytes, LAS 1.2 point format 2" "$work/stdout"
"$px" info "$work/survey_mm.laz" >"$work/stdout" 2>"$work/stderr"
check "the written LAZ is compressed, its scale kept" sh -c "grep -q 'LAZ (LASzip compressor 2, 1 chunks)' '$work/stdout' && grep -q 'scale     0.001 0.001 0.001' '$work/stdout'"
"$px" convert "$work/survey_mm.laz" "$work/survey_back.las" --quiet >"$work/stdout" 2>"$work/stderr"
exits_0 "convert laz->las"
check "las->laz->las keeps the records byte for byte" cmp -s <(tail -c 52 "$work/survey_mm.las") <(tail -c 52 "$work/survey_back.las")
"$px" convert "$work/local.ply" "$work/local.las" >"$work/stdout" 2>"$work/stderr"
exits_0 "convert ply->las"
check "convert ply->las says the scale it chose (got: $(cat "$work/stderr"))" grep -q "local.las: the input has no LAS scale and offset: positions written at scale 1e-08" "$work/stderr"
convert_error las_unwritable "/nonexistent-dir/out.laz: cannot write" /nonexistent-dir/out.laz "$work/survey_mm.las" /nonexistent-dir/out.laz
# COPC out (io/copc_writer.h): the survey as COPC (format 7: LAS 1.4), read through its
# hierarchy by info, and back to LAS the same records as a multiset; --copc on a .laz name.
"$px" convert "$work/survey_mm.las" "$work/survey_mm.copc.laz" >"$work/stdout" 2>"$work/stderr"
exits_0 "convert las->copc.laz"
check "convert las->copc.laz names LAS 1.4 format 7 and the nodes (got: $(cat "$work/stdout"))" grep -q "2 points, [0-9]* bytes, LAS 1.4 point format 7, COPC: 1 nodes to level 0" "$work/stdout"
"$px" info "$work/survey_mm.copc.laz" >"$work/stdout" 2>"$work/stderr"
check "info reads the written COPC file through its hierarchy (got: $(grep copc "$work/stdout"))" grep -q 'copc      1 nodes in 1 hierarchy pages, levels 0..0' "$work/stdout"
"$px" convert "$work/survey_mm.copc.laz" "$work/survey_copc_back.las" --quiet >"$work/stdout" 2>"$work/stderr"
exits_0 "convert copc.laz->las"
# (COPC's formats carry a GPS time: the survey comes back as format 3, its times 0)
check "las->copc.laz->las keeps the records as a multiset, with a GPS time of 0" python3 -c "import struct, sys
a, b = open(sys.argv[1], 'rb').read()[-52:], open(sys.argv[2], 'rb').read()
r = b[struct.unpack_from('<I', b, 96)[0]:]
sys.exit(not (b[104] == 3 and len(r) == 68 and r[20:28] + r[54:62] == bytes(16)
              and sorted([a[:26], a[26:]]) == sorted([r[:20] + r[28:34], r[34:54] + r[62:68]])))" "$work/survey_mm.las" "$work/survey_copc_back.las"
"$px" convert "$work/survey_mm.las" "$work/survey_flag.laz" --copc --quiet >"$work/stdout" 2>"$work/stderr"
exits_0 "convert --copc to a .laz name"
"$px" info "$work/survey_flag.laz" >"$work/stdout" 2>"$work/stderr"
check "--copc writes COPC whatever the .laz name" grep -q 'copc      1 nodes' "$work/stdout"
convert_error copc_not_laz "--copc: .*survey_copc.las is not a .laz file" "$work/survey_copc.las" "$work/survey_mm.las" "$work/survey_copc.las" --copc
convert_error copc_unwritable "/nonexistent-dir/out.copc.laz: cannot write" /nonexistent-dir/out.copc.laz "$work/survey_mm.las" /nonexistent-dir/out.copc.laz
las_file 130 >"$work/packed.las"  # format 2 with LASzip's compression bit, but no LASzip VLR
expect_info_error las_laz "$work/packed.las" "packed.las: byte 227: no LASzip VLR"

# Colour and up axis (docs/io-lod.md): an aerial scan as LAS point format 0 (no RGB), a 6 x 6
# grid of 1 m with the elevation rising 0.5 m a column, intensity INTENSITY x the point's
# index (0: all zero, as many LAS files have).
las0_file() {  # las0_file INTENSITY
  local i j
  printf 'LASF'; zeros 20; le 1 1; le 1 2; zeros 68
  le 2 227; le 4 227; le 4 0; le 1 0; le 2 20; le 4 36; zeros 20
  le 8 0x3f50624dd2f1a9fc; le 8 0x3f50624dd2f1a9fc; le 8 0x3f50624dd2f1a9fc  # scale 0.001
  le 8 0x411e848000000000; le 8 0x414e848000000000; le 8 0                   # offset 500000 4000000 0
  zeros 48
  for ((i = 0; i < 6; i++)); do for ((j = 0; j < 6; j++)); do
    le 4 $((i * 1000)); le 4 $((j * 1000)); le 4 $((i * 500)); le 2 $(($1 * (6 * i + j))); zeros 6
  done; done
}
las0_file 0 >"$work/terrain.las"
check "the hand-built format 0 LAS is 947 bytes" test "$(wc -c <"$work/terrain.las")" -eq 947
"$px" info --json "$work/terrain.las" >"$work/terrain.json" 2>"$work/stderr"
exits_0 "info on a format 0 LAS"
for key in '"has_color": false' '"color": "none"' '"intensity": "constant 0: ignored"' '"up": "z"' '"auto_color": "elevation"'; do
  check "format 0 LAS info --json has $key" grep -q "$key" "$work/terrain.json"
done
"$px" info "$work/terrain.las" >"$work/stdout" 2>"$work/stderr"
exits_0 "info on a format 0 LAS (summary)"
check "info says the zero intensity is ignored" grep -q '^  intensity constant 0: ignored$' "$work/stdout"
check "info says auto colours it by elevation" grep -q 'colours it by elevation' "$work/stdout"
printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n0 0 0 0 0 0\n1 0 0 0 0 0\n0 1 0 0 0 0\n' >"$work/black.ply"
"$px" info --json "$work/black.ply" >"$work/black.json" 2>"$work/stderr"
exits_0 "info on an all-black PLY"
for key in '"color": "constant (0,0,0): ignored"' '"up": "y"' '"auto_color": "elevation"'; do
  check "all-black PLY info --json has $key" grep -q "$key" "$work/black.json"
done
"$px" render --display "$work/small.json" --input "$work/terrain.las" --out "$work/terrain" --quiet 2>"$work/stderr"
exits_0 "render a format 0 LAS"
check "report.json: auto coloured the zero-intensity LAS by elevation along z" python3 -c "import json,sys; c=json.load(open(sys.argv[1]))['color']; sys.exit(c != {'mode': 'elevation', 'requested': 'auto', 'up': 'z'})" "$work/terrain/report.json"
# The fit sees the turned cloud: x 5 m across, the 2.5 m elevation on the display's vertical.
check "report.json: the fit centre is in the turned axes (elevation second)" python3 -c "import json,sys; f=json.load(open(sys.argv[1]))['fit']['centre']; sys.exit(not (abs(f[0] - 500002.5) < 1e-6 and abs(f[1] - 1.25) < 1e-6 and abs(f[2] + 4000002.5) < 1e-6))" "$work/terrain/report.json"
"$px" render --display "$work/small.json" --input "$work/terrain.las" --up y --color normal --out "$work/terrain_y" --quiet 2>"$work/stderr"
exits_0 "render a LAS with --up y --color normal"
check "report.json: --up y --color normal" python3 -c "import json,sys; c=json.load(open(sys.argv[1]))['color']; sys.exit(c != {'mode': 'normal', 'requested': 'normal', 'up': 'y'})" "$work/terrain_y/report.json"
check "--up y and --up auto render different EIAs" sh -c "! cmp -s '$work/terrain/eia.png' '$work/terrain_y/eia.png'"
las0_file 100 >"$work/bright.las"
"$px" render --display "$work/small.json" --input "$work/bright.las" --out "$work/bright" --quiet 2>"$work/stderr"
exits_0 "render a LAS with intensity"
check "report.json: auto coloured the LAS by its intensity" grep -q '"mode": "intensity"' "$work/bright/report.json"
expect_error color_rgb_none "terrain.las: colour mode rgb needs colour, and the cloud's colour is none" render --display "$work/small.json" --input "$work/terrain.las" --color rgb
expect_error color_rgb_black "black.ply: colour mode rgb needs colour, and the cloud's colour is constant (0,0,0): ignored" render --display "$work/small.json" --input "$work/black.ply" --color rgb
expect_error color_intensity_zero "terrain.las: colour mode intensity needs an intensity, and the cloud's intensity is constant 0: ignored" render --display "$work/small.json" --input "$work/terrain.las" --color intensity
expect_error bad_up "--up: w not in {auto,x,y,z}" render --display "$work/small.json" --up w
expect_error bad_color "--color: hue not in {auto,rgb,elevation,intensity,normal,classification,return}" render --display "$work/small.json" --color hue
expect_error eval_bad_up "--up: w not in" eval --display "$work/small.json" --up w
"$px" bench --display "$work/small.json" --input "$work/terrain.las" --up w --frames 1 >/dev/null 2>"$work/stderr"
exits_error "bench --up w"
check "bench --up w names the option" grep -q -- '--up: w not in' "$work/stderr"
"$px" bench --display "$work/small.json" --input "$work/terrain.las" --color normal --frames 1 --warmup 0 --quiet --json "$work/terrain_bench.json" 2>"$work/stderr"
exits_0 "bench --color normal on a LAS"
check "bench JSON says the colour and up axis" python3 -c "import json,sys; c=json.load(open(sys.argv[1]))['color']; sys.exit(c != {'mode': 'normal', 'requested': 'normal', 'up': 'z'})" "$work/terrain_bench.json"

# PCD (ASCII): doubles, a packed uint32 rgb and one invalid (NaN) point.
printf '# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 8 8 8 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n500000.5 4000000.25 10 16711680\nnan nan nan 0\n500002.5 4000001.25 12 65280\n' >"$work/scan.pcd"
"$px" info --json "$work/scan.pcd" >"$work/pcd.json" 2>"$work/stderr"
exits_0 "info on PCD"
for key in '"format": "pcd"' '"points": 2' '"has_color": true' '"dropped": 1'; do
  check "PCD info --json has $key" grep -q "$key" "$work/pcd.json"
done
check "PCD bbox is in the file's coordinates" test "$(tr -d ' \n' <"$work/pcd.json" | grep -o '"bbox_max":\[[^]]*\]')" = '"bbox_max":[500002.5,4000001.25,12.0]'
printf 'VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nPOINTS 3\nDATA ascii\n1 2 3\n4 5 6\n7 8 9\n' >"$work/bad.pcd"
expect_info_error pcd_points "$work/bad.pcd" "bad.pcd: line 7: POINTS 3 is not WIDTH 2 x HEIGHT 1"

# Level of detail options.
expect_error lod_tolerance "lod-tolerance" render --display "$work/small.json" --lod-tolerance -1
expect_error lod_method "lod-method" render --display "$work/small.json" --lod-method voxels
expect_error lod_sweep "--lod-sweep x: expected tolerances" eval --display "$work/small.json" --lod-sweep x
"$px" render --display "$work/small.json" --input "$work/geo.ply" --lod-tolerance 0.5 --out "$work/lodout" --quiet 2>"$work/stderr"
exits_0 "render with a level of detail"
check "report.json describes the level of detail" grep -q '"tolerance_px": 0.5' "$work/lodout/report.json"
"$px" render --display "$work/small.json" --input "$work/geo.ply" --lod-tolerance 0 --out "$work/nolod" --quiet 2>"$work/stderr"
exits_0 "render with the level of detail off"
check "report.json has lod null when it is off" grep -q '"lod": null' "$work/nolod/report.json"

# view: a window under Xvfb (Mesa's llvmpipe); its EIA mode after N frames is render's EIA of
# frame N, pixel for pixel (the window is the EIA's size, drawn at scale 1).
for m in mvr mdibr; do
  xvfb-run -a -s "-screen 0 1280x1024x24" "$px" view --display "$work/small.json" --scene-points 20000 --method "$m" --frames 3 \
    --screenshot "$work/view_$m.png" >/dev/null 2>"$work/stderr"
  exits_0 "view --frames 3 --screenshot ($m)"
  "$px" render --display "$work/small.json" --scene-points 20000 --method "$m" --frames 3 --out "$work/view_render_$m" --quiet 2>"$work/stderr"
  exits_0 "render --frames 3 to compare with view ($m)"
  check "view's screenshot is render's EIA ($m)" cmp -s "$work/view_$m.png" "$work/view_render_$m/eia.png"
done
xvfb-run -a -s "-screen 0 1280x1024x24" "$px" view --display "$work/small.json" --scene-points 20000 --frames 1 --mode references \
  --screenshot "$work/view_refs.png" >/dev/null 2>"$work/stderr"
exits_0 "view --mode references"
check "the references screenshot is not the EIA" sh -c "! cmp -s '$work/view_refs.png' '$work/view_mdibr.png'"
# The simulated viewer mode is `preview` of the frame's EIA, scaled to the window (48 x 27 lenses x 5).
xvfb-run -a -s "-screen 0 1280x1024x24" "$px" view --display "$work/small.json" --scene-points 20000 --method mdibr --frames 1 --mode viewer \
  --eye 0.05,-0.02,1.5 --screenshot "$work/view_eye.png" >/dev/null 2>"$work/stderr"
exits_0 "view --mode viewer --eye"
"$px" render --display "$work/small.json" --scene-points 20000 --method mdibr --out "$work/view_eye_render" --quiet 2>"$work/stderr"
"$px" preview --eia "$work/view_eye_render/eia.png" --display "$work/small.json" --eye 0.05,-0.02,1.5 --scale 5 --out "$work/view_eye_preview.png" >/dev/null 2>"$work/stderr"
exits_0 "preview of the same frame"
check "view's simulated viewer is preview's picture" cmp -s "$work/view_eye.png" "$work/view_eye_preview.png"
(unset DISPLAY WAYLAND_DISPLAY; "$px" view --display "$work/small.json" --frames 1 --screenshot "$work/none.png" >/dev/null 2>"$work/stderr")
exits_1 "view without a display"
check "view without a display says so in one line" sh -c "test \$(wc -l <'$work/stderr') -eq 1 && grep -q 'cannot open a window' '$work/stderr'"
check "view without a display writes no screenshot" test ! -e "$work/none.png"
# view --backend gl: the frames rendered on the GPU (on the renderer's thread, in a context that
# shares the window's EGL context), each EIA drawn from the backend's buffer: render --backend gl's.
for m in mvr mdibr prr; do
  xvfb-run -a -s "-screen 0 1280x1024x24" "$px" view --backend gl --display "$work/small.json" --scene-points 20000 --method "$m" --frames 3 \
    --screenshot "$work/view_gl_$m.png" >/dev/null 2>"$work/stderr"
  exits_0 "view --backend gl --frames 3 --screenshot ($m)"
  "$px" render --backend gl --display "$work/small.json" --scene-points 20000 --method "$m" --frames 3 --out "$work/view_gl_render_$m" --quiet 2>"$work/stderr"
  exits_0 "render --backend gl --frames 3 to compare with view ($m)"
  check "view --backend gl's screenshot is render --backend gl's EIA ($m)" cmp -s "$work/view_gl_$m.png" "$work/view_gl_render_$m/eia.png"
done
xvfb-run -a -s "-screen 0 1280x1024x24" "$px" view --backend gl --display "$work/small.json" --scene-points 20000 --method mdibr --frames 1 --mode references \
  --screenshot "$work/view_gl_refs.png" >/dev/null 2>"$work/stderr"
exits_0 "view --backend gl --mode references"
check "view --backend gl --mode references says the references stay on the GPU" grep -q "keeps the references on the GPU: the EIA is shown" "$work/stderr"
MESA_GL_VERSION_OVERRIDE=3.3 xvfb-run -a -s "-screen 0 1280x1024x24" "$px" view --backend gl --display "$work/small.json" --scene-points 20000 --frames 1 \
  --screenshot "$work/view_gl_33.png" >/dev/null 2>"$work/stderr"
exits_1 "view --backend gl with OpenGL 3.3 only"
check "view --backend gl with OpenGL 3.3 only: one line naming 4.5 (got: $(cat "$work/stderr"))" \
  sh -c "test \$(wc -l <'$work/stderr') -eq 1 && grep -q '^parallax: GL backend: .*OpenGL 4.5' '$work/stderr'"
check "view --backend gl with OpenGL 3.3 only: no screenshot" test ! -e "$work/view_gl_33.png"
"$px" view --display "$work/small.json" --view 9,0 --frames 1 >/dev/null 2>"$work/stderr"
exits_1 "view --view out of the grid"
check "view --view names the option" grep -q -- "--view 9,0" "$work/stderr"

# bench: JSON with the agreed keys; bad options are one-line errors.
"$px" bench --display "$work/small.json" --frames 2 --warmup 1 --json "$work/bench.json" --quiet 2>"$work/stderr"
exits_0 "bench"
for key in frame_ms_median fps floor_ms stages points_splatted peak_rss_mb peak_rss_mb_with_floor threads machine; do
  check "bench JSON has $key" grep -q "\"$key\"" "$work/bench.json"
done
check "bench JSON on the cpu: no device time" python3 -c "import json,sys; j=json.load(open(sys.argv[1])); sys.exit(not (j['device_ms_median'] is None and j['device_fps'] is None and j['host_ms_median'] is None and j['stages_device'] is None))" "$work/bench.json"
check "bench JSON: the host's threads' CPU a frame (the frame's own work, on the cpu all of it)" python3 -c "import json,sys; j=json.load(open(sys.argv[1])); c=j['host_cpu_ms_median']; p=j['host_cpu_ms_p10_p90']; sys.exit(not (c > 0 and len(p) == 2 and p[0] <= c <= p[1]))" "$work/bench.json"
"$px" bench --display "$work/small.json" --frames 2 --warmup 0 --threads 1,2 --json "$work/threads.json" --quiet 2>"$work/stderr"
exits_0 "bench --threads 1,2"
check "bench --threads 1,2 reports both counts" python3 -c "import json,sys; j=json.load(open(sys.argv[1])); sys.exit(not ([t['threads'] for t in j['by_threads']] == [1, 2] and j['threads'] == 2 and all(t['frame_ms_median'] > 0 for t in j['by_threads'])))" "$work/threads.json"
"$px" bench --threads 0 --frames 1 >/dev/null 2>"$work/stderr"
exits_error "bench --threads 0"
check "bench --threads 0 names the option" grep -q -- '--threads' "$work/stderr"
"$px" bench --display "$work/small.json" --method mvr --frames 2 --warmup 0 --input "$work/geo.ply" --still --quiet --json "$work/still.json" 2>"$work/stderr"
exits_0 "bench --still on a file"
check "bench --still says still" grep -q '"motion": "still"' "$work/still.json"
"$px" bench --method splat --frames 1 >/dev/null 2>"$work/stderr"
exits_error "bench --method splat"
check "bench --method splat fails with one line" sh -c "test \$(wc -l <'$work/stderr') -eq 1 && grep -q -- '--method: splat not in' '$work/stderr'"
"$px" bench --frames 0 >/dev/null 2>"$work/stderr"
exits_error "bench --frames 0"
check "bench --frames 0 fails" sh -c "grep -q 'frames' '$work/stderr'"

# --scene-points: the default scene at N points (not with --input); resident memory over the frames.
"$px" bench --display "$work/small.json" --scene-points 20000 --frames 3 --warmup 0 --json "$work/scaled.json" >"$work/stdout" 2>"$work/stderr"
exits_0 "bench --scene-points"
points=$(python3 -c "import json, sys; print(json.load(open(sys.argv[1]))['points'])" "$work/scaled.json")
check "bench --scene-points 20000 makes 20000 points (got $points)" test "${points:-0}" -eq 20000
check "bench names the scaled scene" grep -q '"input": "default scene, scaled to 20000 points"' "$work/scaled.json"
for key in first last max every samples; do
  check "bench JSON rss_mb has $key" sh -c "tr -d ' \n' <'$work/scaled.json' | grep -q '\"rss_mb\":{[^}]*\"$key\":'"
done
check "bench JSON rss_mb has one sample a frame for 3 frames" sh -c "tr -d ' \n' <'$work/scaled.json' | grep -q '\"samples\":\[[0-9.]*,[0-9.]*,[0-9.]*\]'"
check "bench prints resident memory" grep -q "^resident memory: [0-9]* MB after the first timed frame, [0-9]* MB after the last (3 frames)$" "$work/stdout"
display tiny '"panel_px": [40, 20], "lens_px": [2, 2], "fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": 0.1'
"$px" bench --display "$work/tiny.json" --scene-points 1000 --frames 250 --warmup 0 --quiet --json "$work/long.json" 2>"$work/stderr"
exits_0 "bench over 250 frames"
check "bench over 250 frames samples every 3rd frame" sh -c "tr -d ' \n' <'$work/long.json' | grep -q '\"every\":3,'"
samples=$(tr -d ' \n' <"$work/long.json" | grep -o '"samples":\[[^]]*\]' | tr -cd , | wc -c)
check "bench over 250 frames keeps 84 samples (got $((samples + 1)))" test "$((samples + 1))" -eq 84
"$px" render --display "$work/small.json" --scene-points 20000 --out "$work/scaledrender" --quiet 2>"$work/stderr"
exits_0 "render --scene-points"
check "render --scene-points report names the scaled scene" grep -q '"input": "default scene, scaled to 20000 points"' "$work/scaledrender/report.json"
expect_error scene_points_low "--scene-points: Value 999 not in range" render --display "$work/small.json" --scene-points 999
expect_error scene_points_word "--scene-points" render --display "$work/small.json" --scene-points many
expect_error scene_points_input "--scene-points is for the default scene only, not with --input" render --display "$work/small.json" --input "$work/geo.ply" --scene-points 20000
expect_error eval_scene_points_input "--scene-points is for the default scene only" eval --display "$work/small.json" --input "$work/geo.ply" --scene-points 20000
"$px" bench --display "$work/small.json" --input "$work/geo.ply" --scene-points 20000 --frames 1 >/dev/null 2>"$work/stderr"
exits_1 "bench --scene-points with --input"
check "bench --scene-points with --input fails with one line" sh -c "test \$(wc -l <'$work/stderr') -eq 1 && grep -q 'scene-points is for the default scene only' '$work/stderr'"

# preview: what an eye sees through the lenses of an EIA. At viewpoint (A, B) on Z = D it is
# view A,B exactly (the same PNG bytes as render's --save-view); nearer, other views.
good="$work/good"
eye_at() {  # eye_at A B: viewpoint (A, B) of small.json (5 x 5 views, 40 degrees, D = 2 m)
  python3 -c "import math,sys; t=math.tan(math.radians(20)); a,b=map(int,sys.argv[1:]); print('%.12f,%.12f,2' % (2*t*(2*(a+0.5)/5-1), 2*t*(1-2*(b+0.5)/5)))" "$1" "$2"
}
check "preview --help lists --eye" sh -c "'$px' preview --help | grep -q -- '--eye'"
check "preview --help lists --scale" sh -c "'$px' preview --help | grep -q -- '--scale'"
for v in "0 0" "4 4"; do
  set -- $v
  "$px" preview --eia "$good/eia.png" --display "$work/small.json" --eye "$(eye_at $1 $2)" --scale 1 --out "$work/preview_$1_$2.png" >/dev/null 2>"$work/stderr"
  exits_0 "preview at viewpoint $1,$2"
  check "preview at viewpoint $1,$2 is view_$1_$2.png byte for byte" cmp -s "$work/preview_$1_$2.png" "$good/view_$1_$2.png"
done
"$px" preview --eia "$good/eia.png" --display "$work/small.json" --eye 0,0,0.5 --scale 3 --out "$work/near.png" >/dev/null 2>"$work/stderr"
exits_0 "preview from 0.5 m"
check "preview --scale 3 is 144x81" test "$(png_size "$work/near.png")" = "144 81"
"$px" preview --eia "$good/eia.png" --display "$work/small.json" --eye 0,0,0.5 --scale 1 --out "$work/near1.png" >/dev/null 2>"$work/stderr"
check "preview from 0.5 m differs from every rendered view" sh -c "! cmp -s '$work/near1.png' '$good/view_0_0.png' && ! cmp -s '$work/near1.png' '$good/view_4_4.png'"
expect_error preview_missing_eia "/nonexistent/eia.png" preview --eia /nonexistent/eia.png --display "$work/small.json" --eye 0,0,2
expect_error preview_wrong_size "eia.png: the EIA is 240x135 pixels but the display's panel is 3840x2160 (--display paper)" preview --eia "$good/eia.png" --display paper --eye 0,0,2
expect_error preview_eye_behind "--eye 0,0,-1: expected X,Y,Z in metres with Z > 0" preview --eia "$good/eia.png" --display "$work/small.json" --eye 0,0,-1
expect_error preview_eye_two "--eye 0,2: expected X,Y,Z" preview --eia "$good/eia.png" --display "$work/small.json" --eye 0,2
expect_error preview_eye_word "--eye near,0,2: expected X,Y,Z in metres" preview --eia "$good/eia.png" --display "$work/small.json" --eye near,0,2
expect_error preview_no_eye "--eye is required" preview --eia "$good/eia.png" --display "$work/small.json"

# quilt: a Looking Glass quilt, view 0 (the leftmost camera) bottom left, named NAME_qsCxRaASPECT.png.
check "quilt --help lists --columns" sh -c "'$px' quilt --help | grep -q -- '--columns'"
check "quilt --help lists --cone" sh -c "'$px' quilt --help | grep -q -- '--cone'"
"$px" quilt --scene-points 20000 --views 6 --columns 4 --view-size 30x20 --out "$work/quilt" >/dev/null 2>"$work/stderr"
exits_0 "quilt of 6 views"
check "quilt wrote scene_qs4x2a1.5.png only" test "$(ls "$work/quilt")" = "scene_qs4x2a1.5.png"
check "quilt is 120x40" test "$(png_size "$work/quilt/scene_qs4x2a1.5.png")" = "120 40"
"$px" quilt --input "$work/geo.ply" --views 2 --columns 1 --view-size 8x8 --out "$work/quilt_geo" >/dev/null 2>"$work/stderr"
exits_0 "quilt of a file"
check "quilt of geo.ply is named geo_qs1x2a1.png" test -s "$work/quilt_geo/geo_qs1x2a1.png"
# --method as render's (default mvr): the same quilt's cameras warped (mdibr) or from the voxels (prr).
check "quilt --help lists --method, default mvr" sh -c "'$px' quilt --help | grep -q -- '--method ENUM.*=mvr'"
for m in mvr mdibr prr; do
  "$px" quilt --scene-points 20000 --views 6 --columns 4 --view-size 30x20 --method $m --out "$work/quilt_$m" >/dev/null 2>"$work/stderr"
  exits_0 "quilt --method $m"
done
check "quilt --method mvr is the default's quilt" cmp -s "$work/quilt_mvr/scene_qs4x2a1.5.png" "$work/quilt/scene_qs4x2a1.5.png"
check "quilt --method prr and mdibr are their own" sh -c "! cmp -s '$work/quilt_prr/scene_qs4x2a1.5.png' '$work/quilt/scene_qs4x2a1.5.png' && ! cmp -s '$work/quilt_mdibr/scene_qs4x2a1.5.png' '$work/quilt/scene_qs4x2a1.5.png'"
expect_error quilt_method_word "--method: warp not in" quilt --method warp
expect_error quilt_columns_over_views "--columns 9: more columns than views (8)" quilt --views 8 --columns 9 --view-size 4x4
expect_error quilt_zero_views "--views: Value 0 not in range" quilt --views 0
expect_error quilt_zero_columns "--columns: Value 0 not in range" quilt --columns 0
expect_error quilt_views_word "--views" quilt --views many
expect_error quilt_view_size "--view-size 420: expected WxH" quilt --view-size 420
expect_error quilt_too_wide "--views 1000 of --view-size 420x560: views x view size = 420000x560000 pixels" quilt --views 1000 --columns 10
expect_error quilt_missing_input "/nonexistent/cloud.ply: cannot open" quilt --input /nonexistent/cloud.ply --views 2 --columns 1 --view-size 4x4

# The stream (docs/streaming.md): serve and render/bench --connect on loopback, real ZeroMQ.
free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
check "serve --help lists --bind" sh -c "'$px' serve --help | grep -q -- '--bind'"
check "render --help lists --connect-timeout" sh -c "'$px' render --help | grep -q -- '--connect-timeout'"
check "bench --help lists --max-frame-mb" sh -c "'$px' bench --help | grep -q -- '--max-frame-mb'"
port=$(free_port)
# No publisher: one line and exit 1 once the timeout is over, never a hang (timeout 60 would say 124).
started=$(date +%s)
timeout 60 "$px" render --connect "tcp://127.0.0.1:$port" --connect-timeout 1 --out "$work/out_nostream" >/dev/null 2>"$work/stderr"
exits_1 "render --connect with no publisher"
check "no publisher: one line (got: $(cat "$work/stderr"))" test "$(wc -l <"$work/stderr")" -eq 1
check "no publisher: the message says so (got: $(cat "$work/stderr"))" grep -q "no frame within 1 s (no publisher answered)" "$work/stderr"
check "no publisher: gave up well within 60 s" test $(($(date +%s) - started)) -lt 30
check "no publisher: nothing written" test -z "$(ls -A "$work/out_nostream" 2>/dev/null)"
expect_error connect_and_input "--connect takes its frames from the stream: not with --input" render --connect "tcp://127.0.0.1:$port" --input "$work/geo.ply"
expect_error connect_first_frame "--first-frame is for files" render --connect "tcp://127.0.0.1:$port" --first-frame 2
expect_error connect_malformed "--connect nonsense: cannot connect: Invalid argument" render --connect nonsense
expect_error connect_timeout_zero "--connect-timeout: Value 0 not in range" render --connect "tcp://127.0.0.1:$port" --connect-timeout 0
"$px" serve --bind nonsense --frames 1 >/dev/null 2>"$work/stderr"
exits_1 "serve --bind nonsense"
check "serve --bind nonsense: one line naming it (got: $(cat "$work/stderr"))" sh -c "test \$(wc -l <'$work/stderr') -eq 1 && grep -q -- '--bind nonsense: cannot bind' '$work/stderr'"
"$px" serve --quant-bits 0 --frames 1 >/dev/null 2>"$work/stderr"
exits_error "serve --quant-bits 0"
"$px" serve --input /nonexistent/cloud.ply --frames 1 >/dev/null 2>"$work/stderr"
exits_1 "serve of a missing file"
"$px" serve --scene-points 5000 --bind "tcp://127.0.0.1:$port" --frames 3 --fps 0 >"$work/serve.txt" 2>"$work/stderr"
exits_0 "serve of 3 frames with nobody listening"
check "serve says what it sent (got: $(cat "$work/serve.txt"))" grep -q "parallax serve: 3 frames sent" "$work/serve.txt"

# A served stream rendered: report.json's "stream" counts what came.
"$px" serve --scene-points 20000 --display "$work/small.json" --bind "tcp://127.0.0.1:$port" --fps 20 --quiet 2>"$work/serve_plain_err" &
serve_pid=$!
"$px" render --connect "tcp://127.0.0.1:$port" --connect-timeout 60 --display "$work/small.json" --frames 3 --save-frames \
  --out "$work/out_stream" --quiet >/dev/null 2>"$work/stderr"
exits_0 "render --connect of a served stream"
"$px" bench --connect "tcp://127.0.0.1:$port" --connect-timeout 60 --display "$work/small.json" --frames 2 --warmup 0 \
  --json "$work/bench_stream.json" --quiet >/dev/null 2>"$work/stderr"
exits_0 "bench --connect of a served stream"
kill "$serve_pid"; wait "$serve_pid" 2>/dev/null
check "serve stopped by SIGTERM quietly (got: $(cat "$work/serve_plain_err"))" test ! -s "$work/serve_plain_err"
stream_ok() {  # stream_ok FILE: received >= 1, nothing corrupt, a latency and bytes per point
  python3 - "$1" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))["stream"]
ok = s["received"] >= 1 and s["corrupt"] == 0 and s["latency_ms"]["median"] > 0 and s["latency_ms"]["p99"] >= s["latency_ms"]["median"] \
    and s["bytes_per_point"] > 0 and {"dropped"} <= s.keys()
sys.exit(0 if ok else 1)
PY
}
check "render --connect: report.json has the stream's counts ($(grep -A3 '"stream"' "$work/out_stream/report.json" | tr -d '\n '))" stream_ok "$work/out_stream/report.json"
check "render --connect: 3 frames written" test -s "$work/out_stream/frames/eia_0002.png"
check "bench --connect: its JSON has the stream's counts" stream_ok "$work/bench_stream.json"
# --accumulate: the stream's frames kept in a voxel grid; report.json says what it holds.
"$px" serve --scene-points 20000 --display "$work/small.json" --bind "tcp://127.0.0.1:$port" --fps 20 --quiet 2>"$work/serve_accumulate_err" &
serve_pid=$!
"$px" render --connect "tcp://127.0.0.1:$port" --connect-timeout 60 --display "$work/small.json" --frames 3 --accumulate 2 \
  --out "$work/out_accumulate" --quiet >/dev/null 2>"$work/stderr"
exits_0 "render --connect --accumulate"
kill "$serve_pid"; wait "$serve_pid" 2>/dev/null
check "serve for --accumulate stopped by SIGTERM quietly (got: $(cat "$work/serve_accumulate_err"))" test ! -s "$work/serve_accumulate_err"
check "render --accumulate: report.json's accumulate holds voxels from 3 frames" python3 -c "
import json, sys
a = json.load(open('$work/out_accumulate/report.json'))['accumulate']
sys.exit(0 if a['frames'] == 3 and a['voxels'] > 100 and a['cell'] > 0 and a['seconds'] == 2 else 1)"
expect_error accumulate_still "--accumulate: .* is one still file" render --input "$work/geo.ply" --accumulate 1 \
  --display "$work/small.json"
expect_error accumulate_negative "--accumulate: Value -1 not in range" render --connect tcp://127.0.0.1:1 --accumulate -1
# Pre-encoded sequences: recorded once (--record), served as their bytes (--pre-encoded).
"$px" serve --scene-points 5000 --display "$work/small.json" --record "$work/rec" --frames 3 >"$work/serve.txt" 2>"$work/stderr"
exits_0 "serve --record of 3 frames"
check "serve --record says what it recorded (got: $(cat "$work/serve.txt"))" grep -q "3 frames recorded to $work/rec" "$work/serve.txt"
check "serve --record wrote frame_000000..2.pxf (version 2: chunks) and nothing else (got: $(ls "$work/rec" | tr '\n' ' '))" \
  test "$(ls "$work/rec" | tr '\n' ' ')" = "frame_000000.pxf frame_000001.pxf frame_000002.pxf "
"$px" serve --scene-points 5000 --display "$work/small.json" --record "$work/rec_v1" --chunk-points 0 --frames 2 >/dev/null 2>"$work/stderr"
exits_0 "serve --record --chunk-points 0 (version 1)"
check "serve --record --chunk-points 0 wrote frame_000000..1.drc (got: $(ls "$work/rec_v1" | tr '\n' ' '))" \
  test "$(ls "$work/rec_v1" | tr '\n' ' ')" = "frame_000000.drc frame_000001.drc "
check "a recorded version 1 frame is a Draco file info reads" sh -c "'$px' info '$work/rec_v1/frame_000001.drc' | grep -qi draco"
serve_fails() {  # serve_fails NAME PATTERN ARGS...: exit 1, one line on stderr matching PATTERN
  local name=$1 pattern=$2; shift 2
  "$px" serve "$@" >/dev/null 2>"$work/stderr"
  local rc=$?
  check "$name: exit code 1 (got $rc)" test "$rc" -eq 1
  check "$name: one line matching '$pattern' (got: $(cat "$work/stderr"))" \
    sh -c "test \$(wc -l <'$work/stderr') -eq 1 && grep -q -- '$pattern' '$work/stderr'"
}
# --chunk-points: auto (the default) is 4096 for a wall's tile (its "tile"), else 65536; a count or auto, nothing else.
"$px" serve --scene-points 5000 --chunk-points lots --frames 1 --record "$work/rec_lots" >/dev/null 2>"$work/stderr"
exits_error "serve --chunk-points lots"
check "serve --chunk-points lots: one line naming the option and the value (got: $(cat "$work/stderr"))" \
  sh -c "test \$(wc -l <'$work/stderr') -eq 1 && grep -q -- \"--chunk-points: 'auto' or a count of points, 0 to 50000000, not 'lots'\" '$work/stderr'"
check "serve --chunk-points lots: nothing recorded" test ! -e "$work/rec_lots"
printf '{"panel_px": [240, 135], "lens_px": [5, 5], %s, "tile": {"of": [2, 1], "at": [1, 0]}}' "$ok" >"$work/tile_right.json"
chunk_count() {  # chunk_count FILE.pxf: the first chunk's chunk_count (bytes 38..39)
  python3 -c "import sys; b = open(sys.argv[1], 'rb').read(); print(int.from_bytes(b[38:40], 'little'))" "$1"
}
"$px" serve --scene-points 30000 --display "$work/tile_right.json" --record "$work/rec_tile" --frames 1 >/dev/null 2>"$work/stderr"
exits_0 "serve --display TILE --record (chunk points auto)"
"$px" serve --scene-points 30000 --display "$work/small.json" --record "$work/rec_alone" --frames 1 >/dev/null 2>"$work/stderr"
exits_0 "serve --display PANEL --record (chunk points auto)"
check "serve --chunk-points auto: a wall's tile gets chunks of about 4096 points (got $(chunk_count "$work/rec_tile/frame_000000.pxf") chunks)" \
  test "$(chunk_count "$work/rec_tile/frame_000000.pxf")" -ge 5
check "serve --chunk-points auto: a panel alone gets chunks of 65536 (got $(chunk_count "$work/rec_alone/frame_000000.pxf") chunks)" \
  test "$(chunk_count "$work/rec_alone/frame_000000.pxf")" -eq 1
serve_fails record_again "--record $work/rec: exists and is not an empty directory" --scene-points 5000 --record "$work/rec" --frames 1
serve_fails record_no_frames "--record needs --frames" --scene-points 5000 --record "$work/rec_none"
check "record_no_frames: nothing written" test ! -e "$work/rec_none"
serve_fails pre_no_input "--pre-encoded needs --input" --pre-encoded --frames 1
serve_fails pre_ply "--pre-encoded: .*geo.ply: not a .pxf or .drc file (pre-encoded frames are sent as they are" --input "$work/geo.ply" --pre-encoded --frames 1
mkdir -p "$work/rec_mixed" && cp "$work/rec/frame_000000.pxf" "$work/rec_v1/frame_000001.drc" "$work/rec_mixed/"
serve_fails pre_mixed "--pre-encoded: .*frame_000001.drc: a .drc frame among .pxf ones" --input "$work/rec_mixed" --pre-encoded --frames 1
head -c 150 "$work/rec/frame_000000.pxf" >"$work/cut.pxf"
serve_fails pre_cut_pxf "cut.pxf: byte 0: a chunk of .* bytes cut short" --input "$work/cut.pxf" --pre-encoded --frames 1 --fps 0 --quiet \
  --bind "tcp://127.0.0.1:$port"
"$px" convert "$work/geo.ply" "$work/plain.drc" >/dev/null 2>&1
serve_fails pre_plain_drc "plain.drc: not a stream frame (no radius attribute" --input "$work/plain.drc" --pre-encoded --frames 1 --fps 0 --quiet \
  --bind "tcp://127.0.0.1:$port"
"$px" serve --input "$work/rec" --pre-encoded --quant-bits 10 --frames 1 >/dev/null 2>"$work/stderr"
exits_error "serve --pre-encoded with --quant-bits (frames are as recorded)"
"$px" serve --input "$work/rec" --pre-encoded --bind "tcp://127.0.0.1:$port" --fps 20 --quiet 2>"$work/serve_pre_err" &
serve_pid=$!
"$px" render --connect "tcp://127.0.0.1:$port" --connect-timeout 60 --display "$work/small.json" --frames 3 \
  --out "$work/out_pre" --quiet >/dev/null 2>"$work/stderr"
exits_0 "render --connect of a pre-encoded stream"
kill "$serve_pid"; wait "$serve_pid" 2>/dev/null
check "render --connect of a pre-encoded stream: report.json has the stream's counts" stream_ok "$work/out_pre/report.json"
check "serve --pre-encoded stopped by SIGTERM quietly (got: $(cat "$work/serve_pre_err"))" test ! -s "$work/serve_pre_err"
# The window on a stream (xvfb, as the view checks above): frames come, the screenshot is taken.
"$px" serve --scene-points 20000 --display "$work/small.json" --bind "tcp://127.0.0.1:$port" --fps 20 --quiet 2>"$work/serve_view_err" &
serve_pid=$!
timeout 120 xvfb-run -a -s "-screen 0 1280x1024x24" "$px" view --connect "tcp://127.0.0.1:$port" --connect-timeout 60 \
  --display "$work/small.json" --method mdibr --frames 2 --screenshot "$work/view_stream.png" >/dev/null 2>"$work/stderr"
exits_0 "view --connect of a served stream"
kill "$serve_pid"; wait "$serve_pid" 2>/dev/null
check "serve for view --connect stopped by SIGTERM quietly (got: $(cat "$work/serve_view_err"))" test ! -s "$work/serve_view_err"
check "view --connect wrote its screenshot" test -s "$work/view_stream.png"
timeout 60 xvfb-run -a -s "-screen 0 1280x1024x24" "$px" view --connect "tcp://127.0.0.1:$port" --connect-timeout 1 \
  --display "$work/small.json" --frames 1 >/dev/null 2>"$work/stderr"
exits_1 "view --connect with no publisher"
check "view --connect with no publisher: one line naming it (got: $(cat "$work/stderr"))" sh -c "test \$(wc -l <'$work/stderr') -eq 1 && grep -q 'no frame within 1 s' '$work/stderr'"

# CURVE (docs/streaming.md, "Security"): keygen's folder, serve --curve-keys and a panel
# with its keys; a panel with another folder's keys, or none, ends with the timeout's line.
check "keygen --help lists --name" sh -c "'$px' keygen --help | grep -q -- '--name'"
check "serve --help lists --curve-keys" sh -c "'$px' serve --help | grep -q -- '--curve-keys'"
check "render --help lists --curve-keys" sh -c "'$px' render --help | grep -q -- '--curve-keys'"
"$px" keygen --out "$work/keys" --name panel1 >"$work/keygen.txt" 2>"$work/stderr"
exits_0 "keygen --out --name"
check "keygen made the layout" test -s "$work/keys/server.key" -a -s "$work/keys/server.pub" -a -s "$work/keys/clients/panel1.pub" \
  -a -s "$work/keys/panel1/client.key" -a -s "$work/keys/panel1/server.pub"
check "keygen: secret keys are 0600 (got $(stat -c %a "$work/keys/server.key") $(stat -c %a "$work/keys/panel1/client.key"))" \
  test "$(stat -c %a "$work/keys/server.key")$(stat -c %a "$work/keys/panel1/client.key")" = 600600
check "keygen says what it wrote" grep -q "wrote $work/keys/server.key" "$work/keygen.txt"
cp "$work/keys/server.key" "$work/server.key.before"
"$px" keygen --out "$work/keys" >/dev/null 2>"$work/stderr"
exits_1 "keygen over an existing server key"
check "keygen over an existing server key: one line naming it (got: $(cat "$work/stderr"))" \
  sh -c "test \$(wc -l <'$work/stderr') -eq 1 && grep -q -- '$work/keys/server.key: exists: not overwritten' '$work/stderr'"
check "keygen over an existing server key: the key is kept" cmp -s "$work/keys/server.key" "$work/server.key.before"
"$px" keygen --out "$work/keys" --name panel1 >/dev/null 2>"$work/stderr"
exits_1 "keygen of an existing client"
"$px" keygen --out "$work/keys" --name 'a/b' >/dev/null 2>"$work/stderr"
exits_1 "keygen --name a/b"
check "keygen --name a/b: the command names its flag (got: $(cat "$work/stderr"))" grep -q -- "--name a/b: expected letters" "$work/stderr"
"$px" keygen --out "$work/other" --name stranger >/dev/null 2>"$work/stderr"
exits_0 "keygen of a second folder"
"$px" serve --curve-keys "$work/nokeys" --frames 1 >/dev/null 2>"$work/stderr"
exits_1 "serve --curve-keys of a missing folder"
check "serve --curve-keys of a missing folder: one line naming the file (got: $(cat "$work/stderr"))" \
  sh -c "test \$(wc -l <'$work/stderr') -eq 1 && grep -q -- '--curve-keys: $work/nokeys/server.key: cannot read' '$work/stderr'"
printf 'public-key = "tooshort"\n' >"$work/keys/clients/bad.pub"
"$px" serve --curve-keys "$work/keys" --frames 1 >/dev/null 2>"$work/stderr"
exits_1 "serve with a malformed client key"
check "malformed client key: one line naming the file and line (got: $(cat "$work/stderr"))" \
  sh -c "test \$(wc -l <'$work/stderr') -eq 1 && grep -q -- '$work/keys/clients/bad.pub: line 1: public-key: 8 characters' '$work/stderr'"
rm "$work/keys/clients/bad.pub"
expect_error curve_keys_without_connect "--curve-keys $work/keys/panel1: only with --connect" render --curve-keys "$work/keys/panel1"
expect_error curve_server_folder_to_client "this is the server's key folder" render --connect "tcp://127.0.0.1:$port" --curve-keys "$work/keys"
curve_port=$(free_port)
"$px" serve --scene-points 20000 --display "$work/small.json" --bind "tcp://127.0.0.1:$curve_port" --fps 20 \
  --curve-keys "$work/keys" >"$work/serve_curve.txt" 2>"$work/serve_curve_err" &
serve_pid=$!
"$px" render --connect "tcp://127.0.0.1:$curve_port" --curve-keys "$work/keys/panel1" --connect-timeout 60 \
  --display "$work/small.json" --frames 2 --out "$work/out_curve" --quiet >/dev/null 2>"$work/stderr"
exits_0 "render --connect --curve-keys of an encrypted stream"
check "render --connect --curve-keys: report.json says encrypted" \
  /usr/bin/python3 -c "import json,sys; s=json.load(open(sys.argv[1]))['stream']; sys.exit(0 if s['encrypted'] and s['received'] >= 1 and s['handshakes'] >= 1 else 1)" \
  "$work/out_curve/report.json"
# unauthorized: the right server.pub, a client key not in clients/; wrongserver: another
# folder's keys; plaintext: no keys.
mkdir -p "$work/unauthorized" && cp "$work/other/stranger/client.key" "$work/keys/panel1/server.pub" "$work/unauthorized/"
for who in unauthorized wrongserver plaintext; do
  case $who in
    unauthorized) keys=(--curve-keys "$work/unauthorized") ;;
    wrongserver) keys=(--curve-keys "$work/other/stranger") ;;
    plaintext) keys=() ;;
  esac
  started=$(date +%s)
  timeout 60 "$px" render --connect "tcp://127.0.0.1:$curve_port" "${keys[@]}" --connect-timeout 3 --display "$work/small.json" \
    --frames 1 --out "$work/out_curve_$who" >/dev/null 2>"$work/stderr_$who"
  exits_1 "render --connect of an encrypted stream, $who"
  check "$who: one line, the timeout's, with the handshake's failure (got: $(cat "$work/stderr_$who"))" \
    sh -c "test \$(wc -l <'$work/stderr_$who') -eq 1 && grep -q 'no frame within 3 s (.* handshake(s) failed' '$work/stderr_$who'"
  check "$who: gave up well within 60 s" test $(($(date +%s) - started)) -lt 30
  check "$who: nothing written" test -z "$(ls -A "$work/out_curve_$who" 2>/dev/null)"
done
check "unauthorized: the publisher refused the key" grep -q "the publisher refused this client's key (ZAP status 400)" "$work/stderr_unauthorized"
check "unauthorized, wrongserver: authentication may be the cause" \
  sh -c "grep -q 'authentication may be the cause' '$work/stderr_unauthorized' && grep -q 'authentication may be the cause' '$work/stderr_wrongserver'"
check "plaintext: asks whether the publisher encrypts" grep -q "does the publisher encrypt (CURVE keys)?" "$work/stderr_plaintext"
kill "$serve_pid"; wait "$serve_pid" 2>/dev/null
check "serve --curve-keys says it is encrypted (got: $(cat "$work/serve_curve_err" | head -1))" grep -q "encrypted (CURVE), 1 client key(s) authorized" "$work/serve_curve_err"
check "serve --curve-keys counts the clients let in and refused (got: $(cat "$work/serve_curve.txt"))" \
  grep -q "1 client(s) let in, [1-9][0-9]* refused (the last: .* from 127.0.0.1)" "$work/serve_curve.txt"

# An independent peer (Debian's python3-zmq: /usr/bin/python3, whatever python3 is first on
# the PATH) that sends only bad messages: each rejected, then the one-line error names why.
peer_port=$(free_port)
/usr/bin/python3 - "$peer_port" <<'PY' &
import os, sys, time, zmq
s = zmq.Context().socket(zmq.PUB)
s.setsockopt(zmq.LINGER, 0)
s.bind("tcp://127.0.0.1:%s" % sys.argv[1])
end = time.time() + 60
while time.time() < end:
    s.send(os.urandom(500))                     # random bytes
    s.send(b"NOPE" + bytes(36) + b"payload")    # wrong magic
    time.sleep(0.02)
PY
peer_pid=$!
timeout 60 "$px" render --connect "tcp://127.0.0.1:$peer_port" --connect-timeout 3 --out "$work/out_badpeer" >/dev/null 2>"$work/stderr"
exits_1 "render --connect to a peer sending garbage"
check "garbage peer: one line naming the rejection (got: $(cat "$work/stderr"))" sh -c "test \$(wc -l <'$work/stderr') -eq 1 && grep -q 'message(s) rejected, the last: frame message: ' '$work/stderr'"
kill "$peer_pid"; wait "$peer_pid" 2>/dev/null

# The GL backend (docs/gpu.md): headless EGL, llvmpipe here and in CI. MVR's EIA equals the
# CPU's byte for byte on llvmpipe (IEEE floats, no fused multiply-adds where the shaders say
# precise); no GL driver at all is a one-line error.
"$px" render --backend gl --method mvr --scene-points 5000 --display "$work/small.json" --save-view 2,3 --out "$work/gl" --quiet 2>"$work/stderr"
exits_0 "render --backend gl"
"$px" render --method mvr --scene-points 5000 --display "$work/small.json" --save-view 2,3 --out "$work/gl_cpu" --quiet 2>"$work/stderr"
exits_0 "render --backend cpu (to compare)"
check "render --backend gl: the EIA is the CPU's byte for byte" cmp -s "$work/gl/eia.png" "$work/gl_cpu/eia.png"
check "render --backend gl: view 2,3 is the CPU's byte for byte" cmp -s "$work/gl/view_2_3.png" "$work/gl_cpu/view_2_3.png"
check "render --backend gl: report.json names the backend and its renderer" \
  python3 -c "import json,sys; b=json.load(open(sys.argv[1]))['backend']; sys.exit(not (b['name']=='gl' and b['renderer'] and b['egl_platform'] in ('device','surfaceless')))" "$work/gl/report.json"
check "render --backend cpu: report.json says cpu" \
  python3 -c "import json,sys; sys.exit(json.load(open(sys.argv[1]))['backend'] != {'name': 'cpu'})" "$work/gl_cpu/report.json"
# MDIBR on the GPU (references, both warping passes, hole filling from the previous frame
# kept there, the box filter): its EIA and views the CPU's byte for byte on llvmpipe, also on
# a later frame of the animation; and so is the area warp (--quality fast).
"$px" render --backend gl --method mdibr --frames 2 --scene-points 5000 --display "$work/small.json" --save-view 2,3 --out "$work/gl_mdibr" --quiet 2>"$work/stderr"
exits_0 "render --backend gl --method mdibr"
"$px" render --method mdibr --quality high --frames 2 --scene-points 5000 --display "$work/small.json" --save-view 2,3 --out "$work/gl_mdibr_cpu" --quiet 2>"$work/stderr"
exits_0 "render --method mdibr --quality high on the cpu (the GL backend's default quality; the guard band on for both)"
check "render --backend gl --method mdibr: frame 2's EIA is the CPU's byte for byte" cmp -s "$work/gl_mdibr/eia.png" "$work/gl_mdibr_cpu/eia.png"
check "render --backend gl --method mdibr: view 2,3 is the CPU's byte for byte" cmp -s "$work/gl_mdibr/view_2_3.png" "$work/gl_mdibr_cpu/view_2_3.png"
check "render --backend gl --method mdibr: report.json's holes are the CPU's, some from the previous frame" \
  python3 -c "import json,sys; a=json.load(open(sys.argv[1]))['holes']; b=json.load(open(sys.argv[2]))['holes']; sys.exit(not (a == b and a['from_previous_frame'] > 0))" "$work/gl_mdibr/report.json" "$work/gl_mdibr_cpu/report.json"
"$px" render --backend gl --method mdibr --guard-band off --scene-points 5000 --display "$work/small.json" --out "$work/gl_mdibr_off" --quiet 2>"$work/stderr"
exits_0 "render --backend gl --method mdibr --guard-band off"
"$px" render --method mdibr --quality high --guard-band off --scene-points 5000 --display "$work/small.json" --out "$work/gl_mdibr_off_cpu" --quiet 2>"$work/stderr"
exits_0 "render --method mdibr --quality high --guard-band off on the cpu"
check "--guard-band off: the GL backend's EIA is the CPU's byte for byte" cmp -s "$work/gl_mdibr_off/eia.png" "$work/gl_mdibr_off_cpu/eia.png"
"$px" render --backend gl --method mdibr --scene-points 5000 --display "$work/small.json" --out "$work/gl_mdibr_on" --quiet 2>"$work/stderr"
exits_0 "render --backend gl --method mdibr, one frame (the guard band on)"
check "--guard-band on and off differ on the GL backend" bash -c '! cmp -s "$1" "$2"' _ "$work/gl_mdibr_off/eia.png" "$work/gl_mdibr_on/eia.png"
# compare: two EIAs view by view (what gpu-bench.sh checks the GPU's pictures with).
"$px" compare "$work/gl_mdibr_cpu/eia.png" "$work/gl_mdibr/eia.png" --display "$work/small.json" --min-ssim 0.999 --json "$work/cmp.json" >"$work/stdout" 2>"$work/stderr"
exits_0 "compare: the GL backend's EIA against the CPU's, view by view"
check "compare: every view identical, in the JSON and the summary line" \
  python3 -c "import json,sys; j=json.load(open(sys.argv[1])); sys.exit(not (j['views'] == j['identical'] > 1 and j['ssim_min'] == 1.0))" "$work/cmp.json"
check "compare: the summary line" grep -q "views: SSIM mean 1.000000, min 1.000000 (view 0,0); PSNR mean .* identical" "$work/stdout"
"$px" compare "$work/gl_mdibr_off/eia.png" "$work/gl_mdibr_on/eia.png" --display "$work/small.json" --min-ssim 0.9999 >"$work/stdout" 2>"$work/stderr"
exits_1 "compare --min-ssim below the worst view"
check "compare --min-ssim: one line naming the worst view" grep -q "^parallax: compare: SSIM 0\.[0-9]* (view [0-9]*,[0-9]*) is below --min-ssim 0.999900$" "$work/stderr"
"$px" compare "$work/gl_mdibr_on/eia.png" "$work/gl_mdibr_on/eia.png" --display paper >"$work/stdout" 2>"$work/stderr"
exits_1 "compare: an EIA of another display"
check "compare: another display's EIA named" grep -q "^parallax: compare: .*eia.png is [0-9]* x [0-9]*, not an EIA of --display paper (3840 x 2160)$" "$work/stderr"
"$px" compare "$work/gl_mdibr_on/eia.png" "$work/gl_mdibr/view_2_3.png" >"$work/stdout" 2>"$work/stderr"
exits_1 "compare: pictures of two sizes"
check "compare: two sizes named" grep -q "^parallax: compare: .* is [0-9]* x [0-9]*, .*view_2_3.png is [0-9]* x [0-9]*: not the same size$" "$work/stderr"
"$px" compare "$work/gl_mdibr_on/eia.png" "$work/nothing.png" >"$work/stdout" 2>"$work/stderr"
exits_1 "compare: a missing file"
check "compare: the missing file named in one line" test "$(wc -l <"$work/stderr")" -eq 1 -a -n "$(grep nothing.png "$work/stderr")"
"$px" render --backend gl --method mdibr --quality fast --frames 2 --scene-points 5000 --display "$work/small.json" --save-view 2,3 --out "$work/gl_fast" --quiet 2>"$work/stderr"
exits_0 "render --backend gl --method mdibr --quality fast"
"$px" render --method mdibr --quality fast --frames 2 --scene-points 5000 --display "$work/small.json" --save-view 2,3 --out "$work/gl_fast_cpu" --quiet 2>"$work/stderr"
exits_0 "render --method mdibr --quality fast (to compare)"
check "render --backend gl --quality fast: frame 2's EIA is the CPU's byte for byte" cmp -s "$work/gl_fast/eia.png" "$work/gl_fast_cpu/eia.png"
check "render --backend gl --quality fast: view 2,3 is the CPU's byte for byte" cmp -s "$work/gl_fast/view_2_3.png" "$work/gl_fast_cpu/view_2_3.png"
check "render --backend gl --quality fast: report.json says fast, its holes the CPU's, some from the previous frame" \
  python3 -c "import json,sys; a=json.load(open(sys.argv[1])); b=json.load(open(sys.argv[2])); sys.exit(not (a['quality'] == 'fast' and a['holes'] == b['holes'] and a['holes']['from_previous_frame'] > 0))" "$work/gl_fast/report.json" "$work/gl_fast_cpu/report.json"
check "--quality fast and high differ on the GL backend" bash -c '! cmp -s "$1" "$2"' _ "$work/gl_fast/eia.png" "$work/gl_mdibr/eia.png"
"$px" compare "$work/gl_fast_cpu/eia.png" "$work/gl_fast/eia.png" --display "$work/small.json" --min-ssim 0.999 >"$work/stdout" 2>"$work/stderr"
exits_0 "compare: the GL backend's fast EIA against the CPU's, every view within 0.999"
"$px" bench --backend gl --method mdibr --display "$work/small.json" --scene-points 5000 --frames 2 --warmup 1 --quiet --json "$work/gl_mdibr_bench.json" 2>"$work/stderr"
exits_0 "bench --backend gl --method mdibr"
check "bench --backend gl, mdibr: JSON names the backend, the warping stages timed on the GPU's clock" \
  python3 -c "import json,sys; j=json.load(open(sys.argv[1])); s=j['stages']; sys.exit(not (j['backend']['name']=='gl' and j['backend']['stage_clock']=='gl_timestamp' and j['fps'] > 0 and 0 < j['device_ms_median'] <= j['frame_ms_median'] and j['device_fps'] > 0 and all(s.get(k, 0) > 0 for k in ('references','warp_horizontal','warp_vertical','fill_holes','resolve'))))" "$work/gl_mdibr_bench.json"
check "bench --backend gl, mdibr: nothing read back a timed frame (the hole counts stay on the GPU: no report asks)" \
  python3 -c "import json,sys; j=json.load(open(sys.argv[1])); sys.exit(not (j['read_backs_median'] == 0))" "$work/gl_mdibr_bench.json"
# Each camera's choice on the GPU (PARALLAX_GL_GPU_SELECT=1): the points splatted stay there,
# read back only when asked for; bench asks once for the frame it reports, so its count is the
# host choice's and a timed frame reads back 4 buffers fewer (the 2 chunk tables and the
# chunks' bounds, whose depth range comes with the plan), no count: 1 (the plan; the grid is made on
# the GPU, its depth speculated).
PARALLAX_GL_GPU_LOD=1 "$px" bench --backend gl --method mdibr --display "$work/small.json" --scene-points 5000 --frames 2 --warmup 1 --quiet --json "$work/gl_choice_host.json" 2>"$work/stderr"
exits_0 "bench --backend gl --method mdibr, PARALLAX_GL_GPU_LOD=1"
PARALLAX_GL_GPU_LOD=1 PARALLAX_GL_GPU_SELECT=1 "$px" bench --backend gl --method mdibr --display "$work/small.json" --scene-points 5000 --frames 2 --warmup 1 --quiet --json "$work/gl_choice_gpu.json" 2>"$work/stderr"
exits_0 "bench --backend gl --method mdibr, PARALLAX_GL_GPU_LOD=1 PARALLAX_GL_GPU_SELECT=1"
check "bench, the choice on the GPU: the host choice's points splatted, no count read back a timed frame" \
  python3 -c "import json,sys; h,g=(json.load(open(f)) for f in sys.argv[1:]); sys.exit(not ('gpu_select' in g['stages'] and 'gpu_select' not in h['stages'] and g['points_splatted'] == h['points_splatted'] > 0 and g['read_backs_median'] == h['read_backs_median'] - 4 == 1))" "$work/gl_choice_host.json" "$work/gl_choice_gpu.json"
"$px" eval --backend gl --methods mdibr-fast --sweep '' --lod-sweep '' --scene-points 5000 --display "$work/small.json" --out "$work/gl_eval_fast" --quiet 2>"$work/stderr"
exits_0 "eval --backend gl --methods mdibr-fast"
# (--quality high: the CPU's plain quality, so that the fast case is named mdibr-fast as on gl)
"$px" eval --methods mdibr-fast --quality high --sweep '' --lod-sweep '' --scene-points 5000 --display "$work/small.json" --out "$work/gl_eval_fast_cpu" --quiet 2>"$work/stderr"
exits_0 "eval --methods mdibr-fast (to compare)"
check "eval --backend gl --methods mdibr-fast: the CPU's SSIM and PSNR" \
  python3 -c "import json,sys; a,b=(json.load(open(f))['methods']['mdibr-fast'] for f in sys.argv[1:]); sys.exit(not all(a[k] == b[k] for k in ('ssim_mean','ssim_min','psnr_mean','holes')))" "$work/gl_eval_fast/quality.json" "$work/gl_eval_fast_cpu/quality.json"
# PRR on the GPU (the voxels binned there, the CPU's table, 32-bit keys): its EIA and views the
# CPU's byte for byte on llvmpipe, a later frame's too, at S = 2; bench times its stages on the
# GPU's clock; eval scores it as the CPU does.
"$px" render --backend gl --method prr --supersample 2 --frames 2 --scene-points 5000 --display "$work/small.json" --save-view 2,3 --out "$work/gl_prr" --quiet 2>"$work/stderr"
exits_0 "render --backend gl --method prr"
"$px" render --method prr --supersample 2 --frames 2 --scene-points 5000 --display "$work/small.json" --save-view 2,3 --out "$work/gl_prr_cpu" --quiet 2>"$work/stderr"
exits_0 "render --method prr (to compare)"
check "render --backend gl --method prr: frame 2's EIA is the CPU's byte for byte" cmp -s "$work/gl_prr/eia.png" "$work/gl_prr_cpu/eia.png"
check "render --backend gl --method prr: view 2,3 is the CPU's byte for byte" cmp -s "$work/gl_prr/view_2_3.png" "$work/gl_prr_cpu/view_2_3.png"
check "render --backend gl --method prr: the points binned are the CPU's" \
  python3 -c "import json,sys; a,b=(json.load(open(f)) for f in sys.argv[1:]); sys.exit(not (a['points_splatted'] == b['points_splatted'] > 0))" "$work/gl_prr/report.json" "$work/gl_prr_cpu/report.json"
"$px" bench --backend gl --method prr --display "$work/small.json" --scene-points 5000 --frames 2 --warmup 1 --quiet --json "$work/gl_prr_bench.json" 2>"$work/stderr"
exits_0 "bench --backend gl --method prr"
check "bench --backend gl --method prr: its stages timed on the GPU's clock" \
  python3 -c "import json,sys; j=json.load(open(sys.argv[1])); s=j['stages']; sys.exit(not (j['backend']['name']=='gl' and 0 < j['device_ms_median'] <= j['frame_ms_median'] and all(s.get(k, 0) > 0 for k in ('prr_bin','prr_retrace','resolve'))))" "$work/gl_prr_bench.json"
check "bench --backend gl --method prr: nothing read back a timed frame (the voxel list sized from a bound, its dispatches on the GPU)" \
  python3 -c "import json,sys; j=json.load(open(sys.argv[1])); sys.exit(not (j['read_backs_median'] == 0))" "$work/gl_prr_bench.json"
"$px" bench --method prr --display "$work/small.json" --scene-points 5000 --frames 2 --warmup 1 --quiet --json "$work/gl_prr_bench_cpu.json" 2>"$work/stderr"
exits_0 "bench --method prr (to compare)"
check "bench --backend gl --method prr: the points binned and voxels occupied (read once, after the frames) are the CPU's" \
  python3 -c "import json,sys; a,b=(json.load(open(f)) for f in sys.argv[1:]); sys.exit(not (a['points_splatted'] == b['points_splatted'] > 0 and a['prr']['voxels'] == b['prr']['voxels'] > 0))" "$work/gl_prr_bench.json" "$work/gl_prr_bench_cpu.json"
"$px" eval --backend gl --methods prr --sweep '' --lod-sweep '' --scene-points 5000 --display "$work/small.json" --out "$work/gl_eval_prr" --quiet 2>"$work/stderr"
exits_0 "eval --backend gl --methods prr"
"$px" eval --methods prr --sweep '' --lod-sweep '' --scene-points 5000 --display "$work/small.json" --out "$work/gl_eval_prr_cpu" --quiet 2>"$work/stderr"
exits_0 "eval --methods prr (to compare)"
check "eval --backend gl --methods prr: the CPU's SSIM and PSNR" \
  python3 -c "import json,sys; a,b=(json.load(open(f))['methods']['prr'] for f in sys.argv[1:]); sys.exit(not all(a[k] == b[k] for k in ('ssim_mean','ssim_min','psnr_mean')))" "$work/gl_eval_prr/quality.json" "$work/gl_eval_prr_cpu/quality.json"
expect_error bad_backend "--backend: vulkan not in" render --backend vulkan --display "$work/small.json"
# No GL driver: glvnd finds no vendor library, so EGL offers no platform.
__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json "$px" render --backend gl --display "$work/small.json" --out "$work/out_nogl" >/dev/null 2>"$work/stderr"
exits_1 "render --backend gl without a GL driver"
check "no GL driver: one line naming what is missing (got: $(cat "$work/stderr"))" \
  sh -c "test \$(wc -l <'$work/stderr') -eq 1 && grep -q '^parallax: GL backend: EGL offers no headless platform' '$work/stderr'"
check "no GL driver: nothing written" test -z "$(ls -A "$work/out_nogl" 2>/dev/null)"
__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json "$px" render --scene-points 5000 --display "$work/small.json" --out "$work/out_nogl_cpu" --quiet 2>"$work/stderr"
exits_0 "render --backend cpu without a GL driver (the CPU never needs GL)"
"$px" bench --backend gl --method mvr --scene-points 5000 --display "$work/small.json" --frames 2 --warmup 1 --quiet --json "$work/gl_bench.json" 2>"$work/stderr"
exits_0 "bench --backend gl --method mvr"
check "bench --backend gl: JSON names the backend, frames timed with the GPU's stages" \
  python3 -c "import json,sys; j=json.load(open(sys.argv[1])); sys.exit(not (j['backend']['name']=='gl' and j['fps'] > 0 and 'splat' in j['stages']))" "$work/gl_bench.json"
"$px" eval --backend gl --methods mvr,mdibr --sweep '' --lod-sweep '' --scene-points 5000 --display "$work/small.json" --out "$work/gl_eval" --quiet 2>"$work/stderr"
exits_0 "eval --backend gl --methods mvr,mdibr"
check "eval --backend gl: quality.json names the backend" \
  python3 -c "import json,sys; sys.exit(json.load(open(sys.argv[1]))['backend']['name'] != 'gl')" "$work/gl_eval/quality.json"

# tools/gpu-bench.sh (docs/gpu.md, "Running on a GPU machine") from the checkout, on this
# machine's GL: the quick paper-1m case, one JSON; without a 4.5 context one line and no JSON.
gpubench=$(cd "$(dirname "$0")/../.." && pwd)/tools/gpu-bench.sh
bash "$gpubench" --parallax "$px" --quick --only paper-1m,paper-1m-gpu,agreement --out "$work/gpubench" >/dev/null 2>"$work/stderr"
exits_0 "gpu-bench.sh --quick --only paper-1m,paper-1m-gpu,agreement"
check "gpu-bench.sh: one JSON with the renderer, the GL and CPU runs timed, MDIBR at high and fast, with the device time" python3 -c "
import json, sys
j = json.load(open(sys.argv[1]))
runs = {(r['backend'], r['method'], r['quality']): r for r in j['runs'] if r['case'] == 'paper-1m'}
gl, cpu, mdibr, fast = runs[('gl', 'mvr', 'auto')], runs[('cpu', 'mvr', 'auto')], runs[('gl', 'mdibr', 'high')], runs[('gl', 'mdibr', 'fast')]
ok = j['quick'] and j['gpu']['gl_renderer'] == gl['bench']['backend']['renderer'] and len(j['runs']) == 7
# paper-1m-gpu: MVR and MDIBR at high and fast with the points moved, levelled and chosen on the GPU.
gpu = [r for r in j['runs'] if r['case'] == 'paper-1m-gpu']
ok = ok and sorted((r['method'], r['quality']) for r in gpu) == [('mdibr', 'fast'), ('mdibr', 'high'), ('mvr', 'auto')]
ok = ok and all(r['status'] == 'ok' and r['args'].startswith('PARALLAX_GL_GPU_LOD=1 PARALLAX_GL_GPU_SELECT=1 ')
                and 'gpu_select' in r['bench']['stages_device'] and r['bench']['host_ms_median'] > 0 for r in gpu)
ok = ok and all(r['status'] == 'ok' and r['bench']['quality'] == q and r['device_fps'] == r['bench']['device_fps'] > 0 for r, q in ((mdibr, 'high'), (fast, 'fast')))
ok = ok and cpu['device_fps'] is None
ok = ok and all(r['status'] == 'ok' and r['case'] == 'paper-1m' and r['fps'] == r['bench']['fps'] > 0 and r['bench']['frames'] == 2
                and r['bench']['display']['panel_px'] == [384, 216] and r['bench']['points'] == 20000 for r in (gl, cpu))
ok = ok and gl['bench']['backend']['name'] == 'gl' and cpu['bench']['backend']['name'] == 'cpu'
sys.exit(not ok)" "$work/gpubench/gpu-bench.json"
check "gpu-bench.sh: the agreement of the GPU's pictures with the CPU's, every view identical on llvmpipe" python3 -c "
import json, sys
j = json.load(open(sys.argv[1]))
a = {(r['method'], r['quality'], r['splat'], 'PARALLAX_GL_GPU_SELECT=1' in r['env']): r for r in j['agreement']}
ok = set(a) == {('mvr', 'high', '32bit', False), ('mdibr', 'high', '32bit', False), ('mdibr', 'fast', '32bit', False),
                ('mdibr', 'high', '32bit', True)} and j['gpu']['int64_fallback'] is None
ok = ok and all(r['status'] == 'ok' and r['error'] is None and r['compare']['views'] == 64 == r['compare']['identical'] for r in a.values())
sys.exit(not ok)" "$work/gpubench/gpu-bench.json"
# Where the 64-bit splat does not compile (forced on llvmpipe, which lacks the extensions), every
# run takes the 32-bit path, and the JSON says why.
PARALLAX_GL_INT64_FORCE=1 bash "$gpubench" --parallax "$px" --quick --only paper-1m --out "$work/gpubench64" >/dev/null 2>"$work/stderr"
exits_0 "gpu-bench.sh with a 64-bit splat that does not compile"
check "gpu-bench.sh: the 64-bit splat's failure recorded, the runs on the 32-bit path" python3 -c "
import json, sys
j = json.load(open(sys.argv[1]))
f = j['gpu']['int64_fallback'] or ''
ok = 'did not compile' in f and 'GL_NV_shader_atomic_int64' in f and j['agreement'] == []
ok = ok and len(j['runs']) == 4 and all(r['status'] == 'ok' and r['bench']['backend'].get('atomic_int64', False) is False for r in j['runs'])
sys.exit(not ok)" "$work/gpubench64/gpu-bench.json"
MESA_GL_VERSION_OVERRIDE=3.3 bash "$gpubench" --parallax "$px" --quick --out "$work/gpubench_nogl" >/dev/null 2>"$work/stderr"
exits_1 "gpu-bench.sh without an OpenGL 4.5 context"
check "gpu-bench.sh without a 4.5 context: one line saying so (got: $(cat "$work/stderr"))" \
  sh -c "test \$(wc -l <'$work/stderr') -eq 1 && grep -q '^gpu-bench: no OpenGL 4.5 context: .*OpenGL 4.5' '$work/stderr'"
check "gpu-bench.sh without a 4.5 context: no JSON" test ! -e "$work/gpubench_nogl/gpu-bench.json"
bash "$gpubench" --parallax "$px" --only paper-2m --out "$work/gpubench_bad" >/dev/null 2>"$work/stderr"
exits_1 "gpu-bench.sh --only with an unknown case"
check "gpu-bench.sh --only paper-2m: one line naming the case (got: $(cat "$work/stderr"))" \
  sh -c "test \$(wc -l <'$work/stderr') -eq 1 && grep -q '^gpu-bench: --only paper-2m: unknown case' '$work/stderr'"

# Large scans: radii only where views splat the input (--radii), and --lod-cache (a still
# PLY's level of detail built out of core and cached; docs/large-scans.md).
python3 - "$work/sheet.ply" <<'PY'
import random, struct, sys
random.seed(3)
n = 120000
with open(sys.argv[1], "wb") as f:
    f.write(("ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
             "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n" % n).encode())
    f.write(b"".join(struct.pack("<fffBBB", random.uniform(0, 4), random.uniform(0, 3), 0.1 * random.random(),
                                 random.randrange(256), 120, 40) for _ in range(n)))
PY
"$px" render --input "$work/sheet.ply" --display "$work/small.json" --method mvr --radii auto --out "$work/out_radii_auto" --quiet 2>"$work/stderr"
exits_0 "render --radii auto"
"$px" render --input "$work/sheet.ply" --display "$work/small.json" --method mvr --out "$work/out_radii_default" --quiet 2>"$work/stderr"
exits_0 "render (radii by default)"

"$px" render --input "$work/sheet.ply" --display "$work/small.json" --method mvr --radii knn --out "$work/out_radii_knn" --quiet 2>"$work/stderr"
exits_0 "render --radii knn"
check "--radii knn is the default (docs/results.md)" cmp -s "$work/out_radii_default/eia.png" "$work/out_radii_knn/eia.png"
check "--radii auto: a dense sheet gets no k-NN radii, no level 0, the sort builder; knn: the octree's whole hierarchy" python3 -c "
import json, sys
a = json.load(open('$work/out_radii_auto/report.json')); k = json.load(open('$work/out_radii_knn/report.json'))
ok = a['stages']['radii'] < k['stages']['attributes'] and a['lod']['levels'][0]['cell_m'] > 0 and a['lod']['method'] == 'sort'
ok = ok and k['lod']['levels'][0]['cell_m'] == 0 and k['lod']['method'] == 'octree' and 'radii' not in k['stages']
sys.exit(not ok)"
expect_error radii_bad "--radii: voxels not in {auto,knn}" render --input "$work/sheet.ply" --radii voxels
"$px" render --input "$work/sheet.ply" --display "$work/small.json" --method mvr --lod-cache "$work/lodcache" --out "$work/out_cache1" --quiet 2>"$work/stderr"
exits_0 "render --lod-cache (built)"
"$px" render --input "$work/sheet.ply" --display "$work/small.json" --method mvr --lod-cache "$work/lodcache" --out "$work/out_cache2" --quiet 2>"$work/stderr"
exits_0 "render --lod-cache (read)"
check "--lod-cache: one cache file; the first run builds it, the second reads it, the same EIA" python3 -c "
import json, sys, os
a = json.load(open('$work/out_cache1/report.json'))['lod_cache']; b = json.load(open('$work/out_cache2/report.json'))['lod_cache']
files = os.listdir('$work/lodcache')
ok = not a['hit'] and b['hit'] and a['path'] == b['path'] and len(files) == 1 and files[0].endswith('.pxlod')
ok = ok and open('$work/out_cache1/eia.png', 'rb').read() == open('$work/out_cache2/eia.png', 'rb').read()
sys.exit(not ok)"
touch -d '2020-01-01' "$work/sheet.ply"
"$px" render --input "$work/sheet.ply" --display "$work/small.json" --method mvr --lod-cache "$work/lodcache" --out "$work/out_cache3" 2>"$work/stderr" >/dev/null
exits_0 "render --lod-cache after the file changed"
check "--lod-cache: a changed file is rebuilt and said so (got: $(cat "$work/stderr"))" grep -q "the file changed since" "$work/stderr"
expect_error lod_cache_sequence "--lod-cache .*: takes one binary PLY file" render --input "$work/rec_v1" --lod-cache "$work/lodcache2"
expect_error lod_cache_scene "--lod-cache .*: takes a still file" render --lod-cache "$work/lodcache2"
expect_error lod_cache_ascii "an ASCII PLY; reading in blocks takes binary PLY" render --input "$work/geo.ply" --lod-cache "$work/lodcache2"
expect_error lod_cache_no_lod "--lod-cache needs the level of detail" render --input "$work/sheet.ply" --lod-cache "$work/lodcache2" --lod-tolerance 0
expect_error lod_cache_color "--lod-cache builds out of core from a file's own colour (rgb), not --color elevation" \
  render --input "$work/sheet.ply" --lod-cache "$work/lodcache2" --color elevation
check "--lod-cache errors leave no cache folder behind" test ! -e "$work/lodcache2"

# One set of render options (issue 25): each command takes the options that apply to it and
# refuses, in one line, what it cannot honour; enums are checked where they are parsed.
one_line() {  # one_line NAME PATTERN: after a command that must fail: an error status, one line matching PATTERN
  local rc=$?
  check "$1 fails (got $rc)" test "$rc" -ge 1 -a "$rc" -le 127
  check "$1: one line matching '$2' (got: $(cat "$work/stderr"))" sh -c "test \$(wc -l <'$work/stderr') -eq 1 && grep -q -- '$2' '$work/stderr'"
}
"$px" quilt --backend gl --out "$work/quilt_gl" >/dev/null 2>"$work/stderr"
one_line "quilt --backend (MVR on the CPU)" "not expected: .*--backend"
"$px" bench --display "$work/small.json" --scene-points 5000 --still --frames 1 --quiet 2>"$work/stderr"
one_line "bench --still on the animated default scene" "--still: .* has frames of its own"
"$px" bench --display "$work/small.json" --input "$work/sheet.ply" --still --turn 1 --frames 1 --quiet 2>"$work/stderr"
one_line "bench --still with --turn" "--turn turns a still file; --still keeps it still"
"$px" bench --display "$work/small.json" --input "$work/sheet.ply" --still --turn-camera --frames 1 --quiet 2>"$work/stderr"
one_line "bench --still with --turn-camera" "--turn-camera turns the camera; --still keeps it still"
"$px" bench --display "$work/small.json" --scene-points 5000 --turn-camera --frames 1 --quiet 2>"$work/stderr"
one_line "bench --turn-camera on the animated default scene" "--turn-camera: .* has frames of its own"
# The camera turning about a still file on the GL backend: the host's part of the frame from its
# own stages, the levels prepared on the GPU, and the pictures the CPU backend's.
"$px" bench --backend gl --method mdibr --display "$work/small.json" --input "$work/sheet.ply" --turn-camera --quality high --frames 3 --warmup 1 --quiet \
  --json "$work/gl_camera_bench.json" --save-eia "$work/gl_camera.png" 2>"$work/stderr"
exits_0 "bench --backend gl --turn-camera"
check "bench --backend gl --turn-camera: host_ms_median the host's stages, prepare_levels on the GPU's clock, the camera turned" \
  python3 -c "import json,sys; j=json.load(open(sys.argv[1])); h=j['stages_host']; d=j['stages_device']; sys.exit(not (j['host_ms_median'] > 0 and j['host_cpu_ms_median'] > 0 and j['dispatches_median'] > 0 and j['host_ms_median'] + j['device_ms_median'] <= 1.05 * j['frame_ms_median'] and {'pose','select','upload','tables'} <= set(h) and {'prepare_levels','references','warp_vertical'} <= set(d) and 'camera turned' in j['motion']))" "$work/gl_camera_bench.json"
"$px" bench --method mdibr --display "$work/small.json" --input "$work/sheet.ply" --turn-camera --quality high --frames 3 --warmup 1 --quiet --save-eia "$work/cpu_camera.png" 2>"$work/stderr"
exits_0 "bench --turn-camera (the CPU backend)"
check "bench --turn-camera: the GL backend's last EIA is the CPU's" cmp -s "$work/cpu_camera.png" "$work/gl_camera.png"
"$px" serve --lod-tolerance 0.5 --frames 1 --quiet 2>"$work/stderr"
one_line "serve --lod-tolerance without --display" "--lod-tolerance: the display-aware level of detail, only with --display"
expect_error lod_cache_knn "--lod-cache: not with --radii knn" render --input "$work/sheet.ply" --lod-cache "$work/lodcache3" --radii knn
expect_error guard_band_enum "--guard-band: maybe not in {on,off}" view --guard-band maybe
expect_error radii_enum "--radii: exact not in {auto,knn}" eval --radii exact
expect_error eval_ref_scale_range "not in range 1 to 16" eval --ref-scale 17
xvfb-run -a -s "-screen 0 1280x1024x24" "$px" view --display "$work/small.json" --scene-points 2000 --fullscreen --monitor 5 --frames 1 \
  --screenshot "$work/monitor5.png" >/dev/null 2>"$work/stderr"
one_line "view --monitor beyond the monitors" "--monitor 5: there are 1 monitor(s)"
"$px" view --display "$work/small.json" --guard-band off --radii knn --fit none --lod-method octree --help >/dev/null 2>"$work/stderr"
exits_0 "view takes --guard-band, --radii, --fit and --lod-method"
# A display JSON: an unknown key is an error naming it; the display report.json writes reads back.
echo '{"panel_px": [240, 135], "lens_px": [5, 5], "fov": 40, "fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": 0.3456}' >"$work/typo.json"
expect_error display_unknown_key 'unknown key "fov"' render --display "$work/typo.json"
python3 -c "import json, sys; json.dump(json.load(open(sys.argv[1]))['display'], open(sys.argv[2], 'w'))" "$work/good/report.json" "$work/back.json"
"$px" render --display "$work/back.json" --scene-points 5000 --out "$work/display_back" --quiet 2>"$work/stderr"
exits_0 "a report's display (views, lenses) reads back"
echo '{"panel_px": [240, 135], "lens_px": [5, 5], "lenses": [40, 27], "fov_deg": 40, "viewing_distance_m": 2, "panel_width_m": 0.3456}' >"$work/lenses.json"
expect_error display_lenses '"lenses" must be the whole lenses' render --display "$work/lenses.json"
# eval's two scales apart: --truth-supersample (the ground truth), --supersample / --ref-scale (the methods).
"$px" eval --display "$work/small.json" --scene-points 5000 --methods mdibr --sweep '' --views-sample 1 --truth-supersample 2 --ref-scale 3 \
  --save-view 1,1 --out "$work/eval_scales" --quiet 2>"$work/stderr"
exits_0 "eval --truth-supersample 2 --ref-scale 3 --save-view 1,1"
check "eval's ground truth at --truth-supersample" python3 -c "import json, sys; q = json.load(open(sys.argv[1])); sys.exit(not (q['ground_truth']['supersample'] == 2 and q['methods']['mdibr']['supersample'] == 3))" "$work/eval_scales/quality.json"
check "eval --save-view wrote saved/mdibr/view_1_1.png" test -s "$work/eval_scales/saved/mdibr/view_1_1.png"
"$px" bench --display "$work/small.json" --scene-points 5000 --frames 1 --warmup 0 --quiet --save-eia "$work/bench_eia.png" 2>"$work/stderr"
exits_0 "bench --save-eia"
check "bench --save-eia wrote the EIA" test -s "$work/bench_eia.png"
# --json [FILE]: one meaning; no FILE prints it (info's old --json FILE spelling still reads FILE).
"$px" bench --display "$work/small.json" --scene-points 5000 --frames 1 --warmup 0 --json >"$work/bench_stdout.json" 2>"$work/stderr"
exits_0 "bench --json (no file)"
check "bench --json alone prints the JSON, only" python3 -c "import json, sys; json.load(open(sys.argv[1]))" "$work/bench_stdout.json"
"$px" info "$work/geo.ply" --json "$work/info_file.json" >"$work/stdout" 2>"$work/stderr"
exits_0 "info FILE --json OUT"
check "info --json OUT writes the file, prints nothing" sh -c "grep -q '\"points\": 2' '$work/info_file.json' && test ! -s '$work/stdout'"

# LAS and LAZ as LiDAR users meet them (../shared/data/laz, files written by other tools): info
# shows the header, classes, returns, extra-byte fields and CRS; render colours by class or
# return and keeps or drops classes; a wrong class list is one line naming the flag.
laz_dir="$(cd "$(dirname "$0")/../.." && pwd)/../shared/data/laz"
autzen="$laz_dir/PDAL/test/data/laz/autzen_trim.laz"
extra="$laz_dir/PDAL/test/data/laz/las_with_several_extra_byte_bloc.laz"
"$px" info "$autzen" >"$work/stdout" 2>"$work/stderr"
exits_0 "info on autzen_trim.laz"
check "info autzen_trim.laz: LAZ, its compressor and chunks" grep -q 'LAS 1.2, point format 3 (34-byte records, 0 extra bytes), LAZ (LASzip compressor 2, 3 chunks)' "$work/stdout"
check "info autzen_trim.laz: the classes with their counts" grep -q '1 unclassified: 83893; 2 ground: 26107;' "$work/stdout"
check "info autzen_trim.laz: the returns" grep -q 'returns   single 90221, first 9036, intermediate 1728, last 9015' "$work/stdout"
check "info autzen_trim.laz: the CRS's name" grep -q 'crs       WKT: NAD_1983_HARN_Lambert_Conformal_Conic' "$work/stdout"
"$px" info --json "$extra" >"$work/info_laz.json" 2>"$work/stderr"
exits_0 "info --json on las_with_several_extra_byte_bloc.laz"
check "info --json: format 8, 14 chunks, the extra-byte fields by name, the CRS, GPS time" python3 -c "
import json, sys
j = json.load(open(sys.argv[1]))['las']
ok = (j['point_format'] == 8 and j['chunks'] == 14 and j['compression'] == 'laz' and j['version'] == '1.4'
      and [f['name'] for f in j['extra_fields']] == ['Deviation', 'confidence'] and j['crs'] == 'WKT: RGF93 / Lambert-93'
      and {c['class']: c['points'] for c in j['classes']}[2] == 683023 and j['gps_time']['min'] < j['gps_time']['max']
      and j['scale'] == [0.01, 0.01, 0.01])
sys.exit(not ok)" "$work/info_laz.json"
"$px" render --input "$autzen" --display "$work/small.json" --color classification --out "$work/out_classes" --quiet 2>"$work/stderr"
exits_0 "render autzen_trim.laz --color classification"
check "render --color classification: report.json says so" python3 -c "import json, sys; sys.exit(json.load(open(sys.argv[1]))['color']['mode'] != 'classification')" "$work/out_classes/report.json"
"$px" render --input "$autzen" --display "$work/small.json" --classes 2 --out "$work/out_ground" --quiet 2>"$work/stderr"
exits_0 "render --classes 2"
check "render --classes 2: the ground's 26107 points only" python3 -c "import json, sys; sys.exit(json.load(open(sys.argv[1]))['frame_reports'][0]['points'] != 26107)" "$work/out_ground/report.json"
"$px" render --input "$extra" --display "$work/small.json" --color return --drop-classes 7,18,65 --out "$work/out_return" --quiet 2>"$work/stderr"
exits_0 "render las_with_several_extra_byte_bloc.laz --color return --drop-classes 7,18,65"
check "render --drop-classes 7,18,65: the 10 points of class 65 gone" python3 -c "import json, sys; sys.exit(json.load(open(sys.argv[1]))['frame_reports'][0]['points'] != 697711)" "$work/out_return/report.json"
expect_error drop_classes_range "--drop-classes: Value 300 not in range 0 to 255" render --input "$autzen" --display "$work/small.json" --drop-classes 7,300
expect_error classes_none_left "no point is left of the classes kept (the cloud's classes: 1, 2)" render --input "$autzen" --display "$work/small.json" --classes 6
expect_error classes_without_las "geo.ply: classes are kept or dropped by the LAS classification, and the cloud has none" render --input "$work/geo.ply" --display "$work/small.json" --classes 2
expect_error color_classification_ply "geo.ply: colour mode classification needs LAS classes" render --input "$work/geo.ply" --display "$work/small.json" --color classification

# COPC read through its hierarchy: info's facts, a still render reading only the nodes the
# display shows (report.json's copc against the file's), a hierarchy entry outside the file.
ellipsoid="$laz_dir/copc.js/src/test/data/ellipsoid.copc.laz"
"$px" info "$laz_dir/PDAL/test/data/copc/1.2-with-color.copc.laz" >"$work/stdout" 2>"$work/stderr"
exits_0 "info on 1.2-with-color.copc.laz"
check "info on a COPC file: its nodes, pages and levels" grep -q 'copc      65 nodes in 1 hierarchy pages, levels 0..3, spacing 36.2166' "$work/stdout"
# info counts a COPC file's points a batch of nodes at a time (a file of any size in one
# batch's memory): batches of 7 points (most nodes alone) and of one node say what one batch says.
for copc in "$laz_dir/PDAL/test/data/copc/1.2-with-color.copc.laz" "$ellipsoid"; do
  "$px" info --json - "$copc" >"$work/info_one.json" 2>"$work/stderr"
  PARALLAX_INFO_BATCH_POINTS=7 "$px" info --json - "$copc" >"$work/info_batched.json" 2>"$work/stderr"
  exits_0 "info in batches of 7 points on $(basename "$copc")"
  check "info in batches of 7 points says what one batch says ($(basename "$copc"))" cmp -s "$work/info_one.json" "$work/info_batched.json"
done
PARALLAX_INFO_BATCH_POINTS=0 "$px" info "$ellipsoid" >/dev/null 2>"$work/stderr"
exits_1 "info with a batch of 0 points"
check "a batch of 0 points is one line naming the setting" grep -q "PARALLAX_INFO_BATCH_POINTS: '0' is not a positive number" "$work/stderr"
"$px" render --input "$ellipsoid" --display "$work/small.json" --lod-tolerance 64 --out "$work/out_copc" --quiet 2>"$work/stderr"
exits_0 "render ellipsoid.copc.laz --lod-tolerance 64"
check "render of a COPC file: the root node alone read, against the file's 5 nodes" python3 -c "import json, sys
c = json.load(open(sys.argv[1]))['copc']
sys.exit(not (c['nodes_read'] == 1 and c['nodes'] == 5 and c['points_read'] == 66272 and c['points'] == 100000))" "$work/out_copc/report.json"
python3 -c "import struct, sys
b = bytearray(open(sys.argv[1], 'rb').read())
root = struct.unpack_from('<Q', b, 375 + 54 + 40)[0]
struct.pack_into('<Q', b, root + 16, len(b) + 100)  # the root node's offset past the end
open(sys.argv[2], 'wb').write(b)" "$ellipsoid" "$work/bad.copc.laz"
expect_error copc_node_outside "bad.copc.laz: byte 630580: node 0-0-0-0 .* lies outside the file" render --input "$work/bad.copc.laz" --display "$work/small.json"
# view of a COPC file: the first pose's nodes, read by the window's loader (source/copc_loader.h)
# as render reads them: the EIA after 3 frames is render's, pixel for pixel; a budget that holds
# not even the root node is --copc-budget's one line, and no window is shown. The level of
# detail is the same in both: made from the nodes by default (--copc-levels auto: the points
# have k-NN radii here), built with --copc-levels build.
for levels in auto build; do
  xvfb-run -a -s "-screen 0 1280x1024x24" "$px" view --input "$ellipsoid" --display "$work/small.json" --lod-tolerance 0.5 --method mvr \
    --copc-levels $levels --frames 3 --screenshot "$work/view_copc_$levels.png" >/dev/null 2>"$work/stderr"
  exits_0 "view ellipsoid.copc.laz --copc-levels $levels --frames 3 --screenshot"
  "$px" render --input "$ellipsoid" --display "$work/small.json" --lod-tolerance 0.5 --method mvr --copc-levels $levels \
    --out "$work/view_copc_render_$levels" --quiet 2>"$work/stderr"
  exits_0 "render ellipsoid.copc.laz --copc-levels $levels to compare with view"
  check "view's screenshot of a COPC file is render's EIA (--copc-levels $levels)" cmp -s "$work/view_copc_$levels.png" "$work/view_copc_render_$levels/eia.png"
done
check "the levels from the nodes and the built ones differ here (so the two checks above tell them apart)" sh -c "! cmp -s '$work/view_copc_render_auto/eia.png' '$work/view_copc_render_build/eia.png'"
# eval and quilt make a COPC file's levels as render does: eval's view of a case with the level
# of detail is render's view, under auto and build; quilt's auto is its file, not its build.
for levels in auto build; do
  "$px" render --input "$ellipsoid" --display "$work/small.json" --lod-tolerance 0.5 --method mvr --copc-levels $levels \
    --save-view 2,2 --out "$work/copc_view_$levels" --quiet 2>"$work/stderr"
  exits_0 "render ellipsoid.copc.laz --copc-levels $levels --save-view 2,2"
  "$px" eval --input "$ellipsoid" --display "$work/small.json" --lod-tolerance 0.5 --methods mvr --copc-levels $levels \
    --save-view 2,2 --sweep '' --lod-sweep '' --out "$work/copc_eval_$levels" >/dev/null 2>"$work/stderr"
  exits_0 "eval ellipsoid.copc.laz --copc-levels $levels"
  check "eval's view of a COPC file is render's (--copc-levels $levels)" cmp -s "$work/copc_view_$levels/view_2_2.png" "$work/copc_eval_$levels/saved/mvr-lod/view_2_2.png"
done
for levels in auto file build; do
  "$px" quilt --input "$ellipsoid" --lod-tolerance 0.5 --copc-levels $levels --views 8 --columns 4 --view-size 60x80 \
    --out "$work/copc_quilt_$levels" >/dev/null 2>"$work/stderr"
  exits_0 "quilt ellipsoid.copc.laz --copc-levels $levels"
done
check "quilt of a COPC file: auto makes the levels from the nodes" cmp -s "$work/copc_quilt_auto/ellipsoid.copc_qs4x2a0.75.png" "$work/copc_quilt_file/ellipsoid.copc_qs4x2a0.75.png"
check "quilt of a COPC file: the levels from the nodes are not the build's here" sh -c "! cmp -s '$work/copc_quilt_auto/ellipsoid.copc_qs4x2a0.75.png' '$work/copc_quilt_build/ellipsoid.copc_qs4x2a0.75.png'"
xvfb-run -a -s "-screen 0 1280x1024x24" "$px" view --input "$ellipsoid" --display "$work/small.json" --copc-budget 1 --frames 1 \
  --screenshot "$work/view_copc_none.png" >/dev/null 2>"$work/stderr"
exits_1 "view --copc-budget 1"
check "view --copc-budget too small: one line naming it (got: $(cat "$work/stderr"))" sh -c "test \$(wc -l <'$work/stderr') -eq 1 && grep -q -- '--copc-budget: .*holds not even the root node.s 66272 points' '$work/stderr'"
check "view --copc-budget too small writes no screenshot" test ! -e "$work/view_copc_none.png"

echo "cli: $pass passed, $failures failed"
[ "$failures" -eq 0 ]
