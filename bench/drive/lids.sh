#!/bin/sh
# lids.sh PHOTO [STYLE] : does the judge's / driver's pixel brow reading
# (ft_face_brow_raise, through bench_drive corr) move when the eyes close
# and the brows do not? Renders stills of PHOTO (facetoon render, 512 px):
# 10 at rest, then eyes 1 0.8 0.6 0.4 0.2 0.1 0 with the brows as
# photographed, then brows +0.3 and -0.3 with the eyes open and shut; reads
# them as one clip (tracked from the face found on PHOTO, rest = the first
# 10) and prints the brows' pixel reading (rest's corner distances, + up)
# of the last 11. Ideal: 0 for the eye-only stills, and the same reading
# for brows +-0.3 with the eyes open and shut.
# Environment: B (build folder, default build), S (style, default toon:
# also the second argument); writes to a temporary folder.
B=${B:-build}; p=$1; S=${2:-${S:-toon}}
[ -f "$p" ] || { echo "usage: $0 PHOTO [STYLE]" >&2; exit 2; }
d=$(mktemp -d); trap 'rm -rf "$d"' EXIT; n=0
fr() { $B/facetoon render "$p" --style "$S" --size 512 --eyes "$1" --brows "$2" \
         -o "$d/f$(printf %03d $n).png" || exit 1; n=$((n + 1)); }
for i in 0 1 2 3 4 5 6 7 8 9; do fr 1 0; done
for e in 1 0.8 0.6 0.4 0.2 0.1 0; do fr $e 0; done
fr 1 0.3; fr 0 0.3; fr 1 -0.3; fr 0 -0.3
echo "eyes/brows: 1/0 .8/0 .6/0 .4/0 .2/0 .1/0 0/0 | 1/+.3 0/+.3 1/-.3 0/-.3   ($(basename "$p"), $S)"
$B/bench/bench_drive corr "$d" "$d" --dump --start "$p" 2>/dev/null |
  awk '/^ *[0-9]+ \|/ && $1 >= 10 { printf " %+.3f", $9; if ($1 == 16) printf " |" } END { print "" }'
