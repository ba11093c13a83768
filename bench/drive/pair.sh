#!/bin/sh
# pair.sh A B : driver from val face A, drive val face B, compare with B's reference
# run from a scratch folder holding tl.json (bench/drive/measure_timeline.json)
# S=STYLE renders B's reference and driven clips in that style (default toon);
# M=METHOD is the re-detection's landmark method (track, the default; ert; asm);
# T=TIMELINE another timeline than tl.json (its clips are named after it), e.g.
# one with a "roll" key (bench/drive/roll_timeline.json): corr then also
# correlates the re-detected head roll
B=${B:-build}; V=${V:-../shared/faces300w/val}; S=${S:-toon}; M=${M:-track}; T=${T:-tl.json}
t=$(basename "$T" .json); [ "$t" = tl ] && t= || t=_$t
a=$1; b=$2
[ -f A$a$t.mp4 ] || $B/facetoon animate $V/lfpw_testset_image_$a.jpg --timeline $T --no-blink --style photo --size 320 -o A$a$t.mp4 -q
[ -f R${b}_$S$t.mp4 ] || $B/facetoon animate $V/lfpw_testset_image_$b.jpg --timeline $T --no-blink --style $S --size 512 -o R${b}_$S$t.mp4 -q
$B/facetoon drive $V/lfpw_testset_image_$b.jpg --video A$a$t.mp4 --style $S --size 512 -o D${a}_${b}_$S$t.mp4 -q
echo "== A $a -> B $b ($S${t:+, $T}, re-detected by $M)"
$B/bench/bench_drive corr R${b}_$S$t.mp4 D${a}_${b}_$S$t.mp4 --method $M ${3:+--sheet $3}
