#!/usr/bin/env python3
"""Loads every *.xml in a folder with current MuJoCo (PyPI `mujoco`) and steps it 1 s.

Used by tests/mjcf.rs to check that modevo's MJCF stays in the attribute subset that both
MuJoCo 2.2 and current MuJoCo accept. Exit 1 naming the file and MuJoCo's message on the
first failure.
"""
import pathlib
import sys

import mujoco

folder = pathlib.Path(sys.argv[1])
files = sorted(folder.glob("*.xml"))
for f in files:
    try:
        m = mujoco.MjModel.from_xml_path(str(f))
        d = mujoco.MjData(m)
        for _ in range(int(1.0 / m.opt.timestep)):
            mujoco.mj_step(m, d)
    except Exception as e:  # noqa: BLE001 - report whatever MuJoCo raised
        print(f"{f}: {e}", file=sys.stderr)
        sys.exit(1)
print(f"{len(files)} models loaded and stepped in MuJoCo {mujoco.__version__}")
