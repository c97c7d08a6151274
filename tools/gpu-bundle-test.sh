#!/usr/bin/env bash
# The GPU bundle tried in a clean Debian 12 root before any GPU minute is spent on it (issue
# 13; docs/gpu.md, "Running on a GPU machine"): nothing but the base system
# (debootstrap --variant=minbase), so a library the bundle lacks shows here.
#
#   tools/gpu-bundle-test.sh [--root DIR] [BUNDLE.tar.gz]
#
# BUNDLE (default out/parallax-gpu.tar.gz) and its sibling BUNDLE-llvmpipe.tar.gz are made by
# `tools/gpu-bundle.sh --llvmpipe`. DIR (default .cache/cleanroot) is the clean root; where it
# does not exist it is made with debootstrap (which needs the network to deb.debian.org).
# Needs root (debootstrap, mount, chroot). In the root, as a bare GPU machine would:
#   1. the bundle alone (no GL in the root at all): gpu-bench.sh --quick must fail with one
#      line saying no OpenGL 4.5 context could be made;
#   2. with the llvmpipe .debs unpacked beside it: gpu-bench.sh --quick must run every case,
#      on llvmpipe through the bundle's own glvnd (the root has none); its JSON is copied to
#      out/gpu-bundle-test/gpu-bench.json;
#   3. the program under the bundled glibc and loader (PARALLAX_BUNDLE_GLIBC=bundle, what a
#      machine with an older glibc gets) renders with --backend gl.
# The root is left as it was found (the bundle unpacked under its /tmp and removed, /proc
# mounted for the run and unmounted). Exit 0 when all three hold, else 1 naming the first that
# did not.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
die() { echo "gpu-bundle-test: $*" >&2; exit 1; }
croot=$root/.cache/cleanroot
if [ "${1:-}" = --root ]; then
  croot=${2:?--root needs a directory}
  shift 2
fi
[ $# -le 1 ] || die "usage: tools/gpu-bundle-test.sh [--root DIR] [BUNDLE.tar.gz]"
bundle=${1:-out/parallax-gpu.tar.gz}
mesa=${bundle%.tar.gz}-llvmpipe.tar.gz
[ -s "$bundle" ] || die "$bundle is missing (tools/gpu-bundle.sh --llvmpipe BUILD_DIR $bundle makes it)"
[ -s "$mesa" ] || die "$mesa is missing (tools/gpu-bundle.sh --llvmpipe makes it beside the bundle)"
[ "$(id -u)" = 0 ] || die "needs root (debootstrap, mount and chroot)"
if [ ! -x "$croot/bin/sh" ]; then
  command -v debootstrap >/dev/null || die "$croot is not a root and debootstrap is not installed (apt-get install debootstrap)"
  echo "gpu-bundle-test: debootstrap --variant=minbase bookworm $croot" >&2
  debootstrap --variant=minbase bookworm "$croot" http://deb.debian.org/debian >"$croot.debootstrap.log" 2>&1 ||
    die "debootstrap failed (its log: $croot.debootstrap.log)"
fi
# Clean: no GL of any kind in the root.
gl=$(find "$croot/usr" "$croot/etc" -name 'libEGL*' -o -name 'libGL*' -o -name 'libOpenGL*' -o -name 'glvnd' -o -name '*_dri.so' 2>/dev/null | head -n 1)
[ -z "$gl" ] || die "$croot is not a clean root: it has $gl"

t=/tmp/parallax-bundle-test
out=$root/out/gpu-bundle-test
mounted=0
cleanup() {
  rm -rf "${croot:?}$t"
  [ $mounted = 0 ] || umount "$croot/proc"
}
trap cleanup EXIT
rm -rf "${croot:?}$t"
mkdir -p "$croot$t" "$out"
cp "$bundle" "$croot$t/parallax-gpu.tar.gz"
cp "$mesa" "$croot$t/parallax-gpu-llvmpipe.tar.gz"
if ! mountpoint -q "$croot/proc"; then
  mount -t proc proc "$croot/proc"
  mounted=1
fi
inroot() {  # inroot COMMAND: a shell command in the root, with a bare environment
  chroot "$croot" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root /bin/bash -c "cd $t && $1"
}

inroot "tar -xzf parallax-gpu.tar.gz" || die "the bundle does not unpack in the root"
echo "gpu-bundle-test: 1. the bundle alone, no GL in the root" >&2
rc=0
inroot "parallax-gpu/gpu-bench.sh --quick --out nogl >/dev/null 2>nogl.err" || rc=$?
errors=$(cat "$croot$t/nogl.err")
[ $rc != 0 ] || die "1. gpu-bench.sh ran without any GL in the root"
[ "$(wc -l <"$croot$t/nogl.err")" = 1 ] && [[ $errors == "gpu-bench: no OpenGL 4.5 context: "* ]] ||
  die "1. without GL, gpu-bench.sh should fail with one line saying so; it wrote: $errors"
echo "gpu-bundle-test: 1. ok: $errors" >&2

echo "gpu-bundle-test: 2. gpu-bench.sh --quick with the bundled llvmpipe" >&2
inroot "tar -xzf parallax-gpu-llvmpipe.tar.gz" || die "the llvmpipe .debs do not unpack in the root"
rc=0
inroot "parallax-gpu/gpu-bench.sh --quick --out result" || rc=$?
[ $rc = 0 ] || die "2. gpu-bench.sh --quick failed in the root (exit $rc; its logs were in $t/result/logs)"
cp "$croot$t/result/gpu-bench.json" "$out/gpu-bench.json"
python3 - "$out/gpu-bench.json" <<'PY' || die "2. the JSON does not hold what it should ($out/gpu-bench.json)"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["quick"] and "llvmpipe" in j["gpu"]["gl_renderer"], j["gpu"]
assert j["machine"]["libraries"] == {"bundle": True, "glibc": "host", "glvnd": "bundle", "llvmpipe": True}, j["machine"]
runs = {(r["backend"], r["method"], r["quality"], r["case"]): r for r in j["runs"]}
for case in ("paper-dragon", "paper-1m", "8k100-1m", "8k100-5m"):
    for key in (("gl", "mvr", "auto"), ("gl", "mdibr", "high"), ("gl", "mdibr", "fast")):
        r = runs[key + (case,)]
        assert r["status"] == "ok" and r["fps"] > 0 and r["device_fps"] > 0 and r["bench"]["backend"]["name"] == "gl", r
assert runs[("cpu", "mvr", "auto", "paper-1m")]["status"] == "ok"
assert runs[("gl", "mvr", "auto", "paper-dragon")]["bench"]["points"] == 437645
agree = j["agreement"]
assert len(agree) == 3 and all(a["status"] == "ok" and a["compare"]["ssim_min"] >= 0.999 for a in agree), agree
PY
echo "gpu-bundle-test: 2. ok: every case ran, the GPU's pictures the CPU's, $out/gpu-bench.json" >&2

echo "gpu-bundle-test: 3. the program under the bundled glibc" >&2
inroot "PARALLAX_BUNDLE_GLIBC=bundle PARALLAX_BUNDLE_LLVMPIPE=1 LD_DEBUG=libs parallax-gpu/parallax render --backend gl \
  --scene-points 5000 --display result/quick-small.json --out glibc --quiet 2>glibc.err" ||
  die "3. render --backend gl under the bundled glibc failed: $(grep -v '^ *[0-9]*:' "$croot$t/glibc.err" | tail -n 1)"
[ -s "$croot$t/glibc/eia.png" ] || die "3. render under the bundled glibc wrote no eia.png"
grep -q "calling init: $t/parallax-gpu/lib/glibc/libc.so.6" "$croot$t/glibc.err" ||
  die "3. PARALLAX_BUNDLE_GLIBC=bundle did not load the bundled libc.so.6"
echo "gpu-bundle-test: 3. ok" >&2
echo "gpu-bundle-test: ok ($bundle in $croot)"
