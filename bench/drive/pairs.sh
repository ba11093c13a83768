#!/bin/sh
# pairs.sh [SET] : every pair of a set through pair.sh, then one summary table
# (per pair and signal: r at lag 0, landmarks / pixels, and whether the
# issue's goal holds: r >= 0.85 with the best lag within +-1 in either
# reading; a pair passes when all three signals and the frame counts do).
# SET: val (the six val pairs of doc/bench-drive.md), val2 (six more val
# pairs of five other val faces, every 40th: never looked at before they
# were run), held (six pairs of held-out TRAINING faces of the project's
# split /tmp/ertrain_HOLD, its faces 1, 51, ... 251: the drivers
# the drive measures were chosen on), held2 (six pairs of the held-out faces
# 25, 75, ... 275, used for nothing before), held3 (six pairs of the
# held-out faces 12, 62, ... 262) and held4 (six pairs of the held-out faces
# 37, 87, ... 287), both new in the seventh session (drive8): a detector
# finds one face on each; drive8's choices were made on held ... held4),
# or all (the six).
# Same environment as pair.sh (S, M, J, JT, T, B, V, TR, FT); run from a scratch
# folder holding tl.json. The full output of each pair goes to
# pairs_<set>_<style>.log beside the table.
set=${1:-all}; S=${S:-toon}; export S
here=$(dirname "$0")
val="0003:0050 0050:0133 0133:0123 0123:0003 0011:0021 0021:0011"
val2="0040:0080 0080:0120 0120:0160 0160:0200 0200:0040 0040:0200"
held="afw_1051618982_1:afw_9545523490_2 afw_9545523490_2:helen_trainset_1620560362_1 \
helen_trainset_1620560362_1:helen_trainset_2165528796_1 helen_trainset_2165528796_1:lfpw_trainset_image_0140 \
lfpw_trainset_image_0140:lfpw_trainset_image_0502 lfpw_trainset_image_0502:afw_1051618982_1"
held2="afw_3729198156_2:helen_trainset_129408727_1 helen_trainset_129408727_1:helen_trainset_2066420581_1 \
helen_trainset_2066420581_1:helen_trainset_2257804450_1 helen_trainset_2257804450_1:lfpw_trainset_image_0318 \
lfpw_trainset_image_0318:lfpw_trainset_image_0674 lfpw_trainset_image_0674:afw_3729198156_2"
held3="afw_237815567_3:helen_trainset_1124465440_1 helen_trainset_1124465440_1:helen_trainset_183204955_1 \
helen_trainset_183204955_1:helen_trainset_2205474871_3 helen_trainset_2205474871_3:lfpw_trainset_image_0224 \
lfpw_trainset_image_0224:lfpw_trainset_image_0580 lfpw_trainset_image_0580:afw_237815567_3"
held4="afw_4538917191_23:helen_trainset_142661608_1 helen_trainset_142661608_1:helen_trainset_2106937488_1 \
helen_trainset_2106937488_1:lfpw_trainset_image_0039 lfpw_trainset_image_0039:lfpw_trainset_image_0404 \
lfpw_trainset_image_0404:lfpw_trainset_image_0762 lfpw_trainset_image_0762:afw_4538917191_23"
case $set in
val) list=$val ;; val2) list=$val2 ;; held) list=$held ;; held2) list=$held2 ;;
held3) list=$held3 ;; held4) list=$held4 ;;
all) list="$held $held2 $held3 $held4 $val $val2" ;;
*) list=$set ;;   # or an explicit list "A:B A:B ..."
esac
log=pairs_$(echo "$set" | tr -c 'a-z0-9\n' _ | cut -c1-20)_$S.log; : > "$log"
printf '| A -> B (%s, judge %s%s) | eyes | mouth | brows | goal |\n|---|---:|---:|---:|---|\n' "$S" "${J:-start}" "${JT:+ from $JT}"
np=0; npass=0
for p in $list; do
  a=${p%%:*}; b=${p#*:}
  out=$(sh "$here/pair.sh" "$a" "$b" 2>&1); echo "$out" >> "$log"
  echo "$out" | awk -v a="$a" -v b="$b" '
    /r\(lag 0\)/ { split($0, q, "="); v = q[2] + 0
                   if ($1 == "eyes" && $2 == "(landmarks)") el = v; if ($1 == "eyes" && $2 == "(pixels)") ep = v
                   if ($1 == "mouth" && $2 == "(landmarks)") ml = v; if ($1 == "mouth" && $2 == "(pixels)") mp = v
                   if ($1 == "brows" && $2 == "(landmarks)") bl = v; if ($1 == "brows" && $2 == "(pixels)") bp = v }
    /^goal/ { ge = $10; gm = $12; gb = $14; res = $NF }
    END { printf "| %s -> %s | %.2f / %.2f %s | %.2f / %.2f %s | %.2f / %.2f %s | %s |\n", a, b,
                 el, ep, ge == "yes" ? "ok" : "-", ml, mp, gm == "yes" ? "ok" : "-",
                 bl, bp, gb == "yes" ? "ok" : "-", res == "" ? "ERROR" : res }'
  np=$((np + 1)); echo "$out" | grep -q -- '-> PASS$' && npass=$((npass + 1))
done
echo "pairs meeting the goal in all three signals: $npass of $np ($S)"
