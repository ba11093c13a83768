#!/bin/sh
# Idempotent set-up for a Debian 12 machine:
#  1. installs the Debian packages facetoon needs, only when some are missing
#     (silent when everything is present);
#  2. extracts the public-domain sample portrait astronaut.png (NASA photo of
#     Eileen Collins) from Debian's python3-skimage package into data/, with
#     apt-get download + dpkg-deb -x: nothing is installed.
# Usage: scripts/setup.sh [--dev]   (--dev adds the optional reference
#        libraries used by the benchmark harnesses: OpenCV, dlib)
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)

pkgs="build-essential cmake ninja-build pkg-config
 libjpeg62-turbo-dev libpng-dev libexif-dev libgif-dev libimagequant-dev
 libwebp-dev libavformat-dev libavcodec-dev libavutil-dev libswscale-dev
 liblapacke-dev libopenblas-dev libcjson-dev libxml2-dev libcmocka-dev
 libcairo2-dev libxxhash-dev opencv-data clang libavdevice-dev libswresample-dev libsndfile1-dev espeak-ng
 libmicrohttpd-dev libcurl4-openssl-dev chromium strace"
if [ "${1:-}" = "--dev" ]; then
  pkgs="$pkgs libopencv-dev libdlib-dev libdlib-data g++ valgrind"
fi
# the Python package (python/) and its tests
pkgs="$pkgs python3-venv python3-pip python3-setuptools python3-wheel python3-cffi
 python3-numpy python3-pytest python3-pil"

missing=""
for p in $pkgs; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing="$missing $p"
  fi
done
if [ -n "$missing" ]; then
  echo "facetoon setup: installing$missing" >&2
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO=sudo
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq >/dev/null
  # shellcheck disable=SC2086
  $SUDO apt-get install -y -qq --no-install-recommends $missing >/dev/null
fi

# The browser test of `facetoon serve` (tests/browser/): node + npm (any
# existing install is kept: Debian's npm conflicts with nodesource's
# nodejs) and playwright-core from tests/browser/package-lock.json, driving
# Debian's chromium (no browser download). Failures only skip that test.
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO=sudo
  $SUDO apt-get install -y -qq --no-install-recommends nodejs npm >/dev/null 2>&1 ||
    echo "facetoon setup: nodejs/npm not installed: the browser test will skip" >&2
fi
if command -v npm >/dev/null 2>&1 &&
   [ ! -f "$top/tests/browser/node_modules/playwright-core/package.json" ]; then
  (cd "$top/tests/browser" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 \
     npm ci --no-audit --no-fund --loglevel=error >/dev/null 2>&1) ||
    echo "facetoon setup: npm ci in tests/browser failed: the browser test will skip" >&2
fi

sample="$top/data/astronaut.png"
if [ ! -s "$sample" ]; then
  mkdir -p "$top/data"
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  (cd "$tmp" && apt-get download -qq python3-skimage >/dev/null 2>&1) || {
    [ -n "${SUDO+x}" ] || { SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo; }
    $SUDO apt-get update -qq >/dev/null
    (cd "$tmp" && apt-get download -qq python3-skimage >/dev/null)
  }
  dpkg-deb -x "$tmp"/python3-skimage_*.deb "$tmp/x"
  src=$(find "$tmp/x" -name astronaut.png | head -n 1)
  [ -n "$src" ] || { echo "facetoon setup: astronaut.png not found in python3-skimage" >&2; exit 1; }
  cp "$src" "$sample.tmp" && mv "$sample.tmp" "$sample"
fi
