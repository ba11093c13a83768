#!/bin/sh
# valgrind memcheck on the demo (and on detect, landmarks and a short
# animate of the same sample photo): no invalid access, no use of uninitialised values, no definite or
# indirect leak. Exit 0 when clean, 1 on any error.
# Usage: scripts/valgrind-demo.sh [BUILD_DIR] [-- DEMO ARGS...]
#   BUILD_DIR defaults to build/ (a normal, non-sanitizer build: valgrind and
#   ASan do not mix). Without DEMO ARGS the demo runs with
#   $FT_VALGRIND_DEMO_ARGS (default: a short, small clip, since memcheck is
#   ~30x slower: --size 128 --fps 4 --hold 0.6 --threads 1 -q).
# Suppressions: fuzz/valgrind.supp (reviewed, normally empty).
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$top/build}
[ $# -gt 0 ] && shift
[ "${1:-}" = "--" ] && shift
cli="$build/facetoon"
if ! command -v valgrind >/dev/null 2>&1; then
  echo "valgrind-demo: SKIP: valgrind is not installed (apt-get install valgrind)"
  exit 0
fi
if [ ! -x "$cli" ]; then
  echo "valgrind-demo: $cli is not built" >&2
  exit 1
fi
if grep -q "AddressSanitizer\|__asan_init" "$cli" 2>/dev/null; then
  echo "valgrind-demo: $cli is a sanitizer build; use a plain build" >&2
  exit 1
fi
sample="$top/data/astronaut.png"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
supp="$top/fuzz/valgrind.supp"
vg="valgrind --tool=memcheck --error-exitcode=99 --leak-check=full
 --show-leak-kinds=definite,indirect --errors-for-leak-kinds=definite,indirect
 --track-origins=yes --num-callers=30 --suppressions=$supp"
fail=0

# run NAME ARGS...: one memcheck run; prints a one-line verdict.
run() {
  name=$1
  shift
  log="$out/$name.log"
  set +e
  # shellcheck disable=SC2086
  $vg --log-file="$log" "$cli" "$@" >"$out/$name.out" 2>"$out/$name.err"
  rc=$?
  set -e
  if grep -q "not available in this build yet" "$out/$name.err"; then
    echo "valgrind-demo: SKIP: $name: the subcommand is still a placeholder"
    return 0
  fi
  errs=$(sed -n 's/.*ERROR SUMMARY: \([0-9]*\) errors.*/\1/p' "$log" | tail -n 1)
  if [ "$rc" -eq 99 ] || [ "${errs:-1}" != 0 ]; then
    echo "valgrind-demo: FAIL: $name: ${errs:-?} memcheck errors (exit $rc)"
    sed -n '/^==[0-9]*== [A-Z].*\(Invalid\|uninitialised\|definitely\|indirectly\|Mismatched\)/,/^==[0-9]*== $/p' "$log" | head -n 60
    fail=1
  elif [ "$rc" -ne 0 ]; then
    echo "valgrind-demo: FAIL: $name: exit $rc: $(head -n 1 "$out/$name.err")"
    fail=1
  else
    echo "valgrind-demo: ok: $name (0 errors, no definite/indirect leaks)"
  fi
}

if [ ! -s "$sample" ]; then
  echo "valgrind-demo: SKIP: $sample is absent (run scripts/setup.sh)"
  exit 0
fi
run detect detect "$sample"
run landmarks landmarks -o "$out/astronaut.pts" "$sample"
# the animation pipeline on a few small frames (rig, fields, remap, toon,
# GIF), from the landmarks file when the run above wrote it
if [ -s "$out/astronaut.pts" ]; then
  run animate animate --points "$out/astronaut.pts" --size 160 --duration 0.6 \
    --fps 5 --expr happiness=0.8,surprise=0.3 --style toon -q -o "$out/anim.gif" "$sample"
else
  run animate animate --size 160 --duration 0.6 --fps 5 -q -o "$out/anim.gif" "$sample"
fi
if [ $# -gt 0 ]; then
  run demo demo -o "$out/demo.gif" "$@"
else
  # shellcheck disable=SC2086
  run demo demo -o "$out/demo.gif" ${FT_VALGRIND_DEMO_ARGS:---size 128 --fps 4 --hold 0.6 --threads 1 -q}
fi
exit $fail
