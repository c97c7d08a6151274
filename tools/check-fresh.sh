#!/usr/bin/env bash
# Checks the README's Quick start on a bare machine: makes a clean Debian 12 root
# (debootstrap --variant=minbase, from the mirror apt is configured with), installs only what
# the README says must be there before the two commands (git; they run as root), clones this
# repository into it (its committed HEAD) with ../shared/data beside it as CI has it, runs
# tools/quickstart.sh and tools/test.sh there
# as root, and prints each one's time and the tests run and skipped. Removes the root and
# its bind mounts when it ends, also on failure or interrupt.
# Usage (as root): tools/check-fresh.sh [WORK_DIR]   (default: a new directory under /var/tmp;
# needs ~6 GB there). A full run installs ~1.3 GB of packages and builds twice.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
[ "$(id -u)" -eq 0 ] || { echo "check-fresh: run as root (debootstrap, chroot, mount)" >&2; exit 2; }
work=${1:-$(mktemp -d /var/tmp/parallax-fresh.XXXXXX)}
mkdir -p "$work"
chroot_dir="$work/root"
mounted=()

cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  local i
  for ((i = ${#mounted[@]} - 1; i >= 0; i--)); do
    umount -l "${mounted[i]}" 2>/dev/null || echo "check-fresh: could not unmount ${mounted[i]}" >&2
  done
  # Remove the root only once nothing is mounted under it.
  if ! grep -q " $chroot_dir" /proc/mounts; then rm -rf "$work"; else echo "check-fresh: mounts remain under $chroot_dir; left it" >&2; fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

bind() {  # bind SOURCE: mounts SOURCE at the same path in the root
  mkdir -p "$chroot_dir$1"
  mount --rbind "$1" "$chroot_dir$1"
  mount --make-rslave "$chroot_dir$1"
  mounted+=("$chroot_dir$1")
}

# The mirror apt uses here (deb822 .sources or one-line sources.list).
mirror=$(cat /etc/apt/sources.list.d/*.sources 2>/dev/null | awk '/^URIs:/ && $2 !~ /security/ { print $2; exit }')
[ -n "$mirror" ] || mirror=$(grep -hE '^deb ' /etc/apt/sources.list /etc/apt/sources.list.d/*.list 2>/dev/null | grep -v security | awk '{ print $2; exit }')
[ -n "$mirror" ] || mirror=http://deb.debian.org/debian
command -v debootstrap >/dev/null || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq debootstrap >/dev/null

secs() { date +%s; }
t0=$(secs)
echo "check-fresh: debootstrap bookworm (minbase) from $mirror into $chroot_dir" >&2
debootstrap --variant=minbase bookworm "$chroot_dir" "$mirror" >"$work/debootstrap.log" 2>&1 ||
  { tail -20 "$work/debootstrap.log" >&2; exit 1; }
echo "check-fresh: root made in $(( $(secs) - t0 )) s" >&2
bind /proc; bind /sys; bind /dev
cp /etc/resolv.conf "$chroot_dir/etc/resolv.conf"

# The clone: this repository's committed HEAD, as a user would clone it (no caches, no build).
git clone -q --no-local "$root" "$chroot_dir/src/parallax"
echo "check-fresh: cloned $(git -C "$root" rev-parse --short HEAD)" >&2
# The data made by others that CI keeps beside every checkout (../shared/data: the LAS, LAZ and
# COPC files the tests read in place, never copied into the project), beside the clone as CI
# has it, read-only.
if [ -d "$root/../shared/data" ]; then
  mkdir -p "$chroot_dir/src/shared/data"
  mount --bind "$root/../shared/data" "$chroot_dir/src/shared/data"
  mounted+=("$chroot_dir/src/shared/data")
  mount -o remount,bind,ro "$chroot_dir/src/shared/data"
  echo "check-fresh: ../shared/data bound beside the clone (read-only), as CI has it" >&2
fi

in_root() { chroot "$chroot_dir" /usr/bin/env -i HOME=/root PATH=/usr/sbin:/usr/bin:/sbin:/bin LANG=C.UTF-8 bash -c "$1"; }
# What the README says must be there before the two commands: git (root: no sudo needed).
in_root 'apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends git >/dev/null'
# This site's TLS trust, as its machines have it: CA certificates it added under
# /usr/local/share/ca-certificates (a TLS-inspecting proxy's, say) and npm told to use the
# system bundle (/etc/npmrc, /usr/etc/npmrc). Without them a bare root behind such a proxy
# cannot reach the npm registry (npm pack fails, and so do the tests on fetched data).
if ls /usr/local/share/ca-certificates/*.crt >/dev/null 2>&1; then
  mkdir -p "$chroot_dir/usr/local/share/ca-certificates"
  cp /usr/local/share/ca-certificates/*.crt "$chroot_dir/usr/local/share/ca-certificates/"
  in_root 'DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends ca-certificates >/dev/null && update-ca-certificates >/dev/null'
  echo "check-fresh: the host's own CA certificates copied in: $(cd /usr/local/share/ca-certificates && echo *.crt)" >&2
fi
for rc_file in /etc/npmrc /usr/etc/npmrc; do
  [ -f "$rc_file" ] && mkdir -p "$chroot_dir$(dirname "$rc_file")" && cp "$rc_file" "$chroot_dir$rc_file"
done

run_step() {  # run_step NAME COMMAND: runs it in the clone, logs it, prints its time
  local name=$1 cmd=$2 t rc=0
  t=$(secs)
  in_root "cd /src/parallax && $cmd" >"$work/$name.log" 2>&1 || rc=$?
  echo "check-fresh: $cmd: exit $rc in $(( $(secs) - t )) s" >&2
  return $rc
}
rc=0
run_step quickstart tools/quickstart.sh || rc=1
run_step test tools/test.sh || rc=1
# Tests run and skipped, per suite: ctest's summary and tools/test.sh's last lines.
grep -E "tests passed|tests failed out of" "$work/test.log" | sed 's/^/check-fresh: ctest: /' >&2 || true
grep -E "^test: " "$work/test.log" | sed 's/^/check-fresh: /' >&2 || true
[ "$rc" -eq 0 ] || { echo "check-fresh: FAILED; the last lines of each log:" >&2; tail -n 25 "$work"/quickstart.log "$work"/test.log >&2; }
echo "check-fresh: total $(( $(secs) - t0 )) s" >&2
exit "$rc"
