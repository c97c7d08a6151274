# Sourced by the bundle's launcher (`parallax`) and by gpu-bench.sh: decides, on the machine
# the bundle was unpacked on, which libraries the program runs with (docs/gpu.md, "Running on
# a GPU machine"). Copied into the bundle as lib/bundle-env.sh by tools/gpu-bundle.sh.
#
# px_bundle_env DIR sets
#   PX_BUNDLE_LIBPATH  the library path: DIR/lib, then DIR/lib/glvnd if the machine lacks
#                      glvnd's loaders, then the unpacked llvmpipe if asked; DIR/lib/glibc
#                      first where the bundled glibc is used
#   PX_BUNDLE_GLIBC    host: the machine's glibc is at least the one the bundle needs
#                      (lib/glibc/needed); bundle: it is older (or unknown), so the program
#                      runs under the bundled loader lib/glibc/ld-linux-x86-64.so.2
#   PX_BUNDLE_GLVND    host: the machine has libEGL.so.1, libOpenGL.so.0 and libGLdispatch.so.0
#                      (the NVIDIA driver relies on glvnd's); bundle: one is missing, so the
#                      three bundled ones are used together (they must come from one glvnd)
#   PX_BUNDLE_LLVMPIPE 1 where PARALLAX_BUNDLE_LLVMPIPE=1 and DIR/llvmpipe/root holds Mesa
#                      (unpacked by gpu-bench.sh when no GL is found): its EGL vendor file,
#                      libraries and DRI driver directory are exported for glvnd and Mesa
# Overrides: PARALLAX_BUNDLE_GLIBC=host|bundle, PARALLAX_BUNDLE_GLVND=host|bundle.
# Returns 1, with one line on stderr, where an override is not one of these.

px_bundle_find_lib() {  # px_bundle_find_lib SONAME: prints where the machine's dynamic loader would find it, or fails
  local name=$1 ldconfig d p
  for ldconfig in /sbin/ldconfig /usr/sbin/ldconfig; do
    [ -x "$ldconfig" ] || continue
    p=$("$ldconfig" -p 2>/dev/null | awk -v n="$name" '$1 == n && /x86-64/ {print $NF; exit}')
    if [ -n "$p" ] && [ -e "$p" ]; then echo "$p"; return 0; fi
  done
  for d in /lib/x86_64-linux-gnu /usr/lib/x86_64-linux-gnu /lib64 /usr/lib64 /lib /usr/lib /usr/local/lib; do
    if [ -e "$d/$name" ]; then echo "$d/$name"; return 0; fi
  done
  return 1
}
px_bundle_has_lib() { px_bundle_find_lib "$1" >/dev/null; }  # px_bundle_has_lib SONAME

px_bundle_env() {
  local dir=$1 needed host
  PX_BUNDLE_GLIBC=${PARALLAX_BUNDLE_GLIBC:-}
  case $PX_BUNDLE_GLIBC in
    host | bundle) ;;
    '')
      needed=$(cat "$dir/lib/glibc/needed" 2>/dev/null || echo 99)
      host=$(getconf GNU_LIBC_VERSION 2>/dev/null | sed -n 's/^glibc //p')
      if [ -n "$host" ] && [ "$(printf '%s\n%s\n' "$needed" "$host" | sort -V | head -n 1)" = "$needed" ]; then
        PX_BUNDLE_GLIBC=host
      else
        PX_BUNDLE_GLIBC=bundle
      fi ;;
    *) echo "parallax bundle: PARALLAX_BUNDLE_GLIBC=$PX_BUNDLE_GLIBC: expected host or bundle" >&2; return 1 ;;
  esac
  PX_BUNDLE_GLVND=${PARALLAX_BUNDLE_GLVND:-}
  case $PX_BUNDLE_GLVND in
    host | bundle) ;;
    '')
      if px_bundle_has_lib libEGL.so.1 && px_bundle_has_lib libOpenGL.so.0 && px_bundle_has_lib libGLdispatch.so.0; then
        PX_BUNDLE_GLVND=host
      else
        PX_BUNDLE_GLVND=bundle
      fi ;;
    *) echo "parallax bundle: PARALLAX_BUNDLE_GLVND=$PX_BUNDLE_GLVND: expected host or bundle" >&2; return 1 ;;
  esac
  PX_BUNDLE_LIBPATH=$dir/lib
  [ "$PX_BUNDLE_GLIBC" = bundle ] && PX_BUNDLE_LIBPATH=$dir/lib/glibc:$PX_BUNDLE_LIBPATH
  [ "$PX_BUNDLE_GLVND" = bundle ] && PX_BUNDLE_LIBPATH=$PX_BUNDLE_LIBPATH:$dir/lib/glvnd
  PX_BUNDLE_LLVMPIPE=0
  local mesa=$dir/llvmpipe/root
  if [ "${PARALLAX_BUNDLE_LLVMPIPE:-0}" = 1 ] && [ -e "$mesa/usr/share/glvnd/egl_vendor.d/50_mesa.json" ]; then
    PX_BUNDLE_LLVMPIPE=1
    # Debian 12's packages install into both /usr/lib and /lib (libexpat1: /lib only).
    PX_BUNDLE_LIBPATH=$PX_BUNDLE_LIBPATH:$mesa/usr/lib/x86_64-linux-gnu:$mesa/lib/x86_64-linux-gnu
    export __EGL_VENDOR_LIBRARY_FILENAMES=$mesa/usr/share/glvnd/egl_vendor.d/50_mesa.json
    export LIBGL_DRIVERS_PATH=$mesa/usr/lib/x86_64-linux-gnu/dri
  fi
  return 0
}
