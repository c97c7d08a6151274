#!/usr/bin/env bash
# Time to the first frame and peak memory of `parallax render` on large still scans
# (docs/large-scans.md): synthetic terrains (tools/make-terrain.py, binary PLY, xyz + rgb, 15
# bytes a point) of each size, rendered by MDIBR at the paper display; with --before, an older
# parallax on the same files in the same run; and the out-of-core path (--lod-cache), built
# then read from its cache, inside a memory limit smaller than the file (a cgroup: needs root).
#
#   tools/large-scan-bench.sh [--points N,N,...] [--before OLD_PARALLAX] [--before-max N]
#                             [--out DIR] [--memory-mb MB] [--out-of-core N] PARALLAX
#
# Writes DIR/large-scans.json (one record a run: points, variant, wall_s, peak_kib, the
# report's stages and total_ms) and prints a table. Files are kept in .cache/large/.
set -euo pipefail

points=1000000,10000000,30000000,100000000
before=""
before_max=10000000
out=out/large-scans
memory_mb=1024
ooc=""
px=""
while [ $# -gt 0 ]; do
  case $1 in
    --points) points=$2; shift 2 ;;
    --before) before=$2; shift 2 ;;
    --before-max) before_max=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --memory-mb) memory_mb=$2; shift 2 ;;
    --out-of-core) ooc=$2; shift 2 ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    -*) echo "large-scan-bench: unknown option $1" >&2; exit 1 ;;
    *) px=$1; shift ;;
  esac
done
[ -n "$px" ] || { echo "large-scan-bench: give the parallax program (e.g. build/bin/parallax)" >&2; exit 1; }
[ -x "$px" ] || { echo "large-scan-bench: $px: not an executable" >&2; exit 1; }
[ -z "$before" ] || [ -x "$before" ] || { echo "large-scan-bench: --before $before: not an executable" >&2; exit 1; }
root=$(cd "$(dirname "$0")/.." && pwd)
cache=$root/.cache/large
mkdir -p "$cache" "$out"
records=$out/records.jsonl
: >"$records"
IFS=, read -r -a sizes <<<"$points"
[ -n "$ooc" ] || ooc=${sizes[${#sizes[@]}-1]}

terrain() {  # terrain N: the file of N points, made once
  local f=$cache/terrain-$1.ply
  if [ ! -s "$f" ]; then
    echo "large-scan-bench: making $f" >&2
    /usr/bin/python3 "$root/tools/make-terrain.py" "$1" "$f"
  fi
  echo "$f"
}

# record VARIANT N DIR: the record of the render in DIR (timed into $out/time.txt) appended;
# cg_peak, when set, is the cgroup's peak.
record() {
  local wall peak
  read -r wall peak <"$out/time.txt"
  /usr/bin/python3 - "$3/report.json" "$1" "$2" "$wall" "$peak" "${cg_peak:-0}" >>"$records" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
print(json.dumps({"variant": sys.argv[2], "points": int(sys.argv[3]), "wall_s": float(sys.argv[4]),
                  "peak_kib": int(sys.argv[5]), "cgroup_peak_bytes": int(sys.argv[6]), "total_ms": r["total_ms"],
                  "stages": r["stages"], "lod": r["lod"], "lod_cache": r.get("lod_cache")}))
PY
}

# run VARIANT N PROGRAM ARGS...: one render, timed, its record appended.
run() {
  local variant=$1 n=$2 prog=$3; shift 3
  local dir=$out/$variant-$n
  rm -rf "$dir"
  echo "large-scan-bench: $variant, $n points" >&2
  /usr/bin/time -f "%e %M" -o "$out/time.txt" "$prog" render "$@" --up z --method mdibr --out "$dir" --quiet
  record "$variant" "$n" "$dir"
}

for n in "${sizes[@]}"; do
  f=$(terrain "$n")
  run after "$n" "$px" --input "$f" --radii auto
  if [ -n "$before" ] && [ "$n" -le "$before_max" ]; then run before "$n" "$before" --input "$f"; fi
done

# Out of core, in a memory cgroup smaller than the file (cgroup v1's memory controller).
f=$(terrain "$ooc")
cgroot=/sys/fs/cgroup/memory
if [ -w "$cgroot" ]; then
  cg=$cgroot/parallax-large-scan-$$
  mkdir "$cg"
  trap 'rmdir "$cg" 2>/dev/null || true' EXIT
  echo $((memory_mb * 1024 * 1024)) >"$cg/memory.limit_in_bytes"
  rm -rf "$out/lod-cache"
  for variant in ooc-build ooc-cached; do
    echo 0 >"$cg/memory.max_usage_in_bytes" 2>/dev/null || true
    echo "large-scan-bench: $variant, $ooc points, memory limit $memory_mb MiB" >&2
    dir=$out/$variant-$ooc
    rm -rf "$dir"
    sh -c "echo \$\$ >'$cg/tasks' && exec /usr/bin/time -f '%e %M' -o '$out/time.txt' '$px' render --input '$f' --up z \
      --method mdibr --lod-cache '$out/lod-cache' --out '$dir' --quiet"
    cg_peak=$(cat "$cg/memory.max_usage_in_bytes")
    record "$variant" "$ooc" "$dir"
  done
  # The in-memory path in the same limit, for contrast (expected: killed for memory).
  echo "large-scan-bench: in memory, $ooc points, memory limit $memory_mb MiB" >&2
  set +e
  sh -c "echo \$\$ >'$cg/tasks' && exec '$px' render --input '$f' --up z --method mdibr --radii auto --out '$out/inmem-limited' --quiet" 2>/dev/null
  rc=$?
  set -e
  echo "{\"variant\": \"in-memory-limited\", \"points\": $ooc, \"exit_status\": $rc, \"memory_limit_mib\": $memory_mb}" >>"$records"
else
  echo "large-scan-bench: $cgroot is not writable (not root, or no cgroup v1 memory controller): out-of-core runs skipped" >&2
fi

/usr/bin/python3 - "$records" "$out/large-scans.json" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
json.dump(rows, open(sys.argv[2], "w"), indent=1)
print("| variant | points | wall s | first EIA s | peak RSS MiB | load | radii/attributes | lod (or out-of-core passes) |")
print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
for r in rows:
    if "stages" not in r:
        print(f"| {r['variant']} | {r['points']:,} | exit {r['exit_status']} (limit {r['memory_limit_mib']} MiB) | | | | | |")
        continue
    s = r["stages"]
    first = (r["total_ms"] - s.get("write", 0)) / 1000
    prep = s.get("radii", 0) + s.get("attributes", 0)
    lod = s.get("lod", 0) + s.get("bounds", 0) + s.get("cells", 0) + s.get("sums", 0) + s.get("cache read", 0) + s.get("cache write", 0)
    print(f"| {r['variant']} | {r['points']:,} | {r['wall_s']:.2f} | {first:.2f} | {r['peak_kib'] / 1024:.0f} | "
          f"{s.get('load', 0) / 1000:.2f} | {prep / 1000:.2f} | {lod / 1000:.2f} |")
PY
