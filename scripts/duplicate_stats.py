#!/usr/bin/env python3
"""The duplicate-elimination table of docs/notes/duplicate_elimination.md from a folder of runs.

Usage: scripts/duplicate_stats.py DIR
DIR holds off-S/run_000 (duplicates kept) and on-S/run_000 (eliminated) for seeds S = 1..3,
as made by
  modevo run --config C --seed S --runs 1 --generations 15 --out DIR/off-S
  modevo run --config C_dup --seed S --runs 1 --generations 15 --out DIR/on-S
where C_dup is C with `eliminate_duplicates = true`. "Distinct" robots are distinct
(dis, rem) pairs. Standard library only.
"""
import csv
import json
import pathlib
import statistics as st
import sys


def main(root):
    rows = []
    for v in ["off", "on"]:
        for seed in [1, 2, 3]:
            d = root / f"{v}-{seed}" / "run_000"
            if not (d / "final_front.json").exists():
                continue
            g = list(csv.DictReader(open(d / "generations.csv")))
            front = json.load(open(d / "final_front.json"))
            distinct = len({(f["evaluation"]["dis"], f["evaluation"]["rem"]) for f in front})
            pop = json.load(open(d / "final_population.json"))
            pop_distinct = len({(f["evaluation"]["dis"], f["evaluation"]["rem"]) for f in pop})
            costs = [json.loads(line) for line in open(d / "costs.jsonl")]
            replaced = sum(c.get("duplicates_replaced", 0) for c in costs)
            rows.append(("kept" if v == "off" else "eliminated", seed, float(g[-1]["hypervolume"]),
                         st.mean(float(r["hypervolume"]) for r in g), len(front), distinct,
                         pop_distinct, replaced, sum(int(r["runs_simulated"]) for r in g)))
    print("| duplicates | seed | final HV | mean HV over generations | front size | distinct on front "
          "| distinct in population | replaced | runs simulated |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print("| %s | %d | %.4f | %.4f | %d | %d | %d | %d | %s |" % (*r[:8], f"{r[8]:,}"))
    for v in ["kept", "eliminated"]:
        s = [r for r in rows if r[0] == v]
        if s:
            print(f"{v}: median final HV {st.median(r[2] for r in s):.4f}, median distinct on front "
                  f"{st.median(r[5] for r in s)}, in population {st.median(r[6] for r in s)}, "
                  f"runs {sum(r[8] for r in s):,}")


if __name__ == "__main__":
    main(pathlib.Path(sys.argv[1]))
