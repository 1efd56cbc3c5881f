"""The comparison of docs/recovery.md: no adaptation vs Intelligent Trial and Error, on the
fastest and on the most resilient robot of a run.

    python examples/python/recovery_study.py RUN_DIR --out DIR [--evaluations N] [--generation G]

Takes the run's first front (final_front.json, or generation G / the last generation of
fronts.jsonl for a run in progress), picks its fastest stable robot (max dis) and its most
resilient (min rem), builds each one's repertoire (`modevo repertoire`, the run's config),
recovers from every single-joint failure (`modevo recover --fail all --json`), and writes
DIR/recovery.json, a Markdown table on stdout and two figures: DIR/recovery_distance.png
(progress along the intact direction per failed joint, without and with recovery) and
DIR/recovery_trials.png (trials per failure).
"""

import argparse
import json
import os
import pathlib
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]


def front(run_dir: pathlib.Path, generation):
    if generation is None and (run_dir / "final_front.json").exists():
        return [(i["genome"], i["evaluation"]["dis"], i["evaluation"]["rem"], i["evaluation"]["stable"])
                for i in json.load(open(run_dir / "final_front.json"))]
    lines = [json.loads(x) for x in open(run_dir / "fronts.jsonl")]
    g = generation if generation is not None else max(x["generation"] for x in lines)
    return [(x["genome"], x["dis"], x["rem"], x["stable"]) for x in lines if x["generation"] == g]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=pathlib.Path)
    ap.add_argument("--out", type=pathlib.Path, required=True)
    ap.add_argument("--evaluations", type=int, default=2000)
    ap.add_argument("--generation", type=int)
    ap.add_argument("--range", type=float, default=1.5)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--modevo", default=os.environ.get("MODEVO_BIN", str(ROOT / "target" / "release" / "modevo")))
    a = ap.parse_args()
    config = a.run_dir / "config.toml"
    members = [m for m in front(a.run_dir, a.generation) if m[3]]
    picks = {
        "fastest": max(members, key=lambda m: m[1]),
        "most resilient": min(members, key=lambda m: m[2]),
    }
    a.out.mkdir(parents=True, exist_ok=True)
    results = {}
    for name, (genome, dis, rem, _) in picks.items():
        d = a.out / name.replace(" ", "_")
        d.mkdir(exist_ok=True)
        g = d / "genome.json"
        g.write_text(json.dumps(genome))
        subprocess.run([a.modevo, "repertoire", str(g), "--out", str(d / "repertoire"), "--config", str(config),
                        "--evaluations", str(a.evaluations), "--range", str(a.range), "--threads", str(a.threads),
                        "-q"], check=True)
        p = subprocess.run([a.modevo, "recover", str(d / "repertoire"), "--fail", "all", "--json"],
                           check=True, capture_output=True, text=True)
        archive = open(d / "repertoire" / "archive.csv").read().splitlines()
        results[name] = {
            "dis": dis,
            "rem": rem,
            "cells": len(archive) - 1,
            "recoveries": [json.loads(x) for x in p.stdout.splitlines()],
        }
    (a.out / "recovery.json").write_text(json.dumps(results, indent=1))

    print("| robot | joint | no adaptation (m) | recovered (m) | trials | share of intact dis: before → after |")
    print("|---|---|---|---|---|---|")
    for name, r in results.items():
        for x in r["recoveries"]:
            trials = f"{x['trials_needed']}" + ("" if x["converged"] else "+")
            print(f"| {name} (dis {r['dis']:.2f} m, {r['cells']} cells) | {x['joint']} | {x['no_adaptation']:.3f} | "
                  f"{x['recovered']:.3f} | {trials} | {x['no_adaptation'] / x['intact_dis']:.0%} → "
                  f"{x['recovered'] / x['intact_dis']:.0%} |")

    fig, axes = plt.subplots(1, len(results), figsize=(11, 4), sharey=True)
    for ax, (name, r) in zip(axes, results.items()):
        js = [x["joint"] for x in r["recoveries"]]
        ax.bar([j - 0.2 for j in js], [x["no_adaptation"] for x in r["recoveries"]], 0.4, label="no adaptation",
               color="tab:red")
        ax.bar([j + 0.2 for j in js], [x["recovered"] for x in r["recoveries"]], 0.4, label="IT&E recovery",
               color="tab:blue")
        ax.axhline(r["recoveries"][0]["intact_dis"], color="black", lw=1, ls="--", label="intact dis")
        ax.set_title(f"{name} robot ({len(js)} joints)")
        ax.set_xlabel("failed joint")
        ax.set_xticks(js)
    axes[0].set_ylabel("progress along the intact direction (m)")
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(a.out / "recovery_distance.png", dpi=90)

    fig, axes = plt.subplots(1, len(results), figsize=(11, 3.2), sharey=True)
    for ax, (name, r) in zip(axes, results.items()):
        js = [x["joint"] for x in r["recoveries"]]
        ax.bar(js, [x["trials_needed"] for x in r["recoveries"]], 0.6, color="tab:gray")
        ax.set_title(f"{name} robot: trials per failure")
        ax.set_xlabel("failed joint")
        ax.set_xticks(js)
    axes[0].set_ylabel("trials (0 = none needed)")
    fig.tight_layout()
    fig.savefig(a.out / "recovery_trials.png", dpi=90)
    print(f"wrote {a.out}/recovery.json, recovery_distance.png, recovery_trials.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
