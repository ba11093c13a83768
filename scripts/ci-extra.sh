#!/bin/sh
# Checks CI runs after the test suites: the install tree, and (when the
# script exists) valgrind memcheck on the demo.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
"$top/scripts/check-install.sh" "$top/build"
if [ -x "$top/scripts/valgrind-demo.sh" ]; then
  "$top/scripts/valgrind-demo.sh" "$top/build"
fi
