#!/usr/bin/env python3
"""Numbers for docs/notes/reproduction.md, read from an experiment folder's finished runs.

Usage: scripts/reproduction_stats.py EXPERIMENT_DIR [--falls MODEVO_BINARY]

For every run's final first front (final_front.json, stable robots, clones with identical
objectives counted once) it prints, as Markdown:
- per run: front size, the fastest robot (dis, worst forward progress, its ratio, how many
  joints are "crucial": their failure leaves under half of dis) and the most resilient
  (min rem: dis, worst progress, ratio, modules, crucial joints);
- pooled over runs: the paper's reading for 0.20 <= dis <= 0.40 m, and Spearman's rho
  between dis and the worst-progress ratio (the paper's "slow robots are resilient, fast
  ones are not": expect a negative rho).
With --falls, every distinct front robot is evaluated again (`modevo eval --trajectory`,
minutes) and its intact centre-of-mass path split into "fall" and "walk": the share of dis
covered in the first 3 s and the drop of the centre of mass over the run. A robot that
covers >= 80 % of dis in the first 3 s while its centre of mass drops >= 5 cm is
counted as toppling over rather than walking; one that covers >= 80 % of dis in the first
3 s with a smaller drop (a slump the `max_com_drop = 0.05` guard lets through) is counted
as slumping.
Standard library only.
"""
import csv
import json
import os
import subprocess
import tempfile
import re
import statistics
import sys


def ranks(xs):
    order = sorted(range(len(xs)), key=lambda i: xs[i])
    r = [0.0] * len(xs)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and xs[order[j + 1]] == xs[order[i]]:
            j += 1
        for k in range(i, j + 1):
            r[order[k]] = (i + j) / 2.0
        i = j + 1
    return r


def spearman(a, b):
    ra, rb = ranks(a), ranks(b)
    ma, mb = statistics.fmean(ra), statistics.fmean(rb)
    num = sum((x - ma) * (y - mb) for x, y in zip(ra, rb))
    den = (sum((x - ma) ** 2 for x in ra) * sum((y - mb) ** 2 for y in rb)) ** 0.5
    return num / den if den else float("nan")


def robot(run_dir, k, ind):
    e = ind["evaluation"]
    progress = [f["progress"] for f in e["failures"]]
    dis = e["dis"]
    worst = min(min(progress), dis) if progress else dis
    xml = open(os.path.join(run_dir, "robots", f"front_{k:02}", "robot.xml")).read()
    return {
        "dis": dis,
        "rem": e["rem"],
        "worst": worst,
        "ratio": worst / dis if dis > 0 else float("nan"),
        "joints": len(progress),
        "crucial": sum(1 for p in progress if p < 0.5 * dis),
        "modules": len(re.findall(r"<geom name=\"m\d+_box\"", xml)),
    }


def fall(binary, run_dir, k):
    """(share of dis in the first 3 s, drop of the centre of mass) of the intact run."""
    genome = os.path.join(run_dir, "robots", f"front_{k:02}", "genome.json")
    return fall_of(binary, genome, os.path.join(run_dir, "config.toml"))


def fall_of(binary, genome, config):
    """fall() for any genome file and config file."""
    with tempfile.TemporaryDirectory() as t:
        traj = os.path.join(t, "traj.csv")
        subprocess.run([binary, "eval", genome, "--config", config,
                        "--trajectory", traj, "--json"], check=True, capture_output=True)
        rows = [r for r in csv.DictReader(open(traj)) if r["run"] == "intact"]
    p = [(float(r["t"]), float(r["x"]), float(r["y"]), float(r["z"])) for r in rows]
    t0, x0, y0, z0 = p[0]
    end = p[-1]
    dis = ((end[1] - x0) ** 2 + (end[2] - y0) ** 2) ** 0.5
    one = min(p, key=lambda q: abs(q[0] - 3.0))
    early = ((one[1] - x0) ** 2 + (one[2] - y0) ** 2) ** 0.5
    return (early / dis if dis > 0 else float("nan"), z0 - end[3])


def is_toppling(share, drop):
    """The criterion above: most of dis in the first 3 s while the centre of mass drops."""
    return share >= 0.8 and drop >= 0.05


def is_slumping(share, drop):
    """Most of dis in the first 3 s, but a drop under the toppling threshold."""
    return share >= 0.8 and drop < 0.05


def main(exp, binary=None):
    runs = sorted(d for d in os.listdir(exp) if d.startswith("run_"))
    pooled = []
    print("| run | front | fastest: dis (m) | worst progress (m) | ratio | joints | crucial "
          "| most resilient: rem (m) | dis (m) | worst progress (m) | ratio | modules | joints "
          "| crucial |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in runs:
        d = os.path.join(exp, r)
        front = json.load(open(os.path.join(d, "final_front.json")))
        seen, robots = set(), []
        for k, ind in enumerate(front):
            e = ind["evaluation"]
            key = (e["dis"], e["rem"])
            if not e["stable"] or key in seen:
                continue
            seen.add(key)
            x = robot(d, k, ind)
            x["run"], x["k"] = r, k
            if binary:
                x["early"], x["drop"] = fall(binary, d, k)
                x["falls"] = is_toppling(x["early"], x["drop"])
            robots.append(x)
        pooled += robots
        f = max(robots, key=lambda x: x["dis"])
        s = min(robots, key=lambda x: x["rem"])
        print(f"| {r} | {len(robots)} | {f['dis']:.3f} | {f['worst']:.3f} | {f['ratio']:.2f} "
              f"| {f['joints']} | {f['crucial']} | {s['rem']:.3f} | {s['dis']:.3f} "
              f"| {s['worst']:.3f} | {s['ratio']:.2f} | {s['modules']} | {s['joints']} "
              f"| {s['crucial']} |")
    print()
    mid = [x for x in pooled if 0.20 <= x["dis"] <= 0.40]
    kept = [x for x in mid if x["worst"] > 0]
    print(f"- distinct stable front robots, all runs: {len(pooled)}")
    if mid:
        print(f"- 0.20-0.40 m: {len(mid)} robots, {len(kept)} keep direction under every failure, "
              f"median worst progress / dis {statistics.median(x['ratio'] for x in mid):.2f}")
    else:
        print("- 0.20-0.40 m: no front robot in that range")
    with_j = [x for x in pooled if x["joints"] > 0]
    rho = spearman([x["dis"] for x in with_j], [x["ratio"] for x in with_j])
    print(f"- Spearman rho(dis, worst progress / dis) over {len(with_j)} robots with joints: "
          f"{rho:.2f}")
    fast = [x for x in with_j if x["dis"] >= 0.6]
    slow = [x for x in with_j if x["dis"] < 0.6]
    for name, grp in (("dis >= 0.6 m", fast), ("dis < 0.6 m", slow)):
        if grp:
            print(f"- {name}: {len(grp)} robots, median ratio "
                  f"{statistics.median(x['ratio'] for x in grp):.2f}, median crucial joints "
                  f"{statistics.median(x['crucial'] for x in grp):g} of median "
                  f"{statistics.median(x['joints'] for x in grp):g}, median modules "
                  f"{statistics.median(x['modules'] for x in grp):g}")


    if binary:
        print()
        print("| run | front robot | dis (m) | worst progress / dis | joints | share of dis in first 3 s "
              "| centre-of-mass drop (m) | topples |")
        print("|---|---:|---:|---:|---:|---:|---:|---|")
        for x in sorted(pooled, key=lambda x: (x["run"], -x["dis"])):
            print(f"| {x['run']} | {x['k']} | {x['dis']:.3f} | {x['ratio']:.2f} | {x['joints']} "
                  f"| {x['early']:.2f} | {x['drop']:.3f} | {'yes' if x['falls'] else 'no'} |")
        falls = [x for x in pooled if x["falls"]]
        print()
        print(f"- toppling robots: {len(falls)} of {len(pooled)}")
        slumps = [x for x in pooled if is_slumping(x["early"], x["drop"])]
        print(f"- slumping robots (>= 80 % of dis in the first 3 s, centre of mass drop "
              f"< 5 cm): {len(slumps)} of {len(pooled)}")


if __name__ == "__main__":
    args = sys.argv[1:]
    if len(args) == 3 and args[1] == "--falls":
        main(args[0], args[2])
    elif len(args) == 1:
        main(args[0])
    else:
        sys.exit(__doc__)
