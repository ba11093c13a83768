#!/bin/sh
# camera.sh [SECONDS] : `facetoon drive --camera` in real time against the
# tests' fake V4L2 webcam (tests/fakecam/fakecam.c, LD_PRELOAD), then the
# frames the camera sent, the frames it dropped because drive had not given
# a buffer back in time, the output's frame count and drive's CPU time.
# B=BUILD (default build; run its tests/test_cli_camera once first: it writes
# the camera's frames, a 320x240 YUYV loop of a driver made with animate),
# FPS=N the camera's rate (default 30), SIZE=N and STYLE=S drive's --size and
# --style (default 512, toon), OUT=FILE (default /tmp/camera_bench.mp4).
set -eu
B=${B:-build}; FPS=${FPS:-30}; SIZE=${SIZE:-512}; STYLE=${STYLE:-toon}
OUT=${OUT:-/tmp/camera_bench.mp4}; SECS=${1:-10}
T=$B/tests/tmp_test_cli_camera
[ -s "$T/camera.yuyv" ] || { echo "run $B/tests/test_cli_camera first" >&2; exit 1; }
LOG=$(mktemp); ERR=$(mktemp)
rm -f "$OUT"
LD_PRELOAD=$B/tests/ft_fakecam.so FT_FAKECAM_PATH=$T/video0 FT_FAKECAM_FRAMES=$T/camera.yuyv \
  FT_FAKECAM_SIZE=320x240 FT_FAKECAM_FPS=$FPS FT_FAKECAM_LOG=$LOG \
  "$B/facetoon" drive data/astronaut.png --camera "$T/video0" --size "$SIZE" --style "$STYLE" \
  -o "$OUT" 2>"$ERR" &
pid=$!
sleep "$SECS"
kill -INT $pid
wait $pid || { cat "$ERR" >&2; exit 1; }
# the waited child's CPU time: this shell's cutime + cstime
cpu=$(awk -v hz="$(getconf CLK_TCK)" '{ printf "%.2f", ($16 + $17) / hz }' /proc/$$/stat)
echo "camera ${FPS} fps, ${SECS} s: sent $(grep -c '^dqbuf seq' "$LOG" || true)," \
  "dropped $(grep -c '^drop' "$LOG" || true); drive CPU ${cpu} s;" \
  "$(tail -n 1 "$ERR" | sed 's/^facetoon: drive: //')"
rm -f "$LOG" "$ERR"
