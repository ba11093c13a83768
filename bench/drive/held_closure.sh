#!/bin/sh
# held_closure.sh NAMES [BUILD] : the driver's first closure held shut.
# Per face of NAMES (a file of 300-W training names, one per line; use the
# held-out split's, doc/bench-shape.md), `facetoon animate` makes a 4 s
# driver from the photo with held_closure_timeline.json (no blinks; the eyes
# shut from 1.15 s to 2.05 s, opening by 2.25 s), and `bench_drive trace`
# prints the eye opening the driver gives the portrait (its rig's eye
# value): the mean over frames 5-20 (rest) and 34-50 (held shut: 0 would be
# the portrait's eyes shut). Run from a scratch folder; TR: the training
# folder (default ../shared/faces300w/train beside the source tree); TL:
# another timeline with the same frames (e.g. the eyes held at 0.35, a
# squint, to check that it is not taken for a shut eye; its clips are named
# A_<name>.mp4 too, so use another scratch folder).
names=$1; B=${2:-build}; here=$(cd "$(dirname "$0")" && pwd)
TR=${TR:-$here/../../../shared/faces300w/train}; tl=${TL:-$here/held_closure_timeline.json}
for n in $(cat "$names"); do
  [ -f "A_$n.mp4" ] || "$B/facetoon" animate "$TR/$n.jpg" --timeline "$tl" --style photo \
    --size 480 -o "A_$n.mp4" -q || { echo "$n: animate failed"; continue; }
  "$B/bench/bench_drive" trace "A_$n.mp4" "$tl" --dump | awk -v n="$n" '
    $1 >= 34 && $1 <= 50 { s += $8; c++ } $1 >= 5 && $1 <= 20 { r += $8; rc++ }
    END { if (c && rc) printf "%s rest %.2f shut %.2f\n", n, r / rc, s / c; else print n ": no trace" }'
done
