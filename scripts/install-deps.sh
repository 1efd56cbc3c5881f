#!/usr/bin/env bash
# Installs the Debian packages modevo needs to build, test and run, the Python packages of
# the tests (current MuJoCo; MuJoCo 2.2.2 in .venv-mujoco222), and then checks that every
# tool a test needs is there: it exits 1 naming any that is not (no test skips for one).
# Idempotent: packages already present are left alone and apt is not touched.
set -euo pipefail

PACKAGES=(
  libmujoco-dev      # MuJoCo 2.2 headers + libmujoco.so (the physics engine)
  libmujoco-samples  # mujoco-testspeed / mujoco-testxml (benchmark baseline, MJCF checks)
  libclang-dev       # libclang for bindgen in build.rs
  libosmesa6-dev     # software OpenGL for headless rendering (`render` feature, modevo render)
  pkg-config
  fonts-dejavu-core  # DejaVu Sans, the text of the report plots (modevo report / replay)
  chromium           # headless browser of tests/browser.rs (the index.html / modevo view pages)
  xvfb               # a display for tests/live_view.rs (modevo_drive.py --view in mujoco.viewer)
  x11-apps           # xwd: that test's screenshot
  python3            # the reference driver and scripts (tests/export.rs, mjcf.rs, cli.rs, ...)
  python3-pip        # to install the Python packages below
  python3-venv       # .venv (make test-python) and .venv-mujoco222
)

if ! command -v dpkg-query >/dev/null 2>&1 || ! command -v apt-get >/dev/null 2>&1; then
  echo "install-deps: this is not a Debian-based system (no dpkg/apt-get)." >&2
  echo "install-deps: install by hand: ${PACKAGES[*]} (MuJoCo 2.2.x headers and library, libclang)," >&2
  echo "install-deps: then point MUJOCO_INCLUDE_DIR / MUJOCO_LIB_DIR at MuJoCo if it is not in /usr." >&2
  exit 1
fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

SUDO=""
if [ "$(id -u)" -ne 0 ] && command -v sudo >/dev/null 2>&1; then
  SUDO="sudo"
fi
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all Debian packages present."
else
  if [ "$(id -u)" -ne 0 ] && [ -z "$SUDO" ]; then
    echo "install-deps: need root to install: ${missing[*]} (and sudo is not available)." >&2
    exit 1
  fi
  echo "install-deps: installing ${missing[*]}"
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# Current MuJoCo (PyPI `mujoco`, the version crates/mujoco4/MUJOCO_VERSION pins) and numpy:
# the engine `mujoco-4` loads the wheel's libmujoco (crates/mujoco4 builds against its
# headers), and the tests load and drive exported robots in it (tests/mjcf.rs,
# tests/export.rs, python/modevo_drive.py).
MUJOCO_PIN=$(tr -d '[:space:]' < "$(dirname "$0")/../crates/mujoco4/MUJOCO_VERSION")
if ! python3 -c "import mujoco, numpy, sys; sys.exit(mujoco.__version__ != '$MUJOCO_PIN')" >/dev/null 2>&1; then
  echo "install-deps: installing the Python packages mujoco==$MUJOCO_PIN and numpy (the current MuJoCo)"
  if ! python3 -m pip --version >/dev/null 2>&1; then
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends python3-pip
  fi
  python3 -m pip install --quiet "mujoco==$MUJOCO_PIN" numpy 2>/dev/null \
    || python3 -m pip install --quiet --break-system-packages "mujoco==$MUJOCO_PIN" numpy
fi

# MuJoCo 2.2.2's Python package (the engine modevo links) in .venv-mujoco222, for the tests
# that check the reference driver bit for bit (tests/export.rs, tests/terrain.rs): a wheel
# on CPython 3.8-3.10, else built from source; exits 1 if it cannot.
bash "$(dirname "$0")/mujoco222-env.sh"

# Every tool a test needs, checked: a test fails (never skips) without its tool, so say now.
absent=()
command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 \
  || command -v google-chrome >/dev/null 2>&1 || absent+=("chromium (tests/browser.rs)")
command -v Xvfb >/dev/null 2>&1 || absent+=("Xvfb, Debian's xvfb (tests/live_view.rs)")
command -v xwd >/dev/null 2>&1 || absent+=("xwd, Debian's x11-apps (tests/live_view.rs)")
command -v mujoco-testspeed >/dev/null 2>&1 || absent+=("mujoco-testspeed, Debian's libmujoco-samples (tests/cli.rs)")
python3 -c "import mujoco.viewer, numpy, sys; sys.exit(mujoco.__version__ != '$MUJOCO_PIN')" >/dev/null 2>&1 \
  || absent+=("Python's mujoco==$MUJOCO_PIN (with mujoco.viewer) and numpy on python3 (the mujoco-4 engine; tests/export.rs, mjcf.rs, live_view.rs, ...)")
(cd "$(dirname "$0")/.." && "${MODEVO_MUJOCO222_VENV:-.venv-mujoco222}/bin/python" -c \
  "import mujoco, numpy, sys; sys.exit(mujoco.__version__ != '2.2.2')") >/dev/null 2>&1 \
  || absent+=("MuJoCo 2.2.2's Python package in ${MODEVO_MUJOCO222_VENV:-.venv-mujoco222} (tests/export.rs, tests/terrain.rs)")
if [ ${#absent[@]} -gt 0 ]; then
  for a in "${absent[@]}"; do echo "install-deps: still missing: $a" >&2; done
  exit 1
fi

if ! command -v cargo >/dev/null 2>&1; then
  echo "install-deps: cargo is not on PATH; install Rust (https://rustup.rs) and re-run." >&2
  exit 1
fi
