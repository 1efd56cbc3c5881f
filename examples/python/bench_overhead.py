"""Overhead of evaluating from Python: `modevo.evaluate` vs `modevo eval` on the same genomes.

    python examples/python/bench_overhead.py [--robots N] [--repeats R] [--threads T]

For each genome, interleaved R times: the CLI's own timing of its evaluation
(`modevo eval --json`'s wall_time_s: the evaluation call, without process start-up) and
the wall time of `modevo.evaluate([genome])` seen from Python (pool start, development,
evaluation, conversion of the results). Prints the ratio of the sums; a benchmark to run
on an idle machine, not a test.
"""

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import modevo

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=str(ROOT / "configs" / "quick.toml"))
    ap.add_argument("--robots", type=int, default=8)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument(
        "--modevo",
        default=os.environ.get("MODEVO_BIN", str(ROOT / "target" / "release" / "modevo")),
        help="the CLI binary",
    )
    a = ap.parse_args()
    config = modevo.Config.load(a.config)
    genomes = [g for g in modevo.Genome.random_many(10 * a.robots, a.seed, config) if g.develop(config).joints >= 2]
    genomes = genomes[: a.robots]
    cli_s, py_s = 0.0, 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for k, g in enumerate(genomes):
            path = pathlib.Path(tmp) / f"g{k}.json"
            g.save(path)
            for _ in range(a.repeats):
                out = subprocess.run(
                    [a.modevo, "eval", str(path), "--config", a.config, "--json", "--threads", str(a.threads)],
                    capture_output=True,
                    text=True,
                    check=True,
                )
                cli = json.loads(out.stdout)
                t = time.perf_counter()
                [e] = modevo.evaluate([g], config, threads=a.threads)
                py_s += time.perf_counter() - t
                cli_s += cli["wall_time_s"]
                assert e.objectives == (cli["dis"], cli["rem"])  # invalid robots: NaN in dis, rem
    n = len(genomes) * a.repeats
    print(f"{len(genomes)} robots × {a.repeats}, {a.threads} thread(s): CLI {cli_s / n * 1e3:.1f} ms per evaluation, "
          f"Python {py_s / n * 1e3:.1f} ms; overhead {100 * (py_s / cli_s - 1):+.2f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
