"""Bring your own optimiser: modevo's evaluation as a pymoo Problem, solved by pymoo's NSGA-II.

    python examples/python/pymoo_problem.py [--generations G] [--population N]

The decision variable is a whole modevo Genome (one object per individual); pymoo's
operators are replaced by modevo's own: random genomes for the sampling, Sims crossover
and modevo's mutation for the variation, all seeded from pymoo's random state so the run
is reproducible. Objectives are minimised in pymoo, so F = (−dis, rem).
"""

import argparse
import pathlib
import sys

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.crossover import Crossover
from pymoo.core.duplicate import ElementwiseDuplicateElimination
from pymoo.core.mutation import Mutation
from pymoo.core.problem import Problem
from pymoo.core.sampling import Sampling
from pymoo.optimize import minimize

import modevo

ROOT = pathlib.Path(__file__).resolve().parents[2]
U64 = np.iinfo(np.uint64).max


def _seed(random_state) -> int:
    """A 64-bit seed for one modevo operator, drawn from pymoo's random state (pymoo ≥ 0.6.2
    passes a seeded Generator; older ones seed numpy's global state)."""
    if random_state is None:
        return int(np.random.randint(0, 2**63, dtype=np.int64))
    return int(random_state.integers(0, U64, dtype=np.uint64))


class RobotProblem(Problem):
    """Two objectives of the paper: maximise dis, minimise rem (worst remaining distance)."""

    def __init__(self, config: modevo.Config, threads=None):
        super().__init__(n_var=1, n_obj=2, vtype=object)
        self.config = config
        self.threads = threads

    def _evaluate(self, X, out, *args, **kwargs):
        evals = modevo.evaluate(list(X[:, 0]), self.config, threads=self.threads)
        # `objectives`, not (dis, rem): an invalid robot's dis and rem are NaN, which
        # pymoo cannot rank; its objectives are modevo's own worst values (0, 1e9).
        out["F"] = np.array([[-d, r] for d, r in (e.objectives for e in evals)])


class RandomGenomes(Sampling):
    def _do(self, problem, n_samples, random_state=None, **kwargs):
        genomes = modevo.Genome.random_many(n_samples, _seed(random_state), problem.config)
        X = np.empty((n_samples, 1), dtype=object)
        X[:, 0] = genomes
        return X


class SimsCrossover(Crossover):
    def __init__(self):
        super().__init__(n_parents=2, n_offsprings=2, prob=0.35)

    def _do(self, problem, X, random_state=None, **kwargs):
        _, n_matings, _ = X.shape
        Y = np.empty((2, n_matings, 1), dtype=object)
        for k in range(n_matings):
            a, b = X[0, k, 0].crossover(X[1, k, 0], _seed(random_state))
            Y[0, k, 0], Y[1, k, 0] = a, b
        return Y


class GenomeMutation(Mutation):
    def __init__(self):
        super().__init__(prob=0.75)

    def _do(self, problem, X, random_state=None, **kwargs):
        Y = X.copy()
        for k in range(len(X)):
            Y[k, 0] = X[k, 0].mutate(_seed(random_state), problem.config)
        return Y


class SameGenome(ElementwiseDuplicateElimination):
    def is_equal(self, a, b):
        return a.X[0] == b.X[0]


def solve(config: modevo.Config, population: int, generations: int, seed: int, threads=None, **options):
    """Runs pymoo's NSGA-II with modevo's operators; returns pymoo's Result. `options` go to
    pymoo's `minimize` (e.g. `save_history=True`: Genomes and Configs deep-copy)."""
    algorithm = NSGA2(
        pop_size=population,
        sampling=RandomGenomes(),
        crossover=SimsCrossover(),
        mutation=GenomeMutation(),
        eliminate_duplicates=SameGenome(),
    )
    return minimize(
        RobotProblem(config, threads),
        algorithm,
        ("n_gen", generations + 1),  # pymoo counts the initial population as generation 1
        seed=seed,
        verbose=False,
        **options,
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=str(ROOT / "configs" / "quick.toml"))
    ap.add_argument("--population", type=int, default=12)
    ap.add_argument("--generations", type=int, default=3)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int)
    ap.add_argument("--save-history", action="store_true", help="keep pymoo's history (a copy per generation)")
    a = ap.parse_args()
    config = modevo.Config.load(a.config)
    res = solve(config, a.population, a.generations, a.seed, a.threads, save_history=a.save_history)
    F = np.atleast_2d(res.F)
    print(f"pymoo NSGA-II, {a.population} × {a.generations} generations: front of {len(F)} robots")
    for dis, rem in sorted((-f[0], f[1]) for f in F):
        print(f"  dis {dis:.4f} m  rem {rem:.4f} m")
    return 0 if len(F) > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
