#!/usr/bin/env bash
# Creates the virtual environment .venv (or $MODEVO_VENV) if missing, installs what the
# Python package's build, tests and examples need into it (never system-wide), and builds
# and installs the package `modevo` (python/, PyO3 + maturin) into it, in release mode.
# Called by `make python` and `make test`; idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${MODEVO_VENV:-.venv}
PY=${PYTHON:-python3}

if [ ! -x "$VENV/bin/python" ]; then
  if ! "$PY" -c "import ensurepip, venv" >/dev/null 2>&1; then
    # Debian splits venv/ensurepip into python3-venv.
    SUDO=""; [ "$(id -u)" -ne 0 ] && command -v sudo >/dev/null 2>&1 && SUDO=sudo
    echo "python-env: installing python3-venv"
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -qq
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends python3-venv
  fi
  echo "python-env: creating $VENV"
  "$PY" -m venv "$VENV"
fi

# What the package needs (numpy) and what its tests and examples use.
if ! "$VENV/bin/python" -c "import maturin, pytest, numpy, pandas, matplotlib, pymoo, gymnasium, scipy" >/dev/null 2>&1; then
  echo "python-env: installing maturin, pytest, numpy, pandas, matplotlib, pymoo, gymnasium, scipy into $VENV"
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
    "maturin>=1.5,<2" pytest numpy pandas matplotlib "pymoo>=0.6" "gymnasium>=1.0" "scipy>=1.11"
fi

# The current MuJoCo's wheel is the system python3's (scripts/install-deps.sh), and
# crates/mujoco4/build.rs finds it through `python3`; the build below puts the venv's
# python3 first on PATH. So that binding is built first, on this PATH (a no-op when
# `cargo build` already did), and the extension's build reuses it.
"${CARGO:-cargo}" build --release --quiet -p modevo-mujoco4

# Build the extension with the workspace's cargo and target folder (the core is shared with
# `cargo build --release`), and install it into the venv (editable: python/modevo/ is used
# in place).
VIRTUAL_ENV="$(cd "$VENV" && pwd)" PATH="$(cd "$VENV" && pwd)/bin:$PATH" \
  "$VENV/bin/maturin" develop --release --quiet -m python/Cargo.toml
echo "python-env: modevo installed in $VENV ($("$VENV/bin/python" -c 'import modevo; print(modevo.__version__)'))"
