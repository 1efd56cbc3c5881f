"""Shared fixtures: the repository, the CLI binary the package is compared with, small configs."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]

# A run small enough for a test: 4 robots of at most 4 modules, 2 generations.
TINY = """
[experiment]
name = "tiny"
seed = 7
runs = 1
population = 4
generations = 2

[development]
max_modules = 4
"""


def modevo_bin() -> pathlib.Path:
    """The CLI built from the same tree: $MODEVO_BIN, else the release build."""
    if os.environ.get("MODEVO_BIN"):
        return pathlib.Path(os.environ["MODEVO_BIN"])
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "release" / "modevo"


@pytest.fixture(scope="session")
def cli():
    """Runs the CLI; returns the CompletedProcess (text)."""
    exe = modevo_bin()
    if not exe.exists():
        pytest.fail(f"{exe} does not exist: build it first (`cargo build --release`) or set MODEVO_BIN")

    def run(*args, check=True):
        p = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, cwd=ROOT)
        if check and p.returncode != 0:
            raise AssertionError(f"modevo {' '.join(map(str, args))} failed ({p.returncode}):\n{p.stderr}")
        return p

    return run


@pytest.fixture(scope="session")
def quick_config_path():
    return ROOT / "configs" / "quick.toml"


@pytest.fixture()
def tiny_config_path(tmp_path):
    p = tmp_path / "tiny.toml"
    p.write_text(TINY)
    return p


def cli_json(cli, *args):
    return json.loads(cli(*args).stdout)
