#!/bin/sh
# pair.sh A B : driver from val face A, drive val face B, compare with B's reference
# run from a scratch folder holding tl.json (bench/drive/measure_timeline.json)
B=${B:-build}; V=${V:-../shared/faces300w/val}
a=$1; b=$2
[ -f A$a.mp4 ] || $B/facetoon animate $V/lfpw_testset_image_$a.jpg --timeline tl.json --no-blink --style photo --size 320 -o A$a.mp4 -q
[ -f R$b.mp4 ] || $B/facetoon animate $V/lfpw_testset_image_$b.jpg --timeline tl.json --no-blink --size 512 -o R$b.mp4 -q
$B/facetoon drive $V/lfpw_testset_image_$b.jpg --video A$a.mp4 --size 512 -o D${a}_$b.mp4 -q
echo "== A $a -> B $b"
$B/bench/bench_drive corr R$b.mp4 D${a}_$b.mp4 ${3:+--sheet $3}
