#!/bin/sh
# pair.sh A B : a driver made from face A drives face B; B driven is compared
# with B animated by the same timeline (issue 16's motion-transfer measure).
# A and B: a val face's number (0003 = ../shared/faces300w/val/lfpw_testset_image_0003.jpg)
# or a training face's name (afw_1051618982_1 = ../shared/faces300w/train/afw_1051618982_1.jpg).
# Run from a scratch folder holding tl.json (bench/drive/measure_timeline.json).
# S=STYLE renders B's reference and driven clips in that style (default toon);
# M=METHOD is the re-detection's landmark method (track, the default; ert; asm);
# J=start (default) starts the re-detection of both clips of B from B's face
# found on B's photo (bench_drive corr --start), and JT=start (the default
# when the timeline has no "roll" key, else JT=prev) fits every frame from
# that start shape (--track-from start: the head does not move in these
# clips, and a track carried from frame to frame slid onto a toon's cheek
# shadows or moustache: doc/bench-drive.md, drive6); JT=prev tracks from
# the previous frame's shape (the judge of 2026-12-24 drive4-5 and the
# merged main), JT=pose from the start shape moved onto the previous
# frame's head pose; J=detect from the detector
# on the clips' own frames (the judge before 2026-12-24 drive4; it took a
# drawn eye of val 0050's toon for a face: doc/bench-drive.md);
# T=TIMELINE another timeline than tl.json (its clips are named after it), e.g.
# one with a "roll" key (bench/drive/roll_timeline.json): corr then also
# correlates the re-detected head roll.
# FIT=ert judges with the cascade alone (bench_drive corr --fit ert: the
# judge before the twelfth session); the default is the product's fit.
# FT=BINARY drives with another facetoon (e.g. a build of main, for a before
# / after figure with the same judge); B's bench_drive judges.
# A third argument writes a contact sheet (reference above, driven below).
B=${B:-build}; V=${V:-../shared/faces300w/val}; TR=${TR:-../shared/faces300w/train}
S=${S:-toon}; M=${M:-track}; T=${T:-tl.json}; J=${J:-start}
t=$(basename "$T" .json); [ "$t" = tl ] && t= || t=_$t
grep -q '"roll"' "$T" && JT=${JT:-prev} || JT=${JT:-start}
photo() { case $1 in [0-9][0-9][0-9][0-9]) echo "$V/lfpw_testset_image_$1.jpg" ;; *) echo "$TR/$1.jpg" ;; esac; }
a=$1; b=$2; pa=$(photo "$a"); pb=$(photo "$b")
[ -f A$a$t.mp4 ] || $B/facetoon animate "$pa" --timeline $T --no-blink --style photo --size 320 -o A$a$t.mp4 -q || exit 1
[ -f R${b}_$S$t.mp4 ] || $B/facetoon animate "$pb" --timeline $T --no-blink --style $S --size 512 -o R${b}_$S$t.mp4 -q || exit 1
${FT:-$B/facetoon} drive "$pb" --video A$a$t.mp4 --style $S --size 512 -o D${a}_${b}_$S$t.mp4 -q || exit 1
echo "== A $a -> B $b ($S${t:+, $T}, re-detected by $M, judge $J${JT:+ from $JT})"
[ "$J" = start ] && js="--start $pb --track-from $JT" || js=
$B/bench/bench_drive corr R${b}_$S$t.mp4 D${a}_${b}_$S$t.mp4 --method $M ${FIT:+--fit $FIT} $js ${3:+--sheet $3}
