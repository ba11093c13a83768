#!/bin/sh
# The whole test suite, from a fresh Debian 12 machine: set-up (packages +
# sample photo), a -Werror build, ctest. Extra CMake arguments may be passed
# in FT_CMAKE_ARGS, a build folder in FT_BUILD_DIR (default build/), extra
# ctest arguments in FT_CTEST_ARGS (e.g. "-L ^threads$": only the tests
# labelled threads in tests/CMakeLists.txt).
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
"$top/scripts/setup.sh"
build=${FT_BUILD_DIR:-$top/build}
# shellcheck disable=SC2086
cmake -S "$top" -B "$build" -G Ninja -DFT_WERROR=ON ${FT_CMAKE_ARGS:-} >/dev/null
cmake --build "$build"
# shellcheck disable=SC2086
ctest --test-dir "$build" --output-on-failure -j2 --timeout 600 ${FT_CTEST_ARGS:-}
