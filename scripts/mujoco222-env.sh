#!/usr/bin/env bash
# Creates the virtual environment .venv-mujoco222 (or $MODEVO_MUJOCO222_VENV) with the
# Python package of MuJoCo 2.2.2 — the engine version modevo links — and numpy, for the
# tests that run the reference driver python/modevo_drive.py on it and compare it with
# `modevo eval --json` bit for bit (tests/export.rs, tests/terrain.rs; docs/export.md
# "Engine versions").
# PyPI has MuJoCo 2.2.2 wheels only for CPython 3.7–3.10. With such an interpreter
# ($MODEVO_MUJOCO222_BASE, python3.10 … python3.8 on PATH, or pyenv's) this installs the
# wheel. Without one (Debian 12 has Python 3.11) it builds the package from its PyPI source
# against Debian's libmujoco-dev 2.2.2 (the library modevo links) on python3, installing
# the Debian build packages it needs. If neither works it exits 1: those tests fail
# without it, they never skip.
# Called by scripts/install-deps.sh; idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${MODEVO_MUJOCO222_VENV:-.venv-mujoco222}

ready() {
  [ -x "$VENV/bin/python" ] && "$VENV/bin/python" -c \
    "import mujoco, numpy, sys; sys.exit(mujoco.__version__ != '2.2.2')" >/dev/null 2>&1
}
ready && exit 0

fail() {
  echo "mujoco222-env: $*" >&2
  echo "mujoco222-env: MuJoCo 2.2.2's Python package is not installed; tests/export.rs and" \
    "tests/terrain.rs fail without it (or set MODEVO_MUJOCO222_PYTHON to a Python that has it)." >&2
  exit 1
}

# 1. The wheel, on a CPython 3.8–3.10.
base=${MODEVO_MUJOCO222_BASE:-}
if [ -z "$base" ]; then
  candidates=(python3.10 python3.9 python3.8)
  root=$(pyenv root 2>/dev/null || echo "$HOME/.pyenv")
  for v in 3.10 3.9 3.8; do
    for p in "$root"/versions/"$v".*/bin/python; do
      [ -x "$p" ] && candidates+=("$p")
    done
  done
  for c in "${candidates[@]}"; do
    if command -v "$c" >/dev/null 2>&1 && "$c" -c "import venv" >/dev/null 2>&1; then
      base=$c
      break
    fi
  done
fi
if [ -n "$base" ]; then
  echo "mujoco222-env: creating $VENV with $base (MuJoCo 2.2.2 wheel, numpy)"
  rm -rf "$VENV"
  "$base" -m venv "$VENV"
  if "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
    "mujoco==2.2.2" "numpy<2" && ready; then
    exit 0
  fi
  echo "mujoco222-env: the mujoco==2.2.2 wheel did not install on $base; building it instead" >&2
fi

# 2. The source of mujoco==2.2.2 (PyPI), built on python3 against Debian's libmujoco 2.2.2.
SUDO=""
if [ "$(id -u)" -ne 0 ] && command -v sudo >/dev/null 2>&1; then SUDO=sudo; fi
BUILD_PACKAGES=(cmake g++ libabsl-dev libeigen3-dev pybind11-dev python3-dev python3-venv libmujoco-dev)
if command -v dpkg-query >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1; then
  missing=()
  for p in "${BUILD_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    if [ "$(id -u)" -ne 0 ] && [ -z "$SUDO" ]; then
      fail "need root to install ${missing[*]} (to build mujoco==2.2.2), and sudo is not available"
    fi
    echo "mujoco222-env: installing ${missing[*]} (to build mujoco==2.2.2)"
    { $SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -qq &&
      $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"; } ||
      fail "could not install ${missing[*]} (to build mujoco==2.2.2)"
  fi
else
  echo "mujoco222-env: not Debian: building with the ${BUILD_PACKAGES[*]} already here" >&2
fi
PY=${PYTHON:-python3}
lib=""
for d in ${MUJOCO_LIB_DIR:-} /usr/lib/*-linux-gnu /usr/lib /usr/local/lib; do
  if [ -n "$d" ] && [ -e "$d/libmujoco.so.2.2.2" ]; then lib="$d/libmujoco.so.2.2.2"; break; fi
done
inc=""
for d in ${MUJOCO_INCLUDE_DIR:-} /usr/include /usr/local/include; do
  if [ -n "$d" ] && [ -e "$d/mujoco/mujoco.h" ]; then inc="$d/mujoco"; break; fi
done
[ -n "$lib" ] && [ -n "$inc" ] || fail "no MuJoCo 2.2.2 library and headers (libmujoco.so.2.2.2, mujoco/mujoco.h) to build against"

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/mujoco/include" "$work/mujoco/lib"
cp -r "$inc" "$work/mujoco/include/"
cp -L "$lib" "$work/mujoco/lib/"
# The build fetches abseil, Eigen and pybind11 from their repositories unless their CMake
# targets exist: this defines them from Debian's packages before the project starts.
cat > "$work/deps.cmake" <<'EOF'
cmake_policy(SET CMP0057 NEW)
find_package(Python3 COMPONENTS Interpreter Development REQUIRED)
set(PYBIND11_FINDPYTHON ON)
find_package(absl REQUIRED)
find_package(Eigen3 REQUIRED)
find_package(pybind11 REQUIRED)
EOF
echo "mujoco222-env: creating $VENV with $PY, building mujoco==2.2.2 against $lib (several minutes)"
rm -rf "$VENV"
"$PY" -m venv "$VENV" || fail "$PY cannot make the virtual environment $VENV"
"$VENV/bin/python" -m pip download --quiet --disable-pip-version-check --no-deps \
  --no-binary :all: "mujoco==2.2.2" -d "$work" || fail "could not download the source of mujoco==2.2.2"
tar -xzf "$work"/mujoco-2.2.2.tar.gz -C "$work"
# Debian's abseil has its own string_view type (not std::string_view): look names up as
# std::string.
sed -i 's/name_to_id_\.field\.find(name)/name_to_id_.field.find(std::string(name))/' \
  "$work/mujoco-2.2.2/mujoco/indexers.cc"
if ! MUJOCO_PATH="$work/mujoco" \
  MUJOCO_CMAKE_ARGS="-DCMAKE_PROJECT_INCLUDE=$work/deps.cmake -DCMAKE_INTERPROCEDURAL_OPTIMIZATION:BOOL=OFF" \
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
  "$work/mujoco-2.2.2" "numpy<2"; then
  rm -rf "$VENV"
  fail "building mujoco==2.2.2 on $PY failed (see pip's output above)"
fi
ready || { rm -rf "$VENV"; fail "$VENV was built but does not import mujoco 2.2.2 and numpy"; }
echo "mujoco222-env: $VENV has MuJoCo 2.2.2 (built from source)"
