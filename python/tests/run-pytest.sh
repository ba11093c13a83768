#!/bin/sh
# ctest's python_pytest (see python/CMakeLists.txt): make the venv once,
# pip-install the package from a copy of python/ (so that no build files land
# in the source tree), run pytest. Exit 77 = skipped, with the reason.
set -eu
py=${FT_PYTHON:-/usr/bin/python3}
if ! "$py" -c 'import importlib.util as u, sys; sys.exit(not all(u.find_spec(m) for m in ("cffi", "numpy", "pytest", "venv", "pip", "setuptools", "wheel")))' 2>/dev/null; then
  echo "SKIP: $py lacks cffi / numpy / pytest / venv / pip / setuptools / wheel" \
       "(scripts/setup.sh installs python3-cffi python3-numpy python3-pytest" \
       "python3-venv python3-pip python3-setuptools python3-wheel)"
  exit 77
fi
if [ "${FT_PY_PRELOAD:-}" = none ]; then
  echo "SKIP: sanitizer build, but the compiler has no shared libasan.so / libtsan.so to preload" \
       "into the (uninstrumented) interpreter"
  exit 77
fi
work=$FT_PY_WORK
venv=$work/venv
if [ ! -x "$venv/bin/python" ]; then
  rm -rf "$venv"
  # Without its own pip (ensurepip takes ~13 s): Debian's python3-pip, seen
  # through --system-site-packages, installs into the venv all the same.
  "$py" -m venv --system-site-packages --without-pip "$venv"
fi
rm -rf "$work/src"
mkdir -p "$work/src"
cp -R "$FT_PY_SRC/pyproject.toml" "$FT_PY_SRC/README.md" "$FT_PY_SRC/facetoon" "$work/src/"
# The README's install command (dependencies from Debian's packages).
"$venv/bin/python" -m pip install -q --no-build-isolation --no-index \
  --disable-pip-version-check --no-cache-dir "$work/src"
cd "$work"     # not the source folder: the installed package is what is tested
if [ -n "${FT_PY_PRELOAD:-}" ]; then
  export LD_PRELOAD="$FT_PY_PRELOAD"
  export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
  echo "sanitizer build: LD_PRELOAD=$LD_PRELOAD ASAN_OPTIONS=$ASAN_OPTIONS"
fi
exec "$venv/bin/python" -m pytest -q -p no:cacheprovider "$FT_PY_SRC/tests"
