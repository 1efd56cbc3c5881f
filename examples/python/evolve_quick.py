"""Evolve with the quick config from Python, load the run into pandas, draw Fig. 3a.

    python examples/python/evolve_quick.py [--out DIR] [--generations G]

A notebook would run the same cells: the run advances one generation per call, so it can
be looked at in between (here: one line per generation), then its folder is read back as
DataFrames. The figure is the paper's Fig. 3a for this run: the fastest robot of each
generation (max dis), intact and under its worst single-joint failure.
"""

import argparse
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")  # files, no window
import matplotlib.pyplot as plt  # noqa: E402

import modevo  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=str(ROOT / "configs" / "quick.toml"))
    ap.add_argument("--out", default="runs/python-quick", help="experiment folder (run_000 inside)")
    ap.add_argument("--generations", type=int, help="override experiment.generations")
    ap.add_argument("--threads", type=int, help="worker threads (default: the config's)")
    a = ap.parse_args()

    config = modevo.Config.load(a.config)
    if a.generations is not None:
        d = config.to_dict()
        d["experiment"]["generations"] = a.generations
        config = modevo.Config.from_dict(d, label=a.config)

    run_dir = pathlib.Path(a.out) / "run_000"
    # Continue a run that is already there (a notebook re-run), else start one.
    run = modevo.Run.open(run_dir, a.threads) if (run_dir / "run.json").exists() else modevo.Run.create(
        config, run_dir, threads=a.threads
    )
    while not run.finished:
        for row in run.advance(1):
            best = max(run.population, key=lambda i: i.evaluation.objectives[0]).evaluation
            print(
                f"generation {row['generation']:>3}: HV {row['hypervolume']:.3f}, "
                f"fastest dis {best.dis:.3f} m (worst failure {best.worst_progress:.3f} m), "
                f"{row['runs_simulated']} runs simulated"
            )

    data = modevo.load_run(run_dir)
    df = data.generations  # a pandas DataFrame (dict of numpy arrays without pandas)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(df["generation"], df["best_dis"], color="tab:blue", label="intact (dis)")
    ax.plot(df["generation"], df["best_dis_worst_progress"], color="tab:red", label="worst failure")
    ax.set_xlabel("generation")
    ax.set_ylabel("distance (m)")
    ax.set_title(f"Fig. 3a: fastest robot per generation ({data.info['label']})")
    ax.legend()
    fig.tight_layout()
    png = pathlib.Path(a.out) / "fig3a.png"
    fig.savefig(png, dpi=100)
    front = data.fronts[data.fronts["generation"] == df["generation"].iloc[-1]]
    print(f"final front: {len(front)} robots, dis {front['dis'].min():.3f}–{front['dis'].max():.3f} m")
    print(f"wrote {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
