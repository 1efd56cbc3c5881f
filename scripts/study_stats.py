#!/usr/bin/env python3
"""The figures of the trustworthy-physics study (docs/notes/crossval.md, "The study"), from run
folders: for each named group of runs (a configuration), on the same master seeds,

- engines agree on a diverse set: the distinct genomes of the first fronts of every
  EVERY-th generation (fronts.jsonl), pooled over the group's runs, re-evaluated by
  `modevo crossval` in MuJoCo and Rapier: Spearman rho of dis and of the worst failure
  progress, intact headings within 45 degrees, MuJoCo's resilient half kept in Rapier's;
  and rho over distinct robots (genomes that grow the same robot counted once);
- engines agree on the final populations (narrow ranges): median Rapier/MuJoCo dis ratio
  and the share of robots within 1 +- 0.30;
- sensitivity: (max - min) / median of dis over K perturbed replicates
  (`modevo eval --replicates K`), median over the distinct final-front robots, and over
  those with distinct outcomes (genomes that grow the same robot count once); with
  `--sensitivity-seed S` the replicates draw from `evaluation.replicate_seed = S`, not the
  group's own seed, so that robots evolved under robust evaluation are not measured on
  the perturbations they were selected on; also how much the nominal dis exceeds the
  median of the perturbed replicates (selection on one evaluation rewards luck);
- toppling: final-front robots that cover >= 80 % of dis in the first 3 s while their
  centre of mass drops >= 5 cm (scripts/reproduction_stats.py's criterion);
- cost: evaluation wall time of the final-front robots under the group's config and under
  the reference config (`--cost-reference`), interleaved, and its ratio.

Usage:
  scripts/study_stats.py --modevo BIN --out DIR [--every 5] [--replicates 8]
      [--sensitivity-seed S] [--cost-reference CONFIG] NAME=RUN_DIR[,RUN_DIR...] ...
Writes DIR/NAME/... (genomes, crossval folders) and DIR/study.json; prints Markdown.
Standard library only (plus the modevo binary).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from reproduction_stats import fall_of, is_toppling, spearman  # noqa: E402


def distinct(genomes):
    """Genomes (dicts) with duplicates removed, in first-seen order."""
    seen, out = set(), []
    for g in genomes:
        key = json.dumps(g, sort_keys=True)
        if key not in seen:
            seen.add(key)
            out.append(g)
    return out


def fronts_every(run_dir, every):
    gens = {}
    for line in open(os.path.join(run_dir, "fronts.jsonl")):
        x = json.loads(line)
        if x["stable"]:
            gens.setdefault(x["generation"], []).append(x["genome"])
    last = max(gens)
    return [g for gen, gs in sorted(gens.items()) if gen % every == 0 or gen == last for g in gs]


def write_genomes(genomes, folder):
    os.makedirs(folder, exist_ok=True)
    paths = []
    for k, g in enumerate(genomes):
        p = os.path.join(folder, f"genome_{k:03}.json")
        with open(p, "w") as f:
            json.dump(g, f)
        paths.append(p)
    return paths


def crossval(binary, paths, config, out):
    """`modevo crossval` of genome files: its crossval.json (summary and per-robot rows)."""
    subprocess.run([binary, "crossval", *paths, "--config", config, "--out", out, "--json"],
                   check=True, capture_output=True, text=True)
    return json.load(open(os.path.join(out, "crossval.json")))


def eval_json(binary, genome, config, *extra):
    p = subprocess.run([binary, "eval", genome, "--config", config, "--json", *extra],
                       check=True, capture_output=True, text=True)
    return json.loads(p.stdout)


def distinct_robots(rows):
    """Crossval rows with one row per robot: genomes that grow the same robot get the same
    MuJoCo (dis, rem) bit for bit, and count once (as reproduction_stats.py counts them).
    Evolution copies a good robot into many genomes, and a block of copies weighs on a
    rank correlation as many robots would."""
    seen, out = set(), []
    for r in rows:
        key = (r["reference"]["dis"], r["reference"]["rem"])
        if key not in seen:
            seen.add(key)
            out.append(r)
    return out


def agreement(rows):
    """rho(dis), rho(worst failure progress) and the dis ratios of crossval rows stable in
    both engines."""
    both = [r for r in rows if r["reference"]["stable"] and r["other"]["stable"]]
    m, r = [x["reference"] for x in both], [x["other"] for x in both]
    ratios = [b["dis"] / a["dis"] for a, b in zip(m, r) if a["dis"] > 0]
    turn = [abs((a["heading_deg"] - b["heading_deg"] + 180) % 360 - 180) for a, b in zip(m, r)]
    resilient, kept = [], 0
    if both:
        med_m = statistics.median(x["rem"] for x in m)
        med_r = statistics.median(x["rem"] for x in r)
        resilient = [(a, b) for a, b in zip(m, r) if a["rem"] < med_m]
        kept = sum(1 for _, b in resilient if b["rem"] < med_r)
    return {
        "robots": len(both),
        "heading_agreement": sum(1 for t in turn if t <= 45) / len(turn) if turn else None,
        "resilient_kept": kept / len(resilient) if resilient else None,
        "spearman_dis": spearman([x["dis"] for x in m], [x["dis"] for x in r]) if both else None,
        "spearman_worst_progress": spearman([x["worst_progress"] for x in m],
                                            [x["worst_progress"] for x in r]) if both else None,
        "median_dis_ratio": statistics.median(ratios) if ratios else None,
        "within_30pct": sum(1 for q in ratios if abs(q - 1) <= 0.30) / len(ratios)
        if ratios else None,
    }


def with_replicate_seed(config, seed, path):
    """A copy of CONFIG at PATH whose [evaluation] replicate_seed is SEED."""
    lines, section, done = [], None, False
    for line in open(config).read().splitlines():
        t = line.strip()
        if t.startswith("["):
            if section == "evaluation" and not done:
                lines.append(f"replicate_seed = {seed}")
                done = True
            section = t.strip("[]").strip()
        if section == "evaluation" and t.split("=")[0].strip() == "replicate_seed":
            line, done = f"replicate_seed = {seed}", True
        lines.append(line)
    if not done:
        if section != "evaluation":
            lines.append("[evaluation]")
        lines.append(f"replicate_seed = {seed}")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    return path


def sensitivity(evals):
    """From `modevo eval --replicates K --json` outputs: the spreads of dis, the spreads
    over distinct outcomes (the nominal (dis, rem) bit for bit), and each distinct robot's
    nominal dis relative to the median of its perturbed replicates, minus 1."""
    spreads = [e["spread"]["dis"] for e in evals]
    seen, distinct_spreads, excess = set(), [], []
    for e in evals:
        reps = e["replicates"]
        key = (reps[0]["dis"], reps[0]["rem"])
        if key in seen:
            continue
        seen.add(key)
        distinct_spreads.append(e["spread"]["dis"])
        others = statistics.median(r["dis"] for r in reps[1:])
        if others > 0:
            excess.append(reps[0]["dis"] / others - 1)
    return spreads, distinct_spreads, excess


def group(binary, name, runs, out, every, replicates, reference, sensitivity_seed=None):
    config = os.path.join(runs[0], "config.toml")
    root = os.path.join(out, name)
    os.makedirs(root, exist_ok=True)
    measure = config if sensitivity_seed is None else with_replicate_seed(
        config, sensitivity_seed, os.path.join(root, "sensitivity.toml"))
    # 1. Diverse set: fronts of every EVERY-th generation, pooled.
    diverse = distinct(g for r in runs for g in fronts_every(r, every))
    cv = crossval(binary, write_genomes(diverse, os.path.join(root, "fronts")), config,
                  os.path.join(root, "crossval_fronts"))
    s = cv["summary"]
    # 2. Final populations.
    pop = distinct(i["genome"] for r in runs
                   for i in json.load(open(os.path.join(r, "final_population.json"))))
    cvp = crossval(binary, write_genomes(pop, os.path.join(root, "population")), config,
                   os.path.join(root, "crossval_population"))
    ratios = [r["other"]["dis"] / r["reference"]["dis"] for r in cvp["robots"]
              if r["reference"]["stable"] and r["other"]["stable"] and r["reference"]["dis"] > 0]
    within = sum(1 for q in ratios if abs(q - 1) <= 0.30) / len(ratios) if ratios else float("nan")
    # 3.–5. Final fronts: sensitivity, toppling, cost.
    front = distinct(i["genome"] for r in runs
                     for i in json.load(open(os.path.join(r, "final_front.json")))
                     if i["evaluation"]["stable"])
    paths = write_genomes(front, os.path.join(root, "final_front"))
    evals, topple, cost_new, cost_ref = [], 0, 0.0, 0.0
    for p in paths:
        evals.append(eval_json(binary, p, measure, "--replicates", str(replicates),
                               "--threads", "1"))
        share, drop = fall_of(binary, p, config)
        topple += is_toppling(share, drop)
        if reference:
            cost_new += eval_json(binary, p, config, "--threads", "1")["wall_time_s"]
            cost_ref += eval_json(binary, p, reference, "--threads", "1")["wall_time_s"]
    spreads, distinct_spreads, excess = sensitivity(evals)
    dv = agreement(distinct_robots(cv["robots"]))
    dp = agreement(distinct_robots(cvp["robots"]))
    return {
        "name": name,
        "runs": runs,
        "diverse_robots": len(diverse),
        "spearman_dis": s["spearman_dis"],
        "spearman_worst_progress": s["spearman_worst_progress"],
        "spearman_failure_runs": s.get("spearman_failure_progress"),
        "heading_agreement": s["heading_agreement"],
        "resilient_kept": s["resilient_kept"],
        "stable_both": s["stable_both"],
        "diverse_distinct_robots": dv["robots"],
        "spearman_dis_distinct": dv["spearman_dis"],
        "spearman_worst_progress_distinct": dv["spearman_worst_progress"],
        "heading_agreement_distinct": dv["heading_agreement"],
        "resilient_kept_distinct": dv["resilient_kept"],
        "population_robots": len(pop),
        "population_distinct_robots": dp["robots"],
        "population_median_dis_ratio_distinct": dp["median_dis_ratio"],
        "population_within_30pct_distinct": dp["within_30pct"],
        "population_median_dis_ratio": statistics.median(ratios) if ratios else None,
        "population_within_30pct": within,
        "front_robots": len(front),
        "sensitivity_median": statistics.median(spreads) if spreads else None,
        "sensitivity_max": max(spreads) if spreads else None,
        "sensitivity_seed": sensitivity_seed,
        "front_distinct_outcomes": len(distinct_spreads),
        "sensitivity_median_distinct": statistics.median(distinct_spreads) if spreads else None,
        "nominal_excess_median": statistics.median(excess) if excess else None,
        "nominal_above_perturbed": sum(1 for x in excess if x > 0),
        "spreads": spreads,
        "toppling_on_front": topple,
        "cost_ratio": cost_new / cost_ref if cost_ref > 0 else None,
        "cost_s_per_robot": cost_new / len(front) if front else None,
    }


def fmt(v, pct=False):
    if v is None:
        return "—"
    if isinstance(v, float):
        return f"{100 * v:.0f} %" if pct else f"{v:.2f}"
    return str(v)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--modevo", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--every", type=int, default=5)
    ap.add_argument("--replicates", type=int, default=8)
    ap.add_argument("--cost-reference", help="config whose evaluation time is the cost's unit")
    ap.add_argument("--sensitivity-seed", type=int,
                    help="replicate_seed of the sensitivity replicates (default: the group's)")
    ap.add_argument("groups", nargs="+", metavar="NAME=RUN_DIR[,RUN_DIR...]")
    a = ap.parse_args()
    rows = []
    for spec in a.groups:
        name, dirs = spec.split("=", 1)
        rows.append(group(a.modevo, name, dirs.split(","), a.out, a.every, a.replicates,
                          a.cost_reference, a.sensitivity_seed))
    with open(os.path.join(a.out, "study.json"), "w") as f:
        json.dump(rows, f, indent=1)
    cols = [("diverse robots", "diverse_robots", False), ("ρ(dis)", "spearman_dis", False),
            ("ρ(worst progress)", "spearman_worst_progress", False),
            ("ρ(progress), failure runs", "spearman_failure_runs", False),
            ("distinct robots", "diverse_distinct_robots", False),
            ("ρ(dis), distinct", "spearman_dis_distinct", False),
            ("ρ(worst progress), distinct", "spearman_worst_progress_distinct", False),
            ("heading ≤ 45°", "heading_agreement", True), ("resilient half kept", "resilient_kept", True),
            ("population robots", "population_robots", False),
            ("median dis ratio R/M", "population_median_dis_ratio", False),
            ("within 1 ± 0.30", "population_within_30pct", True),
            ("front robots", "front_robots", False),
            (f"sensitivity (median, K = {a.replicates})", "sensitivity_median", True),
            ("over distinct outcomes", "sensitivity_median_distinct", True),
            ("nominal above perturbed median", "nominal_above_perturbed", False),
            ("toppling on front", "toppling_on_front", False),
            ("cost ratio", "cost_ratio", False)]
    print("| config | " + " | ".join(c[0] for c in cols) + " |")
    print("|---" * (len(cols) + 1) + "|")
    for r in rows:
        print(f"| {r['name']} | " + " | ".join(fmt(r[k], pct) for _, k, pct in cols) + " |")


if __name__ == "__main__":
    main()
