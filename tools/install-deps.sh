#!/usr/bin/env bash
# Installs the Debian 12 packages Parallax builds and tests with, and only those missing.
# Idempotent and quiet when nothing is missing. Needs root (or sudo) when something is.
# --fuzz adds what tools/fuzz.sh needs on top (clang, its libFuzzer/sanitizer runtimes).
set -euo pipefail

packages=(
  build-essential cmake pkg-config ccache
  libpcl-dev libopenvdb-dev libtbb-dev libflann-dev
  libdraco-dev draco
  libzmq3-dev cppzmq-dev python3-zmq libzstd-dev
  libglfw3-dev libglm-dev libepoxy-dev libegl-dev libegl1-mesa-dev libgl1-mesa-dri
  xvfb xauth
  libpng-dev libcli11-dev nlohmann-json3-dev
  libcurl4-openssl-dev  # HTTP range reads of remote COPC files (io/http_file.cpp)
  lighttpd  # the web server tests/io/http_file_test.cpp starts on a loopback port (never as a service)
  libgtest-dev libgmock-dev libbenchmark-dev
  glslang-tools  # glslangValidator: every shader variant checked offline (tests/gl/glslang_test.sh)
  python3-skimage python3-matplotlib
  debootstrap  # tools/gpu-bundle-test.sh makes its clean Debian root with it
  time  # /usr/bin/time: peak memory in tools/large-scan-bench.sh
)
# tools/fetch-data.sh fetches the test data with `npm pack`: Debian's npm, unless an npm is
# already there (a Node.js from elsewhere, such as NodeSource's nodejs, bundles its own npm and
# conflicts with Debian's).
command -v npm >/dev/null 2>&1 || packages+=(npm)
if [ "${1:-}" = "--fuzz" ]; then
  # libclang-rt-14-dev ships libclang_rt.fuzzer and the ASan/UBSan runtimes (clang-14 only
  # recommends it); libomp-14-dev because the fuzz configure still runs find_package(OpenMP).
  packages+=(clang clang-14 libclang-rt-14-dev libomp-14-dev)
elif [ $# -gt 0 ]; then
  echo "usage: tools/install-deps.sh [--fuzz]" >&2; exit 2
fi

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
# lighttpd is a test tool here (the tests start their own, on a loopback port); its package
# enables the system's web server on port 80, and starts it where an init system runs. Put
# back as it was: stopped and disabled.
if [[ " ${missing[*]} " == *" lighttpd "* ]]; then
  $sudo systemctl disable --now lighttpd >/dev/null 2>&1 || true
  $sudo update-rc.d lighttpd disable >/dev/null 2>&1 || true
  $sudo invoke-rc.d lighttpd stop >/dev/null 2>&1 || true
fi
echo "install-deps: done" >&2
