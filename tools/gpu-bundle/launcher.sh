#!/usr/bin/env bash
# The bundle's `parallax`: runs bin/parallax with the bundle's libraries (lib/bundle-env.sh
# says which: the machine's glibc and glvnd where it has them, the bundled ones where not).
# Arguments are parallax's own: ./parallax bench --backend gl --method mvr ...
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
. "$here/lib/bundle-env.sh"
px_bundle_env "$here" || exit 1
if [ "$PX_BUNDLE_GLIBC" = bundle ]; then
  exec "$here/lib/glibc/ld-linux-x86-64.so.2" --library-path "$PX_BUNDLE_LIBPATH${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" "$here/bin/parallax" "$@"
fi
export LD_LIBRARY_PATH=$PX_BUNDLE_LIBPATH${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
exec "$here/bin/parallax" "$@"
