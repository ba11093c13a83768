#!/bin/sh
# The shared library's exports are exactly its public API: no internal
# ft__ symbol, nothing outside the ft_ namespace, and every exported
# function declared with FT_API in an installed header.
# Usage: check_exports.sh LIBFACETOON.so INCLUDE_DIR
set -eu
lib=$1
inc=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
nm -D --defined-only "$lib" | awk '{print $3}' | sort -u >"$tmp/exported"
[ -s "$tmp/exported" ] || { echo "no exported symbol in $lib" >&2; exit 1; }
if grep '^ft__' "$tmp/exported"; then
  echo "FAIL: internal ft__ symbols exported from $lib (above)" >&2
  exit 1
fi
if grep -v '^ft_' "$tmp/exported"; then
  echo "FAIL: symbols outside the ft_ namespace exported from $lib (above)" >&2
  exit 1
fi
cat "$inc"/facetoon/*.h | grep '^FT_API' | grep -o 'ft_[a-z0-9_]*(' | tr -d '(' |
  sort -u >"$tmp/declared"
if comm -23 "$tmp/exported" "$tmp/declared" | grep .; then
  echo "FAIL: exported but not declared FT_API in $inc/facetoon (above)" >&2
  exit 1
fi
echo "ok: $(wc -l <"$tmp/exported") exported functions, all FT_API, no ft__"
