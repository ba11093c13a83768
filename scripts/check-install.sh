#!/bin/sh
# Installs a build into a temporary prefix and builds examples/load_and_save.c
# and examples/photo_to_gif.c against it through pkg-config, linked to the
# shared library (SONAME check); photo_to_gif's GIF of the sample is decoded
# with giflib.
# Usage: scripts/check-install.sh BUILD_DIR
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$top/build}
prefix=$(mktemp -d)
trap '[ -n "${KEEP:-}" ] || rm -rf "$prefix"' EXIT
cmake --install "$build" --prefix "$prefix" >/dev/null
pc=$(find "$prefix" -name facetoon.pc | head -n 1)
[ -n "$pc" ] || { echo "check-install: facetoon.pc not installed" >&2; exit 1; }
# the .pc records the configured prefix; point pkg-config at the temporary one
pkgc() { PKG_CONFIG_PATH=$(dirname "$pc") pkg-config --define-variable=prefix="$prefix" "$@" facetoon; }
pkgc --exists
lib=$(find "$prefix" -name 'libfacetoon.so.*.*' | head -n 1)
soname=$(objdump -p "$lib" | awk '/SONAME/ {print $2}')
[ "$soname" = "libfacetoon.so.2" ] || { echo "check-install: SONAME is '$soname'" >&2; exit 1; }
libdir=$(dirname "$lib")
# shellcheck disable=SC2046
cc -std=c11 -Wall -Werror -o "$prefix/example" "$top/examples/load_and_save.c" \
  $(pkgc --cflags) $(pkgc --libs)
LD_LIBRARY_PATH="$libdir" "$prefix/example" "$top/data/astronaut.png" "$prefix/out.png"
# the pipeline example: a looping GIF of the sample's face, decoded with giflib
cc -std=c11 -Wall -Werror -o "$prefix/photo_to_gif" "$top/examples/photo_to_gif.c" \
  $(pkgc --cflags) $(pkgc --libs)
LD_LIBRARY_PATH="$libdir" "$prefix/photo_to_gif" "$top/data/astronaut.png" "$prefix/out.gif"
cat >"$prefix/gifcheck.c" <<'EOC'
#include <gif_lib.h>
#include <stdio.h>
int main(int argc, char **argv)
{
    int err = 0;
    GifFileType *g = DGifOpenFileName(argv[1], &err);
    if (!g || DGifSlurp(g) != GIF_OK) { fprintf(stderr, "not a GIF: %s\n", argv[1]); return 1; }
    printf("%dx%d %d frames\n", g->SWidth, g->SHeight, g->ImageCount);
    return g->ImageCount >= 2 && g->SWidth > 0 && g->SWidth <= 256 && g->SHeight <= 256 ? 0 : 1;
}
EOC
cc -o "$prefix/gifcheck" "$prefix/gifcheck.c" -lgif
gifinfo=$("$prefix/gifcheck" "$prefix/out.gif") ||
  { echo "check-install: photo_to_gif wrote no animated GIF ($gifinfo)" >&2; exit 1; }
[ -x "$prefix/bin/facetoon" ] || { echo "check-install: facetoon not installed" >&2; exit 1; }
"$prefix/bin/facetoon" --version >/dev/null

# The installed library and tool find their model and video module in the
# install tree, wherever its prefix is, and open no file of the source or
# build tree (strace shows every path they try).
model="$prefix/${FT_DATADIR_REL:-share}/facetoon/models/shape68.ftsm"
[ -f "$model" ] || model=$(find "$prefix" -name shape68.ftsm | head -n 1)
[ -n "$model" ] || { echo "check-install: shape68.ftsm not installed" >&2; exit 1; }
cat >"$prefix/where.c" <<'EOC'
#include <stdio.h>
#include <facetoon/facetoon.h>
int main(void)
{
    const char *p = ft_shape_default_model_path();
    puts(p ? p : "(none)");
    return p ? 0 : 1;
}
EOC
# shellcheck disable=SC2046
cc -std=c11 -Wall -Werror -o "$prefix/where" "$prefix/where.c" $(pkgc --cflags) $(pkgc --libs)
got=$(env -u FACETOON_DATA_DIR LD_LIBRARY_PATH="$libdir" "$prefix/where")
[ "$(realpath "$got")" = "$(realpath "$model")" ] ||
  { echo "check-install: the installed library's model is '$got', not $model" >&2; exit 1; }
cp "$top/data/astronaut.png" "$prefix/face.png"
if command -v strace >/dev/null 2>&1; then
  (cd "$prefix" && env -u FACETOON_DATA_DIR -u FT_AV_MODULE \
    strace -f -qq -e trace=open,openat,access,stat,newfstatat,execve -o "$prefix/trace" \
    "$prefix/bin/facetoon" landmarks face.png >/dev/null)
  (cd "$prefix" && env -u FACETOON_DATA_DIR -u FT_AV_MODULE -u FT_CAIRO_MODULE \
    strace -f -qq -e trace=open,openat,access,stat,newfstatat,execve -o "$prefix/trace2" \
    "$prefix/bin/facetoon" animate face.png -o out.mp4 --duration 0.2 --size 64 -q)
  grep -q "open.*$(realpath "$model")\".*= [0-9]" "$prefix/trace" ||
    { echo "check-install: the installed facetoon did not open $model" >&2; exit 1; }
  grep -q "open.*$prefix/.*facetoon-av.so\".*= [0-9]" "$prefix/trace2" ||
    { echo "check-install: the installed facetoon did not load its video module" >&2; exit 1; }
  grep -q "open.*$prefix/.*facetoon-cairo.so\".*= [0-9]" "$prefix/trace2" ||
    { echo "check-install: the installed facetoon did not load its Cairo module" >&2; exit 1; }
  ftc=$(find "$prefix" -name lbpcascade_frontalface_improved.ftc | head -n 1)
  if [ -n "$ftc" ]; then
    grep -q "open.*$prefix/.*cascades/lbpcascade_frontalface_improved.ftc\".*= [0-9]" "$prefix/trace" ||
      { echo "check-install: the installed facetoon did not read its compiled cascade" >&2; exit 1; }
  fi
  if grep -F "$top/" "$prefix/trace" "$prefix/trace2"; then
    echo "check-install: the installed facetoon looked into the source or build tree (above)" >&2
    exit 1
  fi
  where="model, compiled cascades, video and Cairo modules and no source-tree access (strace)"
else
  "$prefix/bin/facetoon" landmarks "$prefix/face.png" >/dev/null
  where="model (no strace: source-tree access not checked)"
fi
echo "check-install: ok ($soname, facetoon.pc, headers, facetoon, photo_to_gif: $gifinfo, installed $where)"
