#!/usr/bin/env python3
"""The engines-agreement table of docs/notes/crossval.md, "The current MuJoCo against 2.2
and Rapier", from `modevo crossval` folders of the same robots.

Each GROUP is one set of robots (e.g. one run's final population) with the crossval
folders made for it, all with the same reference engine: e.g. `--engines mujoco-4,rapier`
and `--engines mujoco-4,mujoco`. Every pair of engines that those folders hold is compared,
the pairs between the two "other" engines too (2.2 against Rapier here): crossval's rows
are per distinct robot, labelled alike, and an engine's results on a robot are the same in
every folder (evaluation is deterministic), so the rows are joined by label. The
statistics are crossval's (over distinct robots valid in both engines): Spearman rho of dis
and of the worst failure progress, intact headings within 45 degrees among robots that
move >= 5 cm in both, the median dis ratio, and robots that walk >= 0.15 m in one engine
and < 0.05 m in the other. Pooled over groups, the robots are the union of the groups'.

Usage:
  scripts/crossval_table.py NAME=CV_DIR [NAME=CV_DIR ...]   (folders with one NAME form a group)
Prints a Markdown table. Standard library only.
"""
import itertools
import json
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from reproduction_stats import spearman  # noqa: E402

MOVING, WALKS, HEADING = 0.05, 0.15, 45.0


def engines_of(dirs):
    """{engine: {label: result}} over the crossval folders of one group."""
    by = {}
    for d in dirs:
        cv = json.load(open(os.path.join(d, "crossval.json")))
        names = cv["summary"]["engines"]
        for side, name in zip(("reference", "other"), names):
            results = by.setdefault(name, {})
            for r in cv["robots"]:
                results[r["label"]] = r[side]
    return by


def heading_diff(a, b):
    d = (b - a) % 360.0
    return min(d, 360.0 - d)


def compare(pairs):
    """Crossval's statistics over (result in engine a, result in engine b) pairs."""
    ok = [(a, b) for a, b in pairs if a["stable"] and b["stable"]]
    dis_a, dis_b = [a["dis"] for a, _ in ok], [b["dis"] for _, b in ok]
    moving = [(a, b) for a, b in ok if a["dis"] >= MOVING and b["dis"] >= MOVING]
    ratios = [b["dis"] / a["dis"] for a, b in ok if a["dis"] > 0]
    one_only = sum(1 for a, b in ok if (a["dis"] >= WALKS and b["dis"] < MOVING)
                   or (b["dis"] >= WALKS and a["dis"] < MOVING))
    agree = sum(1 for a, b in moving if heading_diff(a["heading_deg"], b["heading_deg"]) <= HEADING)
    return {
        "robots": len(pairs),
        "valid_both": len(ok),
        "rho_dis": spearman(dis_a, dis_b) if len(ok) >= 3 else None,
        "rho_worst": spearman([a["worst_progress"] for a, _ in ok],
                              [b["worst_progress"] for _, b in ok]) if len(ok) >= 3 else None,
        "headings": f"{agree}/{len(moving)}",
        "median_ratio": statistics.median(ratios) if ratios else None,
        "walk_in_one_only": one_only,
    }


def main(args):
    named = {}
    for a in args:
        name, d = a.split("=", 1)
        named.setdefault(name, []).append(d)
    groups = [(name, engines_of(dirs)) for name, dirs in named.items()]
    fmt = lambda x: "n/a" if x is None else f"{x:.3f}"  # noqa: E731
    print("| robots | engines | distinct robots (valid in both) | Spearman ρ(dis) | ρ(worst progress) | "
          "headings within 45° (moving ≥ 5 cm) | median dis ratio | walk in one, not the other |")
    print("|---|---|---|---|---|---|---|---|")
    pooled = {}
    for name, by in groups + [("pooled", None)]:
        if by is None:
            by = pooled
        for a, b in itertools.combinations(sorted(by), 2):
            labels = sorted(set(by[a]) & set(by[b]))
            if name != "pooled":
                for e in (a, b):
                    for lab in labels:
                        pooled.setdefault(e, {})[f"{name}/{lab}"] = by[e][lab]
            s = compare([(by[a][lab], by[b][lab]) for lab in labels])
            print(f"| {name} | {b} / {a} | {s['robots']} ({s['valid_both']}) | {fmt(s['rho_dis'])} | "
                  f"{fmt(s['rho_worst'])} | {s['headings']} | {fmt(s['median_ratio'])} | "
                  f"{s['walk_in_one_only']} |")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
