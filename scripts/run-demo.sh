#!/bin/sh
# The main job on the built-in sample: set-up, build, then `facetoon demo`,
# which animates the public-domain portrait data/astronaut.png. Arguments are
# passed to `facetoon demo` (default output: out/demo.gif).
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
"$top/scripts/setup.sh"
build=${FT_BUILD_DIR:-$top/build}
cmake -S "$top" -B "$build" -G Ninja >/dev/null
cmake --build "$build" --target facetoon >/dev/null
mkdir -p "$top/out"
cd "$top"
if [ "$#" -eq 0 ]; then
  set -- -o out/demo.gif
fi
exec "$build/facetoon" demo "$@"
