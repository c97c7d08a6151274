#!/usr/bin/env bash
# Installs the Debian 12 packages Parallax builds and tests with, and only those missing.
# Idempotent and quiet when nothing is missing. Needs root (or sudo) when something is.
set -euo pipefail

packages=(
  build-essential cmake pkg-config ccache
  libpcl-dev libopenvdb-dev libtbb-dev libflann-dev
  libdraco-dev draco
  libglfw3-dev libglm-dev libepoxy-dev libegl-dev libegl1-mesa-dev libgl1-mesa-dri
  xvfb xauth
  libpng-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-skimage python3-matplotlib
)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [ "$status" = "install ok installed" ] || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install-deps: installing ${#missing[@]} missing package(s): ${missing[*]}" >&2
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done" >&2
