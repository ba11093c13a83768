#!/bin/sh
# Runs the same render / animate / demo / caricature commands with two
# facetoon binaries and compares every output file byte for byte (a
# restructuring must change no command's output).
# Usage: scripts/check-byte-identical.sh OLD_FACETOON NEW_FACETOON [NFACES]
#   NFACES: how many photos of ../shared/faces300w/val to add to the sample
#   (default 10; skipped with a note when the folder is absent).
# Exit status: 0 all identical, 1 a difference (listed) or a command on the
# sample that failed (with either binary), 2 usage.
set -eu
[ $# -ge 2 ] || { echo "usage: $0 OLD_FACETOON NEW_FACETOON [NFACES]" >&2; exit 2; }
top=$(cd "$(dirname "$0")/.." && pwd)
old=$(realpath "$1")
new=$(realpath "$2")
nfaces=${3:-10}
work=$(mktemp -d)
# FT_KEEP=1 keeps the outputs (the folder is printed)
if [ "${FT_KEEP:-0}" = 1 ]; then echo "check-byte-identical: outputs in $work" >&2
else trap 'rm -rf "$work"' EXIT; fi

sample="$top/data/astronaut.png"
[ -s "$sample" ] || { echo "check-byte-identical: $sample missing (run scripts/setup.sh)" >&2; exit 2; }
photos="$sample"
val="$top/../shared/faces300w/val"
if [ -d "$val" ]; then
  photos="$photos $(ls "$val"/*.jpg "$val"/*.png 2>/dev/null | sort | head -n "$nfaces")"
else
  echo "check-byte-identical: $val absent, checking the sample only" >&2
fi

# run NAME ARGS...: runs "facetoon ARGS" with each binary in its own folder
# (@ in an argument is replaced by that folder); the exit codes must agree.
n=0
run() {
  name=$1; shift
  for which in old new; do
    d="$work/$which/$name"
    mkdir -p "$d"
    eval bin=\$$which
    set +e
    (
      cd "$d"
      args=""
      for a in "$@"; do
        args="$args '$(printf %s "$a" | sed "s|@|$d|g")'"
      done
      eval "\"$bin\" $args" >"$d/.stdout" 2>"$d/.stderr"
    )
    echo $? >"$d/.rc"
    set -e
  done
  n=$((n + 1))
}

run demo-gif demo -q -o @/x.gif
run demo-webp demo -q --format webp -o @/x.webp
run demo-png demo -q -o @/frames/
run demo-comic demo -q --style comic --size 256 --duration 3.6 --fps 10 -o @/x.gif
run demo-car demo -q --exaggerate 1.8 --trapezoid inverted:0.3 --size 256 --duration 3.6 --fps 10 -o @/x.gif

i=0
for p in $photos; do
  i=$((i + 1))
  run "r$i-toon" render "$p" -o @/a.png
  run "r$i-photo" render "$p" --style photo --expr happiness=0.8 --eyes 0.5 -o @/a.png --points-out @/a.pts
  run "r$i-comic" render "$p" --style comic --expr surprise=1 --mouth 0.3 --size 256 -o @/a.png
  run "r$i-car" render "$p" --exaggerate 1.8 --trapezoid inverted:0.3 --style sketch -o @/a.jpg
  run "r$i-face1" render "$p" --face 1 --size 300 -o @/a.png
  run "a$i-gif" animate -q "$p" --expr happiness=1 --duration 1 --fps 10 --size 256 -o @/a.gif
  run "a$i-png" animate -q "$p" --expr anger=0.7 --style soft --duration 0.6 --fps 10 --size 200 --loop -o @/f/
  run "a$i-car" animate -q "$p" --exaggerate 1.8 --trapezoid inverted:0.3 --style poster --duration 0.5 --fps 10 --size 256 -o @/a.gif
  run "c$i" caricature "$p" --exaggerate 1.8 --trapezoid inverted:0.3 -o @/c.png --points-out @/c.pts
  run "l$i" landmarks "$p" -o @/l.pts
  run "d$i" detect "$p"
  run "dj$i" detect "$p" --json --cascade /usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml
done
# given landmarks (--points) from the val set's own .pts files
for p in $photos; do
  pts="${p%.*}.pts"
  [ -f "$pts" ] || continue
  run "p-$(basename "$p")" render "$p" --points "$pts" --style poster --size 256 -o @/a.png
  run "pa-$(basename "$p")" animate -q "$p" --points "$pts" --duration 0.5 --fps 10 --size 256 -o @/a.gif
  break
done
# failures: their messages and exit codes
printf 'not an image\n' >"$work/bad.png"
printf '{"duration": 2, "keyframes": [{"t": 9}]}\n' >"$work/bad.json"
printf 'version: 1\nn_points: 68\n{\n' >"$work/bad.pts"
run e-missing render "$work/none.png" -o @/a.png
run e-notimage animate -q "$work/bad.png" -o @/a.gif
run e-model render "$sample" --model "$work/none.ftsm" -o @/a.png
run e-model-car caricature "$sample" --exaggerate 2 --points "$work/bad.pts" -o @/a.png
run e-points render "$sample" --points "$work/bad.pts" -o @/a.png
run e-timeline animate -q "$sample" --timeline "$work/bad.json" -o @/a.gif
run e-outdir animate -q "$sample" --duration 0.2 --fps 10 --size 64 -o "$work/none/x.gif"
run e-face caricature "$sample" --face 3 -o @/a.png
# a batch over several photos
set -- $photos
if [ $# -ge 3 ]; then
  run batch animate -q "$1" "$2" "$3" --duration 0.5 --fps 10 --size 200 -o @/out/
fi

bad=0
files=0
cd "$work/old"
for f in $(find . -type f | sort); do
  files=$((files + 1))
  case "$f" in
    */.stderr) # messages may name the run's folder; compare with it removed
      a=$(sed "s|$work/old|@|g" "$work/old/$f")
      b=$(sed "s|$work/new|@|g" "$work/new/$f" 2>/dev/null || echo MISSING)
      # timings in the batch summary ("in 1.2s") differ from run to run
      a=$(printf %s "$a" | sed 's/ in [0-9.]*s$//')
      b=$(printf %s "$b" | sed 's/ in [0-9.]*s$//')
      [ "$a" = "$b" ] || { echo "DIFF $f"; bad=$((bad + 1)); } ;;
    *)
      cmp -s "$work/old/$f" "$work/new/$f" || { echo "DIFF $f"; bad=$((bad + 1)); } ;;
  esac
done
extra=$(cd "$work/new" && find . -type f | sort | while read -r f; do [ -e "$work/old/$f" ] || echo "$f"; done)
[ -z "$extra" ] || { echo "only in the new run:"; echo "$extra"; bad=$((bad + 1)); }
if [ "$bad" -ne 0 ]; then
  echo "check-byte-identical: $bad difference(s) over $n commands" >&2
  exit 1
fi
# commands on the sample that must succeed: when they fail in both runs
# alike (a binary copied away from its data folder: set FACETOON_DATA_DIR),
# "identical" would prove nothing
for r in demo-gif r1-toon r1-photo l1 d1; do
  for which in old new; do
    if [ "$(cat "$work/$which/$r/.rc")" != 0 ]; then
      echo "check-byte-identical: '$r' failed with the $which binary: $(head -n 1 "$work/$which/$r/.stderr")" >&2
      exit 1
    fi
  done
done
ok=$(cat "$work"/old/*/.rc | grep -c '^0$' || true)
echo "check-byte-identical: ok ($n commands, $ok of them succeeded; $files files identical)"
