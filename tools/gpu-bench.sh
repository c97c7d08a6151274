#!/usr/bin/env bash
# The GPU measurements of issue 13, made to run from the bundle tools/gpu-bundle.sh makes, on a
# bare, offline GPU machine (docs/gpu.md, "Running on a GPU machine"):
#
#   ./gpu-bench.sh [--quick] [--out DIR] [--budget SECONDS] [--frames N] [--timeout SECONDS]
#                  [--only CASE,...] [--no-llvmpipe] [--parallax PROGRAM]
#
# First a probe (a tiny `bench --backend gl`) makes an OpenGL 4.5 context and prints the GPU
# and driver (GL_RENDERER, GL_VERSION, the EGL platform, nvidia-smi where there is one); no
# context is one line on stderr and exit 1. Where the machine gives no GL and the bundle holds
# llvmpipe (llvmpipe/*.deb, gpu-bundle.sh --llvmpipe), those are unpacked and used instead
# (--no-llvmpipe: not). Then `bench` for each case, in this order, each under a timeout and
# all within the budget (default 450 s: about 8 minutes with the probe on a GPU):
#
#   case          display                                  points
#   paper-dragon  paper (3840 x 2160, 80 x 80 views)       the dragon (437,645), the camera turning
#   paper-1m      paper                                    the default scene (1,008,000)
#   8k100-1m      7680 x 4320, 100 x 100 views of 76 x 43  the default scene
#   8k100-5m      the same                                 the default scene at 5,000,000
#   paper-1m-gpu  paper                                    the default scene, moved, levelled and
#                                                          chosen on the GPU (PARALLAX_GL_GPU_LOD=1
#                                                          PARALLAX_GL_GPU_SELECT=1: the host's part)
#
# MVR on the GL backend for all five, the CPU backend once (paper-1m), then MDIBR on the GL
# backend for all five (the agreement first: each method's pictures against the CPU's, and
# MDIBR's on the GPU's level-of-detail path too): where the backend rejects a method the case is recorded as
# "unsupported" with its message. --quick: the same cases on two small displays (384 x 216
# with 8 x 8 views, 640 x 360 with 10 x 10) with 20,000 to 100,000 points and 2 frames, for
# llvmpipe (tools/gpu-bundle-test.sh). --frames N: N timed frames in every case. --timeout S:
# S seconds for every case (default 90 to 150 by case). A run that times out is run once more
# with 2 frames and no warm-up where the budget leaves time (its "note" says so). --only: just
# these cases (e.g. --only paper-1m,8k100-1m).
#
# Writes DIR/gpu-bench.json (DIR: --out, default ./gpu-bench-results): the bundle, the
# machine, the GPU, and every run with its status (ok, unsupported, failed, timeout, skipped),
# its wall time, frame time and fps and bench's whole JSON; bench's output per case in
# DIR/logs/. Exit 0 when no case failed or timed out, else 1 (the JSON is written either way).
set -euo pipefail
export LC_ALL=C
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
die() { echo "gpu-bench: $*" >&2; exit 1; }
usage="usage: gpu-bench.sh [--quick] [--out DIR] [--budget SECONDS] [--frames N] [--timeout SECONDS] [--only CASE,...] [--no-llvmpipe] [--parallax PROGRAM]"
quick=0 out=$PWD/gpu-bench-results budget= frames= case_timeout= only= use_llvmpipe=1 px=
while [ $# -gt 0 ]; do
  case $1 in
    --quick) quick=1 ;;
    --no-llvmpipe) use_llvmpipe=0 ;;
    --out | --budget | --frames | --timeout | --only | --parallax)
      [ $# -ge 2 ] || die "$1 needs a value ($usage)"
      case $1 in --out) out=$2 ;; --budget) budget=$2 ;; --frames) frames=$2 ;; --timeout) case_timeout=$2 ;; --only) only=$2 ;; --parallax) px=$2 ;; esac
      shift ;;
    -h | --help) echo "$usage"; exit 0 ;;
    *) die "unknown argument $1 ($usage)" ;;
  esac
  shift
done
budget=${budget:-450}
case $budget in '' | *[!0-9]* | 0) die "--budget $budget: expected a positive number of seconds" ;; esac
case $frames in '') ;; *[!0-9]* | 0) die "--frames $frames: expected a positive integer" ;; esac
case $case_timeout in '') ;; *[!0-9]* | 0) die "--timeout $case_timeout: expected a positive number of seconds" ;; esac
all_cases="agreement paper-dragon paper-1m 8k100-1m 8k100-5m paper-1m-gpu"
for c in ${only//,/ }; do
  [[ " $all_cases " == *" $c "* ]] || die "--only $c: unknown case (cases: ${all_cases// /, })"
done
for tool in timeout sed grep; do command -v $tool >/dev/null || die "$tool not found"; done

# In the bundle: its launcher, data and displays; in a checkout: build/bin/parallax (or
# --parallax), .cache/data and docs/displays.
if [ -x "$here/parallax" ] && [ -d "$here/share" ]; then
  bundle=$here
  px=${px:-$here/parallax}
  data=$here/share/data displays=$here/share/displays
else
  bundle=
  px=${px:-$here/../build/bin/parallax}
  data=$here/../.cache/data displays=$here/../docs/displays
fi
[ -x "$px" ] || die "$px: no such program (--parallax PROGRAM)"
mkdir -p "$out/logs" || die "cannot create $out/logs"
out=$(cd "$out" && pwd)
logs=$out/logs
rm -f "$logs"/*.json "$logs"/*.txt "$logs"/*.err "$out/gpu-bench.json"
deadline=$((SECONDS + budget))
started=$(date -u +%Y-%m-%dT%H:%M:%SZ)

json_str() {  # json_str TEXT: TEXT as a JSON string
  local s
  s=$(printf '%s' "$1" | tr -d '\000-\010\013\014\016-\037')
  s=${s//\\/\\\\} s=${s//\"/\\\"} s=${s//$'\t'/\\t} s=${s//$'\n'/\\n} s=${s//$'\r'/}
  printf '"%s"' "$s"
}
json_field() {  # json_field FILE KEY: a top-level number, string or boolean of bench's JSON (dumped with indent 2)
  sed -n "s/^  \"$2\": \(.*\),\{0,1\}\$/\1/p" "$1" | sed 's/,$//' | head -n 1
}

display_json() {  # display_json FILE W H LX LY
  printf '{"panel_px": [%d, %d], "lens_px": [%d, %d], "fov_deg": 40, "viewing_distance_m": 2.0, "panel_width_m": 0.3456}\n' \
    "$2" "$3" "$4" "$5" >"$out/$1"
}
display_json probe.json 160 90 8 8
if [ $quick = 1 ]; then
  display_json quick-small.json 384 216 8 8
  display_json quick-big.json 640 360 10 10
fi

probe() {  # probe: a first GL context, 1 frame on a tiny display; its JSON names the renderer
  local rc=0
  timeout -k 5 90 "$px" bench --backend gl --method mvr --display "$out/probe.json" --scene-points 2000 --frames 1 --warmup 0 \
    --quiet --json "$logs/probe.json" >/dev/null 2>"$logs/probe.err" || rc=$?
  if [ $rc = 124 ] || [ $rc = 137 ]; then echo "the GL probe (bench --backend gl on a tiny display) did not finish in 90 s" >"$logs/probe.err"; fi
  [ $rc = 0 ] && [ -s "$logs/probe.json" ]
}
# nvidia-smi first, quietly: its files help where no context can be made.
smi=null q=
if command -v nvidia-smi >/dev/null; then
  timeout 30 nvidia-smi >"$out/nvidia-smi.txt" 2>&1 || true
  q=$(timeout 30 nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.max.sm,power.limit --format=csv,noheader 2>&1 || true)
  smi=$(json_str "$q")
fi
# Where the probe fails: first a vendor library glvnd was not told about (a machine or
# container given NVIDIA's libEGL_nvidia.so.0 without its /usr/share/glvnd/egl_vendor.d file),
# through a vendor file written here; then the bundle's llvmpipe, where it has one.
if [ -n "$bundle" ]; then . "$bundle/lib/bundle-env.sh"; else . "$here/gpu-bundle/env.sh"; fi
llvmpipe=false egl_vendor=system have_gl=1 int64_fallback=
probe || have_gl=0
# The 64-bit splat (GL_NV_shader_atomic_int64) has run on no GPU of ours yet: where its shaders
# do not compile, every run takes the 32-bit path rather than none (the JSON says why).
if [ $have_gl = 0 ] && grep -q "shader does not compile" "$logs/probe.err" && [ -z "${PARALLAX_GL_NO_INT64:-}" ]; then
  first=$(tail -n 1 "$logs/probe.err")
  if PARALLAX_GL_NO_INT64=1 probe; then
    export PARALLAX_GL_NO_INT64=1
    have_gl=1 int64_fallback="the 64-bit splat did not compile ($first): every run takes the 32-bit path"
    echo "gpu-bench: $int64_fallback" >&2
  fi
fi
first=
if [ $have_gl = 0 ]; then
  first=$(tail -n 1 "$logs/probe.err")
  # (Not where __EGL_VENDOR_LIBRARY_FILENAMES already names the vendor files to use.)
  for vendor in libEGL_nvidia.so.0 libEGL_mesa.so.0; do
    [ -z "${__EGL_VENDOR_LIBRARY_FILENAMES:-}" ] && px_bundle_has_lib $vendor || continue
    vfile=$out/egl_vendor_${vendor%%.*}.json
    printf '{"file_format_version": "1.0.0", "ICD": {"library_path": "%s"}}\n' $vendor >"$vfile"
    if __EGL_VENDOR_LIBRARY_FILENAMES=$vfile probe; then
      export __EGL_VENDOR_LIBRARY_FILENAMES=$vfile
      egl_vendor="$vendor, through a vendor file written by gpu-bench.sh" have_gl=1
      echo "gpu-bench: no GL context at first ($first); $vendor gives one through the vendor file $vfile" >&2
      break
    fi
  done
fi
if [ $have_gl = 0 ]; then
  debs=()
  [ -n "$bundle" ] && [ $use_llvmpipe = 1 ] && debs=("$bundle"/llvmpipe/*.deb) && [ -e "${debs[0]}" ] || debs=()
  # glvnd says nothing of a vendor library it could not load: ldd says why, with the bundle's
  # libraries first as the program has them (a library missing, or too old a version).
  why=
  for vendor in libEGL_nvidia.so.0 libEGL_mesa.so.0; do
    vpath=$(px_bundle_find_lib $vendor) || continue
    (if [ -n "$bundle" ] && px_bundle_env "$bundle"; then export LD_LIBRARY_PATH=$PX_BUNDLE_LIBPATH; fi
     ldd "$vpath") >"$logs/ldd-${vendor%%.*}.txt" 2>&1 || true
    miss=$(grep -m 1 'not found' "$logs/ldd-${vendor%%.*}.txt" | sed 's/^[[:space:]]*//') || true
    [ -z "$miss" ] || why="$why; $vpath: $miss"
  done
  first="$first$why"
  [ ${#debs[@]} -gt 0 ] || die "no OpenGL 4.5 context: ${first:-the probe failed without a message}"
  command -v dpkg-deb >/dev/null || die "no OpenGL 4.5 context (${first}), and dpkg-deb, which unpacks the bundled llvmpipe, is not here"
  echo "gpu-bench: the machine gives no GL (${first}); using the bundle's llvmpipe" >&2
  if [ ! -e "$bundle/llvmpipe/root/usr/share/glvnd/egl_vendor.d/50_mesa.json" ]; then
    rm -rf "$bundle/llvmpipe/root.part"
    for d in "${debs[@]}"; do dpkg-deb -x "$d" "$bundle/llvmpipe/root.part" || die "dpkg-deb -x $d failed"; done
    mv "$bundle/llvmpipe/root.part" "$bundle/llvmpipe/root"
  fi
  export PARALLAX_BUNDLE_LLVMPIPE=1
  llvmpipe=true egl_vendor="the bundle's llvmpipe"
  probe || die "no OpenGL 4.5 context, not even from the bundled llvmpipe: $(tail -n 1 "$logs/probe.err")"
fi
backend=$(sed -n '/"backend": {/,/}/p' "$logs/probe.json")
field() { echo "$backend" | sed -n "s/^ *\"$1\": \(.*\)\$/\1/p" | sed 's/,$//' | head -n 1; }
renderer=$(field renderer) version=$(field version) platform=$(field egl_platform) int64=$(field atomic_int64)
[ -z "$q" ] || echo "gpu-bench: nvidia-smi: $q" >&2
unquote() { local s=${1#\"}; echo "${s%\"}"; }
echo "gpu-bench: GL_RENDERER $(unquote "$renderer"), GL_VERSION $(unquote "$version"), EGL platform $(unquote "$platform"), 64-bit atomics $int64" >&2

runs=$out/runs.part
: >"$runs"
failures=()
selected() { [ -z "$only" ] || [[ ",$only," == *",$1,"* ]]; }
run_case() {  # run_case CASE BACKEND METHOD[:QUALITY] TIMEOUT FRAMES WARMUP BENCH-ARGS...
  local name=$1 be=$2 method=${3%%:*} quality=auto limit=${case_timeout:-$4} n=$5 w=$6 rc status err= note= again= t0=$SECONDS tag left
  [[ $3 != *:* ]] || quality=${3#*:}
  local args=(--quality "$quality" "${@:7}") envs=()
  selected "$name" || return 0
  [[ $name != *-gpu ]] || envs=("${gpu_path[@]}")
  tag=$be-$method-$quality-$name
  # A run that times out is tried once more with 2 frames and no warm-up where the budget
  # leaves time: a slow frame's time is still worth more than none.
  while :; do
    left=$((deadline - SECONDS)) rc=0 err=
    if [ $left -lt 20 ]; then
      if [ -n "$note" ]; then
        status=timeout err="$again, and the time budget (--budget $budget s) left no time to run 2 frames" note= n=$5 w=$6
      else status=skipped err="the time budget (--budget $budget s) was spent"; fi
      break
    fi
    [ "$limit" -le $left ] || limit=$left
    echo "gpu-bench: [$tag] at most $limit s: ${envs[*]:+${envs[*]} }bench --backend $be --method $method ${args[*]} --frames $n --warmup $w" >&2
    env ${envs[@]+"${envs[@]}"} timeout -k 5 "$limit" "$px" bench --backend "$be" --method "$method" "${args[@]}" --frames "$n" --warmup "$w" --json "$logs/$tag.json" \
      >"$logs/$tag.txt" 2>"$logs/$tag.err" || rc=$?
    if [ $rc = 0 ] && [ -s "$logs/$tag.json" ]; then
      status=ok
    elif [ $rc = 124 ] || [ $rc = 137 ]; then
      status=timeout err="$n frames after $w did not finish in $limit s${again:+ (before that: $again)}"
      if [ -z "$note" ] && [ "$n" -gt 2 ]; then
        again="$n frames after $w did not finish in $limit s"
        note="$again; these are 2 frames after none, run again"
        echo "gpu-bench: [$tag] $n frames after $w did not finish in $limit s: once more with 2 frames" >&2
        n=2 w=0
        continue
      fi
    else
      err=$(tail -n 1 "$logs/$tag.err")
      if [[ $err == *"not ported to the GL backend"* ]]; then status=unsupported; else status=failed; fi
      [ -n "$err" ] || err="exit status $rc"
    fi
    break
  done
  local fps=null ms=null dfps=null
  if [ $status = ok ]; then
    fps=$(json_field "$logs/$tag.json" fps) ms=$(json_field "$logs/$tag.json" frame_ms_median) dfps=$(json_field "$logs/$tag.json" device_fps)
    echo "gpu-bench: [$tag] ok: $(printf '%.2f ms a frame, %.1f fps' "$ms" "$fps") ($((SECONDS - t0)) s)" >&2
  else
    echo "gpu-bench: [$tag] $status${err:+: $err}" >&2
    case $status in failed | timeout) failures+=("$tag") ;; esac
  fi
  [ -s "$runs" ] && printf ',\n' >>"$runs"
  {
    printf '  {"case": "%s", "backend": "%s", "method": "%s", "quality": "%s", "status": "%s", "wall_s": %d, "frame_ms_median": %s, "fps": %s, "device_fps": %s,\n' \
      "$name" "$be" "$method" "$quality" "$status" $((SECONDS - t0)) "${ms:-null}" "${fps:-null}" "${dfps:-null}"
    printf '   "args": %s, "error": %s, "note": %s,\n   "bench": ' "$(json_str "${envs[*]:+${envs[*]} }${args[*]} --frames $n --warmup $w")" \
      "$([ -n "$err" ] && json_str "$err" || echo null)" "$([ -n "$note" ] && json_str "$note" || echo null)"
    if [ $status = ok ]; then sed 's/^/   /' "$logs/$tag.json" | sed '1s/^   //'; else printf 'null\n'; fi
    printf '  }'
  } >>"$runs"
  if [ $status = ok ]; then
    SUMMARY+=("$(printf '%-14s %-4s %-6s %-5s %-11s %10.2f %10.1f %10s' "$name" "$be" "$method" "$quality" "$status" "$ms" "$fps" \
      "$([ "${dfps:-null}" = null ] && echo - || printf '%.1f' "$dfps")")")
  else
    SUMMARY+=("$(printf '%-14s %-4s %-6s %-5s %-11s %10s %10s %10s' "$name" "$be" "$method" "$quality" "$status" - - -)")
  fi
}
SUMMARY=()

dragon=$data/dragon_vrip.ply
[ -s "$dragon" ] || ! selected paper-dragon || die "$dragon is missing (tools/fetch-data.sh fetches it into a checkout; the bundle carries it)"
if [ $quick = 1 ]; then
  small=(--display "$out/quick-small.json") big=(--display "$out/quick-big.json")
  p1=(--scene-points 20000) p5=(--scene-points 100000) pbig=(--scene-points 20000) pagree=(--scene-points 20000)
  fd=("${frames:-2}" 1) f1=("${frames:-2}" 1) f8=("${frames:-2}" 1) fcpu=("${frames:-2}" 1)
else
  small=(--display paper) big=(--display "$displays/gpu-7680x4320-100x100-partial.json")
  p1=() p5=(--scene-points 5000000) pbig=() pagree=(--scene-points 200000)
  fd=("${frames:-60}" 5) f1=("${frames:-30}" 3) f8=("${frames:-10}" 2) fcpu=("${frames:-3}" 1)
fi
[ -e "${big[1]}" ] || die "${big[1]} is missing"
cases() {  # cases BACKEND METHOD
  run_case paper-dragon "$1" "$2" 90 "${fd[@]}" "${small[@]}" --input "$dragon" --turn-camera
  run_case paper-1m "$1" "$2" 90 "${f1[@]}" "${small[@]}" ${p1[@]+"${p1[@]}"}
  run_case 8k100-1m "$1" "$2" 120 "${f8[@]}" "${big[@]}" ${pbig[@]+"${pbig[@]}"}
  run_case 8k100-5m "$1" "$2" 150 "${f8[@]}" "${big[@]}" "${p5[@]}"
  run_case paper-1m-gpu "$1" "$2" 90 "${f1[@]}" "${small[@]}" ${p1[@]+"${p1[@]}"}
}
# paper-1m-gpu's (and the last agreement's) path: the default scene moved, its levels built and
# each camera's level and chunks chosen on the GPU (docs/gpu.md), so that bench's host_ms_median
# is the host's part with the points on the GPU.
gpu_path=(PARALLAX_GL_GPU_LOD=1 PARALLAX_GL_GPU_SELECT=1)
# Agreement first: the GPU's pictures against the CPU's, every view (parallax compare), the
# 64-bit and the 32-bit splat where both run: 2 frames of the default scene, so the second
# fills holes from the first kept on the GPU.
agree=$out/agreement.part
: >"$agree"
agree_case() {  # agree_case METHOD QUALITY [gpu]: render on the CPU once, on the GL backend by each splat path, compare
  local method=$1 quality=$2 on=${3:-} dir=$out/agreement/$1-$2${3:+-$3} path env rc err status t0
  local extra=() key=$1-$2${3:+-$3}
  [ "$on" != gpu ] || extra=("${gpu_path[@]}")
  local args=("${small[@]}" "${pagree[@]}" --frames 2 --method "$method" --quality "$quality" --quiet)
  rm -rf "$dir" && mkdir -p "$dir"
  rc=0
  timeout -k 5 60 "$px" render --backend cpu "${args[@]}" --out "$dir/cpu" >/dev/null 2>"$logs/agree-$key-cpu.err" || rc=$?
  for path in int64 32bit; do
    if [ $path = int64 ]; then
      { [ "$int64" = true ] && [ -z "${PARALLAX_GL_NO_INT64:-}" ]; } || continue  # (where the 64-bit splat runs)
      env=(${extra[@]+"${extra[@]}"})
    else
      env=(PARALLAX_GL_NO_INT64=1 ${extra[@]+"${extra[@]}"})
    fi
    t0=$SECONDS status=ok err=
    local grc=0
    if [ $rc != 0 ]; then
      status=failed err="the CPU's render: $([ $rc = 124 ] || [ $rc = 137 ] && echo "did not finish in 60 s" || tail -n 1 "$logs/agree-$key-cpu.err")"
    elif env ${env[@]+"${env[@]}"} timeout -k 5 60 "$px" render --backend gl "${args[@]}" --out "$dir/gl-$path" >/dev/null \
        2>"$logs/agree-$key-$path.err" || grc=$?; [ $grc != 0 ]; then
      status=failed err="the GL render: $([ $grc = 124 ] || [ $grc = 137 ] && echo "did not finish in 60 s" || tail -n 1 "$logs/agree-$key-$path.err")"
    elif ! "$px" compare "$dir/cpu/eia.png" "$dir/gl-$path/eia.png" "${small[@]}" --min-ssim 0.999 --json "$dir/compare-$path.json" \
        >"$logs/agree-$key-$path.txt" 2>"$logs/agree-$key-$path.err"; then
      status=failed err=$(tail -n 1 "$logs/agree-$key-$path.err")
      [ -s "$dir/compare-$path.json" ] || err="compare: ${err:-no result}"
    fi
    echo "gpu-bench: [agreement $method $quality${on:+ on the GPU path}, $path splat] $status: $(cat "$logs/agree-$key-$path.txt" 2>/dev/null)${err:+ $err}" >&2
    [ $status = ok ] || failures+=("agreement-$key-$path")
    [ -s "$agree" ] && printf ',\n' >>"$agree"
    {
      printf '  {"method": "%s", "quality": "%s", "splat": "%s", "env": %s, "status": "%s", "wall_s": %d, "error": %s, "compare": ' \
        "$method" "$quality" "$path" "$(json_str "${env[*]:-}")" "$status" $((SECONDS - t0)) "$([ -n "$err" ] && json_str "$err" || echo null)"
      if [ -s "$dir/compare-$path.json" ]; then sed 's/^/   /' "$dir/compare-$path.json" | sed '1s/^   //'; else printf 'null\n'; fi
      printf '  }'
    } >>"$agree"
  done
}
if selected agreement; then
  agree_case mvr high
  agree_case mdibr high
  agree_case mdibr fast
  agree_case mdibr high gpu
fi
cases gl mvr
run_case paper-1m cpu mvr 90 "${fcpu[@]}" "${small[@]}" ${p1[@]+"${p1[@]}"}
cases gl mdibr:high
cases gl mdibr:fast

# The machine and how the bundle ran on it.
cpu=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo 2>/dev/null | head -n 1)
mem=$(sed -n 's/^MemTotal: *\([0-9]*\) kB/\1/p' /proc/meminfo 2>/dev/null)
env_json='{"bundle": false}'
if [ -n "$bundle" ]; then
  px_bundle_env "$bundle"
  env_json=$(printf '{"bundle": true, "glibc": "%s", "glvnd": "%s", "llvmpipe": %s}' "$PX_BUNDLE_GLIBC" "$PX_BUNDLE_GLVND" "$llvmpipe")
fi
{
  printf '{\n "tool": "gpu-bench.sh", "quick": %s, "started": "%s", "finished": "%s", "seconds": %d, "budget_s": %d,\n' \
    "$([ $quick = 1 ] && echo true || echo false)" "$started" "$(date -u +%Y-%m-%dT%H:%M:%SZ)" "$SECONDS" "$budget"
  printf ' "bundle": '
  if [ -n "$bundle" ] && [ -s "$bundle/bundle.json" ]; then cat "$bundle/bundle.json"; else printf 'null\n'; fi
  printf ' ,"machine": {"uname": %s, "os": %s, "cpu": %s, "cores": %s, "mem_kb": %s, "glibc": %s, "libraries": %s},\n' \
    "$(json_str "$(uname -srm)")" "$(json_str "$( (. /etc/os-release 2>/dev/null && echo "${PRETTY_NAME:-}") || true)")" \
    "$(json_str "$cpu")" "$(nproc 2>/dev/null || echo null)" "${mem:-null}" "$(json_str "$(getconf GNU_LIBC_VERSION 2>/dev/null || true)")" "$env_json"
  printf ' "gpu": {"gl_renderer": %s, "gl_version": %s, "egl_platform": %s, "atomic_int64": %s, "int64_fallback": %s, "egl_vendor": %s, "nvidia_smi": %s},\n' \
    "${renderer:-null}" "${version:-null}" "${platform:-null}" "${int64:-null}" "$([ -n "$int64_fallback" ] && json_str "$int64_fallback" || echo null)" \
    "$(json_str "$egl_vendor")" "$smi"
  printf ' "agreement": [\n'
  cat "$agree"
  printf '\n ],\n'
  printf ' "runs": [\n'
  cat "$runs"
  printf '\n ]\n}\n'
} >"$out/gpu-bench.json.part"
mv "$out/gpu-bench.json.part" "$out/gpu-bench.json"
rm -f "$runs" "$agree"

echo "gpu-bench: $(unquote "$renderer") ($(unquote "$version"))$([ $llvmpipe = true ] && echo ", the bundle's llvmpipe")"
printf '%-14s %-4s %-6s %-5s %-11s %10s %10s %10s\n' case back method qual status "ms/frame" fps "GPU fps"
printf '%s\n' "${SUMMARY[@]}"
echo "gpu-bench: $out/gpu-bench.json ($SECONDS s)"
if [ ${#failures[@]} -gt 0 ]; then
  echo "gpu-bench: ${#failures[@]} case(s) failed or timed out: ${failures[*]} (each in the JSON, bench's output in $logs)" >&2
  exit 1
fi
