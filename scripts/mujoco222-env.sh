#!/usr/bin/env bash
# Creates the virtual environment .venv-mujoco222 (or $MODEVO_MUJOCO222_VENV) with the
# Python package of MuJoCo 2.2.2 — the engine version modevo links — and numpy, for the
# test that runs the reference driver python/modevo_drive.py on it and compares it with
# `modevo eval --json` bit for bit (tests/export.rs, docs/export.md "Engine versions").
# PyPI has MuJoCo 2.2.2 only for CPython 3.7–3.10: this uses the first such interpreter it
# finds ($MODEVO_MUJOCO222_BASE, python3.10 … python3.8 on PATH, or pyenv's). Without one
# it says so and exits 0: the test then checks the driver on current MuJoCo only.
# Called by scripts/install-deps.sh; idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${MODEVO_MUJOCO222_VENV:-.venv-mujoco222}

if [ -x "$VENV/bin/python" ] && "$VENV/bin/python" -c \
  "import mujoco, numpy, sys; sys.exit(mujoco.__version__ != '2.2.2')" >/dev/null 2>&1; then
  exit 0
fi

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
if [ -z "$base" ]; then
  echo "mujoco222-env: no CPython 3.8-3.10 found: MuJoCo 2.2.2's Python package cannot be" \
    "installed here, so the driver is checked on current MuJoCo only (docs/export.md)."
  exit 0
fi
echo "mujoco222-env: creating $VENV with $base (MuJoCo 2.2.2, numpy)"
rm -rf "$VENV"
"$base" -m venv "$VENV"
if ! "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
  "mujoco==2.2.2" "numpy<2"; then
  echo "mujoco222-env: could not install mujoco==2.2.2 into $VENV: the driver is checked on" \
    "current MuJoCo only." >&2
  rm -rf "$VENV"
fi
exit 0
