#!/usr/bin/env python3
"""Reference driver for robots exported by modevo (`modevo export`): the executable form of
docs/export.md (format 3; it reads format 2 too). Depends only on the Python packages `mujoco`
and `numpy` (current MuJoCo, or MuJoCo 2.2.2, where its results are modevo's bit for bit).

    python3 python/modevo_drive.py EXPORT_DIR [--settle-time S] [--duration S]
                                              [--trajectory OUT.csv]
    python3 python/modevo_drive.py EXPORT_DIR --view [--fail J] [--speed X]

EXPORT_DIR holds `robot.xml` and `controller.json`. The driver runs the protocol of
docs/export.md: reset, the passive settle, a snapshot, the intact run and every damaged run
listed in `controller.json` (`protocol.failures`; the paper's single passive failures when
the file has no protocol), each from that snapshot — once per replicate of a robust
evaluation (`protocol.replicates`, each replicate's runs starting with its
`protocol.replicate_joint_speeds` added to the joint speeds), dis and rem aggregated over
them (`protocol.aggregate`) — then prints one JSON object with the keys of
`modevo eval --json` (format 2: format, dis, rem, stable, note, start, intact_final,
direction, target, modules, joints, failures, aggregate, nominal, replicates and spread
when there are several, wall_time_s, engine) plus `driver` (MuJoCo version and when modules
first touched each other in the settle and the nominal runs, the point after which MuJoCo
versions other than 2.2.2 diverge from modevo). `--trajectory` writes the nominal runs'
centre-of-mass paths in the CSV format of `modevo eval --trajectory`.

Every arithmetic step below is written in the order modevo's Rust code performs it (plain
Python floats, math.tanh / math.sin, sums left to right), so on the MuJoCo that modevo links
(2.2.2) the results are bit-identical to modevo's; where this file and docs/export.md
disagree, one of them is a bug.
"""

import argparse
import copy
import json
import math
import os
import struct
import sys
import time

import mujoco
import numpy as np

FORMAT_VERSION = 3
READS_FORMATS = (2, 3)  # format 2: no robust evaluation (one replicate)
EVAL_JSON_FORMAT = 2  # the shape of `modevo eval --json` this prints
SANE_EXTENT = 100.0  # a centre of mass beyond this (m) is a blow-up
UNSTABLE_REM = 1e9  # rem of a robot whose simulation blew up
MIN_DIRECTION_DISTANCE = 1e-9  # below this intact distance the direction is +x
TOUCH_THRESHOLD = 1e-9  # N: touch reads 1 above this normal force
PI = math.pi

# The paper's protocol, used when controller.json carries none (`"protocol": null`).
PAPER_PROTOCOL = {
    "settle_time": 2.0,
    "duration": 10.0,
    "target_distance": 1.0,
    "penalty_below": 0.2,
    "penalty_factor": 1.5,
    "weak_factor": 0.5,
    "max_com_drop": None,
}

CHANNELS = (
    "none", "joint_angle", "joint_speed", "joint_torque",
    "gravity_x", "gravity_y", "gravity_z",
    "lin_vel_x", "lin_vel_y", "lin_vel_z",
    "ang_vel_x", "ang_vel_y", "ang_vel_z",
    "touch",
)


def rust_round(x):
    """Rust's f64::round for x >= 0: half away from zero (Python's round() is half-even)."""
    r = math.floor(x)
    return int(r + 1 if x - r >= 0.5 else r)


def clamp1(x):
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


def mlp_forward(mlp, x):
    """Every layer: out_k = tanh(b_k + sum_i w_ki x_i), the sum from the bias, i ascending."""
    for layer in mlp:
        n_in, weights, biases = layer
        out = []
        for k, b in enumerate(biases):
            s = b
            row = weights[k * n_in:(k + 1) * n_in]
            for w, xi in zip(row, x):
                s = s + w * xi
            out.append(math.tanh(s))
        x = out
    return x


def parse_mlp(m):
    return [(layer["inputs"], [float(w) for w in layer["weights"]],
             [float(b) for b in layer["biases"]]) for layer in m["layers"]]


def gravity_in_frame(w, x, y, z):
    """Unit gravity direction in the body frame from the body's world quaternion: R^T (0,0,-1)."""
    n = max(math.sqrt(w * w + x * x + y * y + z * z), 1e-12)
    w, x, y, z = w / n, x / n, y / n, z / n
    return (-(2.0 * (x * z - w * y)), -(2.0 * (y * z + w * x)), -(1.0 - 2.0 * (x * x + y * y)))


def ground_height(m, x, y):
    """Height (m) of the ground's top surface at (x, y), from the scene's world geoms
    (docs/export.md, "Ground"): the `floor` plane (tilted on a slope, lowered under a
    field), the boxes `step1` … on it, or the `terrain` height field, whose cells split along
    their (-x, -y)-(+x, +y) diagonal; beyond a field's edge, the floor."""
    def geom(name):
        return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)

    def frame(g):
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, m.geom_quat[g])
        return m.geom_pos[g], mat

    p, mat = frame(geom("floor"))
    # The plane through p with upward normal n (the rotation's z column).
    n = (mat[2], mat[5], mat[8])
    h = float(p[2]) - (n[0] * (x - p[0]) + n[1] * (y - p[1])) / n[2]
    k = 1
    while (g := geom(f"step{k}")) >= 0:
        c, mat = frame(g)
        half = m.geom_size[g]
        px, py = x - c[0], y - c[1]
        lx, ly = mat[0] * px + mat[3] * py, mat[1] * px + mat[4] * py
        if abs(lx) <= half[0] and abs(ly) <= half[1]:
            h = max(h, float(c[2] + half[2]))
        k += 1
    g = geom("terrain")
    if g >= 0:
        f = int(m.geom_dataid[g])
        hx, hy, elevation = (float(v) for v in m.hfield_size[f][:3])
        nrow, ncol = int(m.hfield_nrow[f]), int(m.hfield_ncol[f])
        data = m.hfield_data[m.hfield_adr[f]:m.hfield_adr[f] + nrow * ncol]
        z_min = float(m.geom_pos[g][2])
        u = (x + hx) / (2.0 * hx / (ncol - 1))
        v = (y + hy) / (2.0 * hy / (nrow - 1))
        if 0.0 <= u <= ncol - 1 and 0.0 <= v <= nrow - 1:
            c, r = min(math.floor(u), ncol - 2), min(math.floor(v), nrow - 2)
            u, v = u - c, v - r

            def point(r, c):
                return z_min + elevation * float(data[r * ncol + c])

            h00, h10 = point(r, c), point(r, c + 1)
            h01, h11 = point(r + 1, c), point(r + 1, c + 1)
            h = (h00 + v * (h01 - h00) + u * (h11 - h01) if v >= u
                 else h00 + u * (h10 - h00) + v * (h11 - h10))
    return h


class Robot:
    """The model, the controller file and the name → address maps of one export."""

    def __init__(self, folder):
        with open(f"{folder}/controller.json") as f:
            c = json.load(f)
        if c.get("format_version") not in READS_FORMATS:
            raise SystemExit(f"{folder}/controller.json: format_version "
                             f"{c.get('format_version')}, this driver reads "
                             f"{' and '.join(map(str, READS_FORMATS))}")
        self.file = f"{folder}/controller.json"
        self.c = c
        self.m = mujoco.MjModel.from_xml_path(f"{folder}/robot.xml")
        m = self.m
        self.dt = float(m.opt.timestep)
        if self.dt != c["timestep"]:
            raise SystemExit(f"robot.xml timestep {self.dt!r} != controller.json {c['timestep']!r}")
        self.every = c["control_every_steps"]
        self.torque_limit = float(c["torque_limit"])
        self.max_speed = float(c["max_joint_speed"])
        self.lo, self.hi = (float(v) for v in c["freq_range_hz"])
        self.linvel_scale = float(c["normalisation"]["linvel_scale"])
        self.angvel_scale = float(c["normalisation"]["angvel_scale"])
        self.global_mlp = parse_mlp(c["global"])
        mods = c["modules"]
        self.n = len(mods)
        self.parent = [md["parent"] for md in mods]
        self.children = [md["children"] for md in mods]
        self.mlps = [parse_mlp(md["mlp"]) for md in mods]
        self.slots = [[CHANNELS.index(s["channel"]) for s in md["sensor_slots"]] for md in mods]
        # The angle divisor: the exact half range, at least 1e-6 (1 for the root).
        self.range = [1.0 if md["joint_range"] is None else max(float(md["joint_range"]), 1e-6)
                      for md in mods]

        def adr(name):
            return int(m.sensor(name).adr[0])

        self.sens = []
        for i in range(self.n):
            joint = None
            if i > 0:
                joint = (adr(f"m{i}_jpos"), adr(f"m{i}_jvel"), adr(f"m{i}_jtrq"))
            self.sens.append((joint, adr(f"m{i}_quat"), adr(f"m{i}_vel"),
                              adr(f"m{i}_gyro"), adr(f"m{i}_touch")))
        # Joint j is module j+1's hinge, driven by actuator j (`m{j+1}_motor`).
        self.joints = self.n - 1
        self.dof = [int(m.joint(f"m{j + 1}_hinge").dofadr[0]) for j in range(self.joints)]
        for j in range(self.joints):
            # Ids by mj_name2id: MuJoCo 2.2's named views have no `.id`.
            act = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"m{j + 1}_motor")
            hinge = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"m{j + 1}_hinge")
            assert act == j and int(m.actuator_trnid[j][0]) == hinge
        # Every geom on a robot body: a contact between two of them is a self-contact.
        self.robot_geom = np.asarray(m.geom_bodyid) > 0


class Controller:
    """docs/export.md §Controller: state, the control tick, the oscillator, the torque law."""

    def __init__(self, r):
        self.r = r
        n = r.n
        self.comm = [0.0] * n
        self.amplitude = [0.0] * n
        self.phase = [0.0] * n
        self.broadcast = 0.0
        self.gain = 0.0
        self.frequency = r.lo
        self.theta = 0.0

    def channel(self, c, rd, rng):
        r = self.r
        if c == 0:
            return 0.0
        if c == 1:
            return clamp1(rd[0] / rng)
        if c == 2:
            return clamp1(rd[1] / r.max_speed)
        if c == 3:
            return clamp1(rd[2] / r.torque_limit)
        if c <= 6:
            return rd[3][c - 4]
        if c <= 9:
            return clamp1(rd[4][c - 7] / r.linvel_scale)
        if c <= 12:
            return clamp1(rd[5][c - 10] / r.angvel_scale)
        return 1.0 if rd[6] > TOUCH_THRESHOLD else 0.0

    def tick(self, readings):
        r = self.r
        n = r.n
        root = readings[0]
        s = -0.0
        for v in self.comm:
            s += v
        mean_comm = s / max(n, 1)
        gin = [root[3][0], root[3][1], root[3][2]]
        gin += [clamp1(v / r.linvel_scale) for v in root[4]]
        gin += [clamp1(v / r.angvel_scale) for v in root[5]]
        gin.append(mean_comm)
        b, g, f = mlp_forward(r.global_mlp, gin)
        previous_broadcast = self.broadcast
        comm_next = [0.0] * n
        for i in range(n):
            rd = readings[i]
            x = [self.channel(c, rd, r.range[i]) for c in r.slots[i]]
            p = r.parent[i]
            x.append(0.0 if p is None else self.comm[p])
            ch = r.children[i]
            if ch:
                s = -0.0
                for k in ch:
                    s += self.comm[k]
                x.append(s / len(ch))
            else:
                x.append(0.0)
            x.append(previous_broadcast)
            out = mlp_forward(r.mlps[i], x)
            comm_next[i] = out[0]
            self.amplitude[i] = out[1]
            self.phase[i] = out[2]
        self.comm = comm_next
        self.broadcast = b
        self.gain = (g + 1.0) / 2.0
        self.frequency = self.r.lo + (self.r.hi - self.r.lo) * (f + 1.0) / 2.0

    def advance(self, dt):
        self.theta += 2.0 * PI * self.frequency * dt

    def torque(self, m, omega, inv_inertia, dt):
        r = self.r
        a = (self.amplitude[m] + 1.0) / 2.0
        tau = r.torque_limit * self.gain * a * math.sin(self.theta + PI * self.phase[m])
        # Speed-torque curve: torque along the motion shrinks linearly to 0 at max speed.
        if tau * omega > 0.0:
            tau = tau * max(1.0 - abs(omega) / r.max_speed, 0.0)
        tau = -r.torque_limit if tau < -r.torque_limit else (
            r.torque_limit if tau > r.torque_limit else tau)
        # One-step speed cap: no more than what brings the joint alone to max speed.
        if tau == 0.0 or inv_inertia <= 0.0:
            return tau
        sign = 1.0 if tau > 0.0 else -1.0
        headroom = max(r.max_speed - sign * omega, 0.0)
        cap = headroom / (dt * inv_inertia)
        return sign * min(abs(tau), cap)


def read_sensors(r, sensordata, blind):
    """(angle, speed, torque, gravity, linvel, angvel, touch) per module from `sensordata`
    as mj_step left it; a blind module (sensor_loss) and the root's joint read zeros."""
    s = sensordata
    out = []
    for i, (joint, q, v, g, t) in enumerate(r.sens):
        if i in blind:
            out.append((0.0, 0.0, 0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0))
            continue
        a, w, tq = (s[joint[0]], s[joint[1]], s[joint[2]]) if joint else (0.0, 0.0, 0.0)
        out.append((a, w, tq, gravity_in_frame(s[q], s[q + 1], s[q + 2], s[q + 3]),
                    (s[v], s[v + 1], s[v + 2]), (s[g], s[g + 1], s[g + 2]), s[t]))
    return out


def joint_torques(r, ctrl, qvel, inv, scale, out):
    """Every motor's torque for the next step; `qvel` is per joint (rad/s)."""
    for j in range(r.joints):
        k = scale[j]
        if k == 0.0:
            out[j] = 0.0  # a failed (passive) joint: exactly zero torque, never -0.0
        else:
            out[j] = k * ctrl.torque(j + 1, qvel[j], inv[j], r.dt)
    return out


def inverse_inertias(r, d):
    """(M^-1)_jj of every joint from mj_solveM with a unit vector, one joint at a time."""
    nv = r.m.nv
    out = []
    for dof in r.dof:
        y = np.zeros((1, nv))
        y[0, dof] = 1.0
        x = np.zeros((1, nv))
        mujoco.mj_solveM(r.m, d, x, y)
        out.append(max(float(x[0, dof]), 0.0))
    return out


def unstable(d):
    w = d.warning
    bad = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
           mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADCTRL)
    if any(w[k].number > 0 for k in bad):
        return True
    return not all(math.isfinite(c) and abs(c) < SANE_EXTENT for c in d.subtree_com[0].tolist())


def self_contact(r, d):
    if d.ncon == 0:
        return False
    c = d.contact
    if hasattr(c, "geom"):
        g = np.asarray(c.geom)[:d.ncon]
    else:  # MuJoCo 2.2: geom1 and geom2
        g = np.stack([np.asarray(c.geom1), np.asarray(c.geom2)], axis=1)[:d.ncon]
    return bool(r.robot_geom[g].all(axis=1).any())


def settle(r, steps):
    """Reset, forward, zero controls, `steps` passive steps. Returns (data, first self-contact)."""
    m = r.m
    d = mujoco.MjData(m)
    mujoco.mj_resetData(m, d)
    mujoco.mj_forward(m, d)
    d.ctrl[:] = 0.0
    touch = None
    for k in range(steps):
        mujoco.mj_step(m, d)
        if touch is None and self_contact(r, d):
            touch = (k + 1) * r.dt
        if unstable(d):
            raise RuntimeError("unstable while settling")
    return d, touch


def fork(m, snapshot):
    """A full copy of the snapshot's data (mj_copyData)."""
    if hasattr(mujoco, "mj_copyData"):
        d = mujoco.MjData(m)
        mujoco.mj_copyData(d, m, snapshot)
        return d
    return copy.copy(snapshot)  # MuJoCo 2.2's package: mj_copyData into new data


def run(r, snapshot, steps, scale, blind, record, dv=()):
    """One run from the snapshot, its joint speeds changed by `dv` (rad/s per joint; empty:
    none) right after the copy: returns (final com, stable, trajectory, first self-contact)."""
    m = r.m
    d = fork(m, snapshot)
    # The replicate's perturbation: qvel of each hinge dof += dv[j], nothing else (no
    # mj_forward: the first tick reads the snapshot's sensors, the first torque the new qvel).
    for j, v in enumerate(dv):
        d.qvel[r.dof[j]] += v
    ctrl = Controller(r)
    dt = r.dt
    every = r.every
    t0 = d.time
    traj = [(0.0, *d.subtree_com[0].tolist())] if record else None
    touch = None
    readings = inv = None
    torques = [0.0] * r.joints
    for s in range(steps):
        if s % every == 0:
            readings = read_sensors(r, d.sensordata.tolist(), blind)
            inv = inverse_inertias(r, d)
            ctrl.tick(readings)
        qvel = d.qvel.tolist()
        joint_torques(r, ctrl, [qvel[k] for k in r.dof], inv, scale, torques)
        d.ctrl[:] = torques
        mujoco.mj_step(m, d)
        ctrl.advance(dt)
        if touch is None and self_contact(r, d):
            touch = d.time - t0
        if record and (s + 1) % every == 0:
            traj.append((d.time - t0, *d.subtree_com[0].tolist()))
        if unstable(d):
            return d.subtree_com[0].tolist(), False, traj, touch
    return d.subtree_com[0].tolist(), True, traj, touch


def objectives(i, f, ends, p):
    """Eq. 1-3 with the section 3.3 penalty (docs/export.md §Objectives)."""
    dx = f[0] - i[0]
    dy = f[1] - i[1]
    dis = math.sqrt(dx * dx + dy * dy)
    dvec = [dx / dis, dy / dis] if dis > MIN_DIRECTION_DISTANCE else [1.0, 0.0]
    td = p["target_distance"]
    o = [i[0] + td * dvec[0], i[1] + td * dvec[1]]
    fails = []
    for fj in ends:
        a, b = o[0] - fj[0], o[1] - fj[1]
        fails.append({"final": list(fj), "rem": math.sqrt(a * a + b * b),
                      "progress": (fj[0] - i[0]) * dvec[0] + (fj[1] - i[1]) * dvec[1]})
    worst = max((x["rem"] for x in fails), default=td)
    rem = worst * p["penalty_factor"] if dis < p["penalty_below"] else worst
    return dis, rem, dvec, o, fails


def replicate_plan(r, p):
    """(K, aggregate, per replicate the joint-speed change of its runs) from the protocol
    (docs/export.md §Replicates); one nominal replicate for format 2 or no protocol."""
    k = p.get("replicates", 1)
    how = p.get("aggregate", "median")
    speeds = p.get("replicate_joint_speeds", [[]])
    where = f"{r.file}: protocol"
    if not isinstance(k, int) or k < 1:
        raise SystemExit(f"{where}.replicates: {k!r}, expected an integer >= 1")
    if how not in ("median", "worst"):
        raise SystemExit(f"{where}.aggregate: {how!r}, expected \"median\" or \"worst\"")
    if not isinstance(speeds, list) or len(speeds) != k:
        raise SystemExit(f"{where}.replicate_joint_speeds: expected {k} lists (one per "
                         f"replicate), got {speeds!r}")
    for q, dv in enumerate(speeds):
        if not isinstance(dv, list) or len(dv) not in (0, r.joints):
            raise SystemExit(f"{where}.replicate_joint_speeds[{q}]: expected [] or "
                             f"{r.joints} numbers (one per joint), got {dv!r}")
    return k, how, [[float(v) for v in dv] for dv in speeds]


def median(v):
    """modevo's median: sorted ascending, the middle one, or the mean of the middle two."""
    v = sorted(v)
    n = len(v)
    return v[n // 2] if n % 2 == 1 else 0.5 * (v[n // 2 - 1] + v[n // 2])


def worst_failure_progress(e):
    """Smallest forward progress over the failure runs (the intact distance if none)."""
    ps = [f["progress"] for f in e["failures"]]
    return min(ps) if ps else e["dis"]


def aggregate(evals, how):
    """docs/export.md §Replicates: the evaluation of K replicates (evals[0] the nominal)."""
    if len(evals) == 1:
        return dict(evals[0]), None
    summary = [{"dis": e["dis"], "rem": e["rem"], "worst_progress": worst_failure_progress(e),
                "stable": e["stable"]} for e in evals]
    invalid = next((k for k, e in enumerate(evals) if not e["stable"]), None)
    if invalid is not None:
        # An invalid replicate makes the whole evaluation its own (worst values).
        out = dict(evals[invalid])
        out["note"] = f"replicate {invalid}: {out['note']}"
    else:
        dis = [e["dis"] for e in evals]
        rem = [e["rem"] for e in evals]
        out = dict(evals[0])
        if how == "median":
            out["dis"], out["rem"] = median(dis), median(rem)
        else:
            out["dis"], out["rem"] = min(dis), max(rem)
    return out, summary


def spread(v):
    """(max - min) / |median| of the replicates' values; None where not finite."""
    m = abs(median(v))
    x = (max(v) - min(v)) / m if m != 0.0 else (math.nan if max(v) == min(v) else math.inf)
    return x if math.isfinite(x) else None


def evaluate(folder, settle_time=None, duration=None, record=False, tolerance=None):
    t_wall = time.perf_counter()
    r = Robot(folder)
    if tolerance is not None:
        r.m.opt.tolerance = tolerance
    p = dict(r.c["protocol"] or PAPER_PROTOCOL)
    source = "controller.json" if r.c["protocol"] else "paper defaults"
    task = p.get("task", "paper")
    if task != "paper":
        raise SystemExit(f"{r.file}: protocol.task is {task!r}: this driver computes the paper's "
                         "objectives (docs/export.md, \"Objectives\") and would give another "
                         "task's robot the wrong dis and rem")
    failures = (r.c["protocol"] or {}).get("failures") or [
        {"mode": "passive", "joints": [j]} for j in range(r.joints)]
    reps, how, speeds = replicate_plan(r, p)
    settle_steps = p.get("settle_steps") if settle_time is None else None
    run_steps = p.get("run_steps") if duration is None else None
    if settle_steps is None:
        t = p["settle_time"] if settle_time is None else settle_time
        settle_steps = rust_round(t / r.dt)
    if run_steps is None:
        t = p["duration"] if duration is None else duration
        run_steps = rust_round(t / r.dt)
    out = {"format": EVAL_JSON_FORMAT, "engine": f"modevo_drive.py on MuJoCo {mujoco.__version__}",
           "modules": r.n, "joints": r.joints}
    engine = r.c.get("engine") or {}
    driver = {"mujoco_version": mujoco.__version__, "protocol": source,
              "evaluated_on": f"{engine.get('name', 'mujoco')} {engine.get('version', '2.2.2')}",
              "settle_steps": settle_steps, "run_steps": run_steps}
    trajectories = []

    def worst(note, start=(0.0, 0.0)):
        return {"dis": 0.0, "rem": UNSTABLE_REM, "start": list(start), "intact_final": [0.0, 0.0],
                "direction": [1.0, 0.0], "target": [0.0, 0.0], "failures": [], "stable": False,
                "note": note}

    try:
        snap, touch = settle(r, settle_steps)
    except (RuntimeError, mujoco.FatalError) as e:
        driver["first_self_contact"] = {"settle": None, "runs": []}
        # The settle is every replicate's: one invalid evaluation, no replicates.
        return finish(out, [worst(str(e))], reps, how, driver, t_wall), trajectories
    start = snap.subtree_com[0].tolist()
    i = start[:2]

    def drop(a, b):
        """How much lower above the ground under it the centre of mass is at b than at a."""
        return ((a[2] - ground_height(r.m, a[0], a[1]))
                - (b[2] - ground_height(r.m, b[0], b[1])))

    driver["first_self_contact"] = {"settle": touch, "runs": []}
    if r.joints == 0:
        dis, rem, dvec, o, _ = objectives(i, i, [], p)
        e = {"dis": 0.0, "rem": rem, "start": i, "intact_final": i, "direction": dvec,
             "target": o, "failures": [], "stable": True, "note": None}
        return finish(out, [e] * reps, reps, how, driver, t_wall), trajectories
    runs = [("intact", "", [1.0] * r.joints, set())]
    for fl in failures:
        scale, blind = [1.0] * r.joints, set()
        for j in fl["joints"]:
            if fl["mode"] == "passive":
                scale[j] = 0.0
            elif fl["mode"] == "weak":
                scale[j] = float(p["weak_factor"])
            elif fl["mode"] == "sensor_loss":
                blind.add(j + 1)
            else:
                raise SystemExit(f"failure mode {fl['mode']!r} changes the body; this driver "
                                 "runs passive, weak and sensor_loss only (docs/export.md)")
        runs.append((fl["mode"], "+".join(str(j) for j in fl["joints"]), scale, blind))
    evals = []
    for k in range(reps):
        # Replicate k: every run from the same snapshot, started with its speed change;
        # only the nominal replicate's paths and contacts are recorded.
        ends, stable, note = [], True, None
        for name, joints, scale, blind in runs:
            try:
                com, ok, traj, touch = run(r, snap, run_steps, scale, blind,
                                           record and k == 0, speeds[k])
            except mujoco.FatalError as e:
                com, ok, traj, touch = [math.nan] * 3, False, None, None
                note = note or f"{name} {joints} run failed: {e}"
            if not ok:
                stable = False
                note = note or f"{name} {joints} run unstable".replace("  ", " ")
            if k == 0:
                driver["first_self_contact"]["runs"].append(touch)
                if traj is not None:
                    trajectories.append((name, joints, traj))
            ends.append(com)
        f = ends[0][:2]
        dis, rem, dvec, o, fails = objectives(i, f, [e[:2] for e in ends[1:]], p)
        for fo, fl in zip(fails, failures):
            js = list(fl["joints"])
            # A single joint stays a number (as in eval --json format 1); a pair is "a+b".
            fo.update(mode=fl["mode"], joints=js,
                      joint=js[0] if len(js) == 1 else "+".join(map(str, js)))
        invalid = None
        if not stable:
            invalid = note or ""
        elif p.get("max_com_drop") is not None and drop(start, ends[0]) > p["max_com_drop"]:
            invalid = (f"toppled: the centre of mass dropped {drop(start, ends[0]):.3f} m in "
                       f"the intact run (evaluation.max_com_drop = {p['max_com_drop']} m)")
        if invalid is not None:
            evals.append(worst(invalid, i))
        else:
            evals.append({"dis": dis, "rem": rem, "start": i, "intact_final": f,
                          "direction": dvec, "target": o, "failures": fails, "stable": True,
                          "note": note})
    return finish(out, evals, reps, how, driver, t_wall), trajectories


def replay(folder, log_path):
    """Feeds the controller the MuJoCo states of a log and compares its torques bit for bit.

    The log (JSON, written by tests/export.rs from modevo's own run on MuJoCo 2.2.2) holds
    `scale` and `blind` (the damage) and one entry per physics step: `qvel` (per joint) and
    `torques` (what modevo applied), plus `sensordata` and `inv` (per joint (M^-1)_jj) on
    control ticks. This checks the controller of this file against modevo's on the engine
    modevo links, which the Python package cannot load."""
    r = Robot(folder)
    with open(log_path) as f:
        log = json.load(f)
    ctrl = Controller(r)
    scale, blind = log["scale"], set(log["blind"])
    torques = [0.0] * r.joints
    inv = None
    checked = mismatched = 0
    first = None
    for s, st in enumerate(log["steps"]):
        if s % r.every == 0:
            if len(st["sensordata"]) != r.m.nsensordata:
                raise SystemExit("the log's sensordata does not fit robot.xml")
            inv = st["inv"]
            ctrl.tick(read_sensors(r, st["sensordata"], blind))
        joint_torques(r, ctrl, st["qvel"], inv, scale, torques)
        for j, (mine, theirs) in enumerate(zip(torques, st["torques"])):
            checked += 1
            if struct.pack("<d", mine) != struct.pack("<d", float(theirs)):
                mismatched += 1
                if first is None:
                    first = {"step": s, "joint": j, "driver": mine, "modevo": theirs}
        ctrl.advance(r.dt)
    return {"steps": len(log["steps"]), "torques_checked": checked,
            "mismatched": mismatched, "first_mismatch": first}


def finish(out, evals, reps, how, driver, t_wall):
    """The output object: the aggregate of the replicates' evaluations `evals` (one, without
    replicates, when the settle failed) of a protocol of `reps` replicates (docs/export.md,
    `modevo eval --json`)."""
    e, summary = aggregate(evals, how)
    out.update(e)
    nominal = summary[0] if summary else {
        "dis": e["dis"], "rem": e["rem"], "worst_progress": worst_failure_progress(e),
        "stable": e["stable"]}
    out["nominal"] = dict(nominal, fields=["start", "intact_final", "direction", "target",
                                           "failures"])
    out["aggregate"] = None
    if reps > 1:
        out["aggregate"] = {
            "how": how, "replicates": reps, "fields": ["dis", "rem", "stable", "note"],
            "invalid_replicate": next((k for k, x in enumerate(summary or []) if not x["stable"]),
                                      None)}
    if summary:
        out["replicates"] = summary
        out["spread"] = {k: spread([x[k] for x in summary])
                         for k in ("dis", "rem", "worst_progress")}
    out["driver"] = driver
    out["wall_time_s"] = time.perf_counter() - t_wall
    return out


def view(folder, seconds=None, fail=(), speed=1.0):
    """The robot live in MuJoCo's interactive viewer (`mujoco.viewer`), settled, then driven by
    its controller in real time (× `speed`) as in the intact run. Keys: 0-9 fail joint 0-9
    passive (press again to repair it), F fails the next joint in turn, C clears every failure,
    R restarts from the settled pose, Space pauses. Failures are taken at the next control
    tick, the way `modevo eval` fails a joint from the start of a run. `seconds`: close after
    that much simulated time (for tests); `fail`: joints failed from the start."""
    import mujoco.viewer

    r = Robot(folder)
    p = dict(r.c["protocol"] or PAPER_PROTOCOL)
    snap, _ = settle(r, rust_round(p["settle_time"] / r.dt))
    state = {"data": fork(r.m, snap), "ctrl": Controller(r), "failed": set(fail), "step": 0,
             "paused": False, "restart": False, "next": 0}
    for j in state["failed"]:
        if not 0 <= j < r.joints:
            raise SystemExit(f"{folder}: --fail {j}: the robot has joints 0-{r.joints - 1}")

    def say():
        failed = ", ".join(map(str, sorted(state["failed"]))) or "none"
        print(f"t = {state['step'] * r.dt:.2f} s: failed joints: {failed}", flush=True)

    def key(code):
        if ord("0") <= code <= ord("9") and code - ord("0") < r.joints:
            state["failed"] ^= {code - ord("0")}
        elif code == ord("F"):
            state["failed"].add(state["next"] % r.joints)
            state["next"] += 1
        elif code == ord("C"):
            state["failed"].clear()
        elif code == ord("R"):
            state["restart"] = True
        elif code == ord(" "):
            state["paused"] = not state["paused"]
            return
        else:
            return
        say()

    torques = [0.0] * r.joints
    readings = inv = None
    say()
    d = state["data"]
    with mujoco.viewer.launch_passive(r.m, d, key_callback=key) as v:
        v.cam.distance = 1.5
        wall = time.perf_counter()
        while v.is_running():
            if state["restart"]:
                # Back to the settled pose in the same MjData the viewer shows.
                mujoco.mj_copyData(d, r.m, snap)
                state.update(ctrl=Controller(r), step=0, restart=False)
            if state["paused"]:
                v.sync()
                time.sleep(0.02)
                wall = time.perf_counter()
                continue
            ctrl = state["ctrl"]
            scale = [0.0 if j in state["failed"] else 1.0 for j in range(r.joints)]
            with v.lock():
                for _ in range(r.every):
                    if state["step"] % r.every == 0:
                        readings = read_sensors(r, d.sensordata.tolist(), set())
                        inv = inverse_inertias(r, d)
                        ctrl.tick(readings)
                    qvel = d.qvel.tolist()
                    joint_torques(r, ctrl, [qvel[k] for k in r.dof], inv, scale, torques)
                    d.ctrl[:] = torques
                    mujoco.mj_step(r.m, d)
                    ctrl.advance(r.dt)
                    state["step"] += 1
                v.cam.lookat[:] = d.subtree_com[0]
            v.sync()
            if seconds is not None and state["step"] * r.dt >= seconds:
                break
            wall += r.every * r.dt / speed
            time.sleep(max(0.0, wall - time.perf_counter()))
        com = d.subtree_com[0].tolist()
        print(json.dumps({"t": state["step"] * r.dt, "com": com,
                          "failed": sorted(state["failed"])}), flush=True)
        sys.stderr.flush()
        # Out at once, without closing the viewer or Python's shutdown: mujoco.viewer's
        # passive viewer thread sometimes crashes or hangs in its teardown (seen under Xvfb).
        os._exit(0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", help="folder with robot.xml and controller.json (modevo export)")
    ap.add_argument("--settle-time", type=float, help="override protocol.settle_time (s)")
    ap.add_argument("--duration", type=float, help="override protocol.duration (s)")
    ap.add_argument("--trajectory", help="write centre-of-mass paths (CSV: run,joint,t,x,y,z)")
    ap.add_argument("--replay", metavar="LOG.json",
                    help="instead: compare the controller's torques with a log (tests/export.rs)")
    ap.add_argument("--solver-tolerance", type=float,
                    help="diagnostic: override robot.xml's solver tolerance (docs/export.md "
                         "§Engine versions)")
    ap.add_argument("--view", action="store_true",
                    help="instead: the robot live in MuJoCo's interactive viewer, its controller "
                         "running; keys 0-9 fail a joint, F the next, C clear, R restart, Space pause")
    ap.add_argument("--view-seconds", type=float,
                    help="with --view: close after this much simulated time")
    ap.add_argument("--fail", type=int, action="append", default=[],
                    help="with --view: fail joint J from the start (repeatable)")
    ap.add_argument("--speed", type=float, default=1.0, help="with --view: speed of time")
    a = ap.parse_args()
    if a.view:
        return view(a.folder, a.view_seconds, a.fail, a.speed)
    if a.replay:
        result = replay(a.folder, a.replay)
        print(json.dumps(result, sort_keys=True))
        return 0 if result["mismatched"] == 0 else 1
    result, trajectories = evaluate(a.folder, a.settle_time, a.duration, a.trajectory is not None,
                                    a.solver_tolerance)
    if a.trajectory:
        with open(a.trajectory, "w") as f:
            f.write("run,joint,t,x,y,z\n")
            for name, joints, traj in trajectories:
                for t, x, y, z in traj:
                    f.write(f"{name},{joints},{t!r},{x!r},{y!r},{z!r}\n")
    print(json.dumps(result, sort_keys=True, separators=(",", ":")))
    return 0 if result["stable"] else 2


if __name__ == "__main__":
    sys.exit(main())
