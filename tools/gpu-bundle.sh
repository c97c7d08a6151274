#!/usr/bin/env bash
# A self-contained bundle of the parallax program for a bare, offline GPU machine (issue 13;
# docs/gpu.md, "Running on a GPU machine"): nothing to install there, the NVIDIA driver present.
#
#   tools/gpu-bundle.sh [--llvmpipe] [BUILD_DIR] [OUT.tar.gz]
#
# BUILD_DIR (default build) holds bin/parallax; OUT (default out/parallax-gpu.tar.gz) unpacks
# into one directory, parallax-gpu/:
#   parallax           the launcher (sets the library path, lib/bundle-env.sh decides it)
#   gpu-bench.sh       the measurements (tools/gpu-bench.sh)
#   bin/parallax       the program, stripped
#   lib/               every shared library ldd lists for it, but glibc's and glvnd's, stripped
#   lib/glibc/         glibc's (with its loader), used only where the machine's glibc is older
#                      than the newest symbol version the bundle needs (lib/glibc/needed)
#   lib/glvnd/         glvnd's loaders libEGL.so.1, libOpenGL.so.0, libGLdispatch.so.0 (the
#                      vendor-neutral dispatch the NVIDIA driver relies on but does not always
#                      ship), used only where the machine lacks one of them
#   share/data/dragon_vrip.ply, share/displays/*.json   the test data (tools/fetch-data.sh)
#   bundle.json        what was bundled from which commit
# It fails, naming what is missing, where the program, a library or the dragon is not there,
# and where the bundle would reach 64 MiB (the most a GPU machine takes); nothing is left
# half written.
#
# --llvmpipe also writes OUT's sibling parallax-gpu-llvmpipe.tar.gz: Mesa's EGL and llvmpipe
# as the .deb files `apt-get download` fetches (libegl-mesa0, libgl1-mesa-dri and what they
# depend on, glibc and the GCC runtime left out: the bundle has those). Unpacked into the same
# directory it adds parallax-gpu/llvmpipe/*.deb, which gpu-bench.sh unpacks (dpkg-deb -x) and
# uses only when the machine gives no GL. It is a separate file because with it the bundle
# would not fit 64 MiB; tools/gpu-bundle-test.sh uses it in a clean Debian root.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
die() { echo "gpu-bundle: $*" >&2; exit 1; }
llvmpipe=0
if [ "${1:-}" = --llvmpipe ]; then llvmpipe=1; shift; fi
case ${1:-} in -*) die "unknown option $1 (usage: tools/gpu-bundle.sh [--llvmpipe] [BUILD_DIR] [OUT.tar.gz])" ;; esac
[ $# -le 2 ] || die "too many arguments (usage: tools/gpu-bundle.sh [--llvmpipe] [BUILD_DIR] [OUT.tar.gz])"
build_dir=${1:-build}
out=${2:-out/parallax-gpu.tar.gz}
case $out in *.tar.gz) ;; *) die "$out: the bundle's name must end in .tar.gz" ;; esac
case $build_dir in /*) ;; *) build_dir=$PWD/$build_dir ;; esac
case $out in /*) ;; *) out=$PWD/$out ;; esac
px=$build_dir/bin/parallax
[ -x "$px" ] || die "$px: no such program (build it: cmake --build $build_dir --target parallax)"
dragon=$root/.cache/data/dragon_vrip.ply
[ -s "$dragon" ] || die "$dragon is missing (tools/fetch-data.sh fetches it)"
for tool in ldd strip objdump tar gzip; do command -v $tool >/dev/null || die "$tool not found (binutils, libc-bin, tar, gzip)"; done
[ $llvmpipe = 0 ] || command -v apt-get >/dev/null || die "--llvmpipe: apt-get not found (it fetches Mesa's .deb files)"
mkdir -p "$(dirname "$out")" || die "cannot create the directory of $out"

staging=$(mktemp -d)
trap 'rm -rf "$staging"' EXIT
b=$staging/parallax-gpu
mkdir -p "$b/bin" "$b/lib/glibc" "$b/lib/glvnd" "$b/share/data" "$b/share/displays"

# The sonames of glibc (libc6) and of glvnd's loaders, which the machine's own copies take
# precedence over; everything else ldd lists goes into lib/ and is always used.
glibc_re='^(ld-linux-x86-64\.so\.2|libc\.so\.6|libm\.so\.6|libmvec\.so\.1|libpthread\.so\.0|libdl\.so\.2|librt\.so\.1|libresolv\.so\.2|libutil\.so\.1|libanl\.so\.1|libBrokenLocale\.so\.1|libnss_[a-z]+\.so\.2|libc_malloc_debug\.so\.0)$'
glvnd_re='^(libEGL\.so\.1|libOpenGL\.so\.0|libGLdispatch\.so\.0|libGL\.so\.1|libGLX\.so\.0)$'

copy_lib() {  # copy_lib SONAME PATH: into the directory its kind belongs in (a file, under its soname)
  local name=$1 path=$2 dest=$b/lib
  if [[ $name =~ $glibc_re ]]; then dest=$b/lib/glibc
  elif [[ $name =~ $glvnd_re ]]; then dest=$b/lib/glvnd; fi
  [ -e "$dest/$name" ] && return 0
  cp -L "$path" "$dest/$name"
  chmod u+w "$dest/$name"
  [[ $dest == "$b/lib/glibc" ]] || strip --strip-unneeded "$dest/$name" 2>/dev/null || true
}

bundle_deps() {  # bundle_deps ELF: every library ldd resolves for it; a missing one is an error
  local elf=$1 line name path
  local listing
  listing=$(ldd "$elf" 2>&1) || die "ldd $elf failed: $(echo "$listing" | head -n 1)"
  while IFS= read -r line; do
    case $line in
      *"not found"*) die "$(basename "$elf") needs $(echo "$line" | awk '{print $1}'), which is not found on this machine" ;;
      *" => "*)
        name=$(echo "$line" | awk '{print $1}') path=$(echo "$line" | awk '{print $3}')
        [ -e "$path" ] && copy_lib "$name" "$path" ;;
      */ld-linux*)
        path=$(echo "$line" | awk '{print $1}')
        copy_lib "$(basename "$path")" "$path" ;;
    esac
  done <<<"$listing"
}

find_lib() {  # find_lib SONAME: its path on this machine
  local p
  p=$(/sbin/ldconfig -p 2>/dev/null | awk -v n="$1" '$1 == n && /x86-64/ {print $NF; exit}')
  [ -n "$p" ] && [ -e "$p" ] || die "$1 not found on this machine (glvnd: apt-get install libegl1 libopengl0)"
  echo "$p"
}

echo "gpu-bundle: $px and its libraries" >&2
cp "$px" "$b/bin/parallax"
chmod u+w "$b/bin/parallax"
strip --strip-unneeded "$b/bin/parallax"
bundle_deps "$px"
# glvnd's loaders: libepoxy opens libEGL.so.1 and libOpenGL.so.0 with dlopen, so ldd does
# not list them.
for so in libEGL.so.1 libOpenGL.so.0 libGLdispatch.so.0; do
  p=$(find_lib $so)
  copy_lib $so "$p"
  bundle_deps "$p"
done

# The newest glibc symbol version anything but glibc itself asks for: the machine's glibc
# must be at least that for the bundle to run on it directly.
needed=$(find "$b/bin" "$b/lib" -path "$b/lib/glibc" -prune -o -type f -print0 |
  xargs -0 objdump -T 2>/dev/null | grep -o 'GLIBC_[0-9][0-9.]*' | sed 's/GLIBC_//' | sort -uV | tail -n 1)
[ -n "$needed" ] || die "objdump found no glibc symbol versions in the bundle"
echo "$needed" >"$b/lib/glibc/needed"
bundled_glibc=$(getconf GNU_LIBC_VERSION | sed 's/^glibc //')

cp "$root/tools/gpu-bundle/env.sh" "$b/lib/bundle-env.sh"
cp "$root/tools/gpu-bundle/launcher.sh" "$b/parallax"
cp "$root/tools/gpu-bench.sh" "$b/gpu-bench.sh"
chmod +x "$b/parallax" "$b/gpu-bench.sh"
cp "$dragon" "$b/share/data/dragon_vrip.ply"
cp "$root/docs/displays/gpu-7680x4320-100x100-partial.json" "$b/share/displays/"

commit=$(git -C "$root" rev-parse HEAD 2>/dev/null || echo unknown)
dirty=false
[ -z "$(git -C "$root" status --porcelain --untracked-files=no 2>/dev/null)" ] || dirty=true
nlibs=$(find "$b/lib" -name '*.so*' -type f | wc -l)
cat >"$b/bundle.json" <<JSON
{"commit": "$commit", "uncommitted_changes": $dirty, "made": "$(date -u +%Y-%m-%dT%H:%M:%SZ)",
 "made_on": "$(. /etc/os-release && echo "$PRETTY_NAME")", "libraries": $nlibs,
 "glibc_needed": "$needed", "glibc_bundled": "$bundled_glibc",
 "unpacked_bytes": $(du -sb "$b" | cut -f1)}
JSON

tar -C "$staging" -czf "$out.part" parallax-gpu || die "tar failed writing $out.part"
size=$(stat -c %s "$out.part")
limit=$((64 * 1024 * 1024))
if [ "$size" -ge "$limit" ]; then
  rm -f "$out.part"
  die "the bundle would be $((size / 1048576)) MiB, at or over the 64 MiB a GPU machine takes; nothing written"
fi
mv "$out.part" "$out"
echo "gpu-bundle: $out: $(awk -v s="$size" 'BEGIN {printf "%.1f", s / 1048576}') MiB ($(du -sm "$b" | cut -f1) MiB unpacked, $nlibs libraries; glibc $needed or newer used from the machine, else the bundled $bundled_glibc)" >&2

if [ $llvmpipe = 1 ]; then
  extra=${out%.tar.gz}-llvmpipe.tar.gz
  mkdir -p "$staging/mesa/parallax-gpu/llvmpipe"
  # Mesa's EGL vendor library and DRI drivers with their closure, but libc6 and the GCC
  # runtime (gcc-12-base, libgcc-s1, libstdc++6): the bundle carries those.
  pkgs=$(apt-cache depends --recurse --no-recommends --no-suggests --no-conflicts --no-breaks --no-replaces --no-enhances \
    libegl-mesa0 libgl1-mesa-dri | grep -v '^[ <]' | sort -u | grep -vxE 'libc6|gcc-12-base|libgcc-s1|libstdc\+\+6')
  [ -n "$pkgs" ] || die "--llvmpipe: apt-cache found no Mesa packages (apt-get update?)"
  # shellcheck disable=SC2086
  (cd "$staging/mesa/parallax-gpu/llvmpipe" && apt-get download -qq $pkgs >/dev/null 2>"$staging/apt.err") ||
    die "--llvmpipe: apt-get download failed: $(head -n 1 "$staging/apt.err")"
  tar -C "$staging/mesa" -czf "$extra.part" parallax-gpu || die "tar failed writing $extra.part"
  mv "$extra.part" "$extra"
  echo "gpu-bundle: $extra: $(awk -v s="$(stat -c %s "$extra")" 'BEGIN {printf "%.1f", s / 1048576}') MiB ($(echo "$pkgs" | wc -l) .deb files: llvmpipe for a machine without GL)" >&2
fi
