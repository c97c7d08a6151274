#!/usr/bin/env bash
# Runs one libFuzzer target for SECONDS (default 60): tools/fuzz.sh TARGET [SECONDS]
# TARGET is a tests/fuzz/fuzz_TARGET.cpp (ply, draco, las, pcd, frame, curve_keys, pxlod,
# vdb_reply, laz, copc; "fuzz_ply" works too). Builds the target and the libraries it reads with (px_io;
# px_stream, px_source and theirs), with clang and ASan/UBSan, into build-fuzz; keeps the
# corpus in .cache/fuzz/TARGET (seeded here, grown by every run) and writes what it finds
# to .cache/fuzz/artifacts/TARGET/. Exits non-zero on a finding (crash, leak, timeout, OOM).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
target=${1:?usage: tools/fuzz.sh TARGET [SECONDS]}
target=${target#fuzz_}
seconds=${2:-60}
if [ ! -f "$root/tests/fuzz/fuzz_$target.cpp" ]; then
  echo "fuzz: no tests/fuzz/fuzz_$target.cpp; targets:" $(cd "$root/tests/fuzz" && ls fuzz_*.cpp | sed 's/^fuzz_//; s/\.cpp$//') >&2
  exit 2
fi

bash "$root/tools/install-deps.sh" --fuzz
build=$root/build-fuzz
# -O2 with assertions on (no NDEBUG): a failed assert is a finding too.
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -DPARALLAX_FUZZ=ON -DPARALLAX_BUILD_TESTS=OFF \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -g" >/dev/null
# The formats only the project writes are seeded by px_fuzz_seeds (tests/fuzz/make_seeds.cpp).
case $target in frame|curve_keys|pxlod|vdb_reply) seeded=px_fuzz_seeds ;; *) seeded= ;; esac
cmake --build "$build" --target "fuzz_$target" $seeded -j2 -- --no-print-directory | grep -vE '^\[ *[0-9]+%\] (Building|Linking|Built)' || true
fuzzer=$build/bin/fuzz_$target
test -x "$fuzzer"

corpus=$root/.cache/fuzz/$target
artifacts=$root/.cache/fuzz/artifacts/$target
mkdir -p "$corpus" "$artifacts"
if [ "$target" = ply ]; then
  # Small valid files of each encoding, the layouts real scanners write.
  python3 - "$corpus" <<'EOF'
import struct, sys
out = sys.argv[1]
pts = [(0.0, 0.0, 0.0, 255, 0, 0), (1.5, -2.25, 3.0, 0, 255, 0), (-1e3, 2e-3, 7.0, 0, 0, 255)]
def head(fmt, props, extra=""):
    return ("ply\nformat %s 1.0\ncomment seed\nelement vertex %d\n" % (fmt, len(pts)) +
            "".join("property %s %s\n" % p for p in props) + extra + "end_header\n").encode()
xyz = [("float", "x"), ("float", "y"), ("float", "z")]
rgb = [("uchar", "red"), ("uchar", "green"), ("uchar", "blue")]
face = "element face 1\nproperty list uchar int vertex_indices\n"
seeds = {
    "ascii_xyz": head("ascii", xyz) + b"".join(b"%g %g %g\n" % p[:3] for p in pts),
    "ascii_xyzrgb_face": head("ascii", xyz + rgb, face) + b"".join(b"%g %g %g %d %d %d\r\n" % p for p in pts) + b"3 0 1 2\n",
    "le_xyz": head("binary_little_endian", xyz) + b"".join(struct.pack("<3f", *p[:3]) for p in pts),
    "le_xyzrgb": head("binary_little_endian", xyz + rgb) + b"".join(struct.pack("<3f3B", *p) for p in pts),
    "be_double_face": head("binary_big_endian", [("double", n) for n in "xyz"] + [("ushort", "red"), ("ushort", "green"), ("ushort", "blue")], face)
        + b"".join(struct.pack(">3d3H", *p[:3], *(c * 257 for c in p[3:])) for p in pts) + struct.pack(">B3i", 3, 0, 1, 2),
}
for name, data in seeds.items():
    open("%s/seed_%s.ply" % (out, name), "wb").write(data)
EOF
fi
# Small valid LAS and PCD files, every point format and encoding.
case $target in las|pcd) python3 "$root/tests/fuzz/seeds.py" "$corpus" "$target" ;; esac
# Frames, key files, caches and replies made by the project's own writers.
[ -n "$seeded" ] && "$build/bin/px_fuzz_seeds" "$target" "$corpus"
# Real files of the target's format from the data cache: whole when small, else their
# first 64 KiB (headers and the first records, without slowing every mutation).
case $target in
  draco) exts="drc" ;;
  las) exts="las laz" ;;
  laz|copc) exts="laz" ;;
  *) exts=$target ;;
esac
# laz: the LAZ files written by other tools in ../shared/data/laz (every compressor, item
# version, point format and COPC file there), the small ones whole.
# copc: the COPC files there (one of 65 nodes, levels 0-3; three of 1 and 5), whole.
laz_dirs=
[ "$target" = laz ] && laz_dirs=$(find "$root/../shared/data/laz" -name '*.laz' -size -256k 2>/dev/null | sort)
[ "$target" = copc ] && laz_dirs=$(find "$root/../shared/data/laz" -name '*.copc.laz' 2>/dev/null | sort)
for f in $laz_dirs; do cp "$f" "$corpus/seed_$(echo "${f#"$root/../shared/data/laz/"}" | tr / _)"; done
if [ "$target" = copc ]; then
  # The 65-node file with its hierarchy in a page per level-1 key (the root page last), as
  # tests/io/copc_test.cpp rewrites it: the data has no hierarchy of several pages.
  python3 - "$root/../shared/data/laz/PDAL/test/data/copc/1.2-with-color.copc.laz" "$corpus/seed_paged.copc.laz" <<'PY'
import struct, sys
b = bytearray(open(sys.argv[1], 'rb').read())
info = 375 + 54
root, size = struct.unpack_from('<QQ', b, info + 40)
entries = [struct.unpack_from('<4iQii', b, root + i) for i in range(0, size, 32)]
out = b[:root]
pages = {e[:4]: [] for e in entries if e[0] == 1}
for e in entries:
    if e[0] >= 1: pages[(1, e[1] >> (e[0] - 1), e[2] >> (e[0] - 1), e[3] >> (e[0] - 1))].append(e)
top = [e for e in entries if e[0] == 0]
for key, page in pages.items():
    at = len(out)
    for e in page: out += struct.pack('<4iQii', *e)
    top.append(key + (at, len(out) - at, -1))
at = len(out)
for e in top: out += struct.pack('<4iQii', *e)
struct.pack_into('<QQ', out, info + 40, at, len(out) - at)
struct.pack_into('<Q', out, root - 60 + 20, len(out) - root)
open(sys.argv[2], 'wb').write(out)
PY
fi
for ext in $exts; do
  for f in "$root"/.cache/data/*."$ext"; do
    [ -f "$f" ] || continue
    [ "$target" = ply ] && continue  # generated above; the dragon is 33 MB of text
    if [ "$(stat -c %s "$f")" -le 1048576 ]; then cp "$f" "$corpus/seed_$(basename "$f")"
    else head -c 65536 "$f" > "$corpus/seed_head_$(basename "$f")"; fi
  done
done

dict=()
[ -f "$root/tests/fuzz/fuzz_$target.dict" ] && dict=(-dict="$root/tests/fuzz/fuzz_$target.dict")
echo "fuzz: fuzz_$target for ${seconds}s, corpus .cache/fuzz/$target ($(ls "$corpus" | wc -l) files)" >&2
rc=0
"$fuzzer" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 \
  -artifact_prefix="$artifacts/" "${dict[@]}" "$corpus" || rc=$?
if [ $rc -ne 0 ]; then
  echo "fuzz: FINDING (exit $rc); input saved in .cache/fuzz/artifacts/$target/; reproduce with: $fuzzer FILE" >&2
  exit $rc
fi
echo "fuzz: no finding in ${seconds}s" >&2
