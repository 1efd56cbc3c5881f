"""A policy searched for an evolved body under a failure, with modevo.Env (Gymnasium).

    python examples/python/policy_search.py [--iterations N] [--seed S] [--out DIR]

The body and brain are the golden walker (tests/golden/walker_genome.json, an evolved
robot). evaluate() finds its worst single-joint failure; the Env of that failure, driven by
modevo's own controller, gives the same progress bit for bit (asserted). Then a (1+1)
evolution strategy searches a residual policy on top of the controller: per joint a gain
and an offset on its command (action = gain · command + offset · τ_max, before the
speed–torque law), started at the controller itself (gain 1, offset 0), so the search
can only keep or improve its progress under the failure. Runs in a few seconds.
"""

import argparse
import json
import pathlib

import numpy as np

import modevo

ROOT = pathlib.Path(__file__).resolve().parents[2]


class Residual:
    """modevo's controller with a per-joint gain and offset on its commands."""

    def __init__(self, env, params):
        self.base = env.modevo_policy()
        self.limit = float(env.action_space.high.max())
        self.gain, self.offset = np.split(params, 2)

    def reset(self):
        self.base.reset()

    def act(self, obs):
        return self.gain * self.base.act(obs) + self.offset * self.limit


def episode_return(env, params):
    total, info = modevo.rollout(env, Residual(env, params))
    return total if info["stable"] else -np.inf, info


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iterations", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--duration", type=float, default=2.0, help="seconds of each run")
    ap.add_argument("--out", type=pathlib.Path, default=None, help="where to write result.json")
    args = ap.parse_args()

    genome = modevo.Genome.load(ROOT / "tests" / "golden" / "walker_genome.json")
    config = modevo.Config(**{"evaluation.duration": args.duration, "evaluation.settle_time": 1.0})
    [e] = modevo.evaluate([genome], config)
    worst = min(e.failures, key=lambda f: f.progress)
    print(f"intact dis {e.dis:.4f} m; worst failure: {worst.mode} joint {worst.joint}, progress {worst.progress:.4f} m")

    env = modevo.Env(genome, config, failure=worst.joints, mode=worst.mode)
    _, info = modevo.rollout(env)
    assert info["progress"] == worst.progress, "the Env reproduces evaluate"
    print(f"modevo's controller in the Env: progress {info['progress']:.4f} m (= evaluate's, bit for bit)")

    rng = np.random.default_rng(args.seed)
    best = np.concatenate([np.ones(env.joints), np.zeros(env.joints)])
    best_return, best_info = episode_return(env, best)
    sigma = 0.3
    for it in range(args.iterations):
        child = best + sigma * rng.standard_normal(best.shape)
        r, info = episode_return(env, child)
        if r >= best_return:
            best, best_return, best_info = child, r, info
            sigma *= 1.5
        else:
            sigma *= 1.5 ** (-0.25)  # the 1/5th success rule
        if it % 10 == 9 or it == args.iterations - 1:
            print(f"iteration {it + 1}: best return {best_return:.4f} m, progress {best_info['progress']:.4f} m, sigma {sigma:.3f}")
    print(
        f"best residual policy under {worst.mode} joint {worst.joint}: progress {best_info['progress']:.4f} m "
        f"(modevo's controller: {worst.progress:.4f} m)"
    )
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        result = {
            "failure": {"mode": worst.mode, "joints": worst.joints},
            "controller_progress": worst.progress,
            "best_progress": best_info["progress"],
            "gain": best[: env.joints].tolist(),
            "offset": best[env.joints :].tolist(),
        }
        (args.out / "result.json").write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
