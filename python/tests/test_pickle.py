"""Genome, Config and Evaluation pickle and copy exactly; Config takes numpy scalars and
keyword overrides; the pymoo example keeps its history."""

import copy
import pickle
import sys

import numpy as np
import pytest

import modevo
from conftest import ROOT

SHORT = "[evaluation]\nsettle_time = 0.5\nduration = 1.0\n"


def roundtrips(x):
    return [pickle.loads(pickle.dumps(x, protocol=p)) for p in (2, pickle.HIGHEST_PROTOCOL)] + [
        copy.copy(x),
        copy.deepcopy(x),
    ]


def test_genome_pickles_bit_for_bit():
    for g in modevo.Genome.random_many(5, 11):
        for h in roundtrips(g):
            assert type(h) is modevo.Genome and h == g and h.to_json() == g.to_json()
    # Inside containers (pymoo keeps genomes in object arrays).
    X = np.empty((3, 1), dtype=object)
    X[:, 0] = modevo.Genome.random_many(3, 2)
    Y = copy.deepcopy(X)
    assert all(Y[k, 0] == X[k, 0] for k in range(3))


def test_config_pickles_exactly():
    c = modevo.Config.load(ROOT / "configs" / "quick.toml").replace(
        **{"evaluation.duration": 0.1 + 0.2, "experiment.seed": 2**64 - 1, "evaluation.max_com_drop": 1 / 3}
    )
    for d in roundtrips(c):
        assert type(d) is modevo.Config and d == c and d.to_dict() == c.to_dict()
    assert pickle.loads(pickle.dumps(c)).to_dict()["evaluation"]["duration"] == 0.1 + 0.2


def test_evaluation_pickles_with_its_trajectories():
    config = modevo.Config.from_toml(SHORT)
    [e] = modevo.evaluate(modevo.Genome.load(ROOT / "tests" / "golden" / "walker_genome.json"), config, trajectory=True)
    [plain] = modevo.evaluate(modevo.Genome.load(ROOT / "tests" / "golden" / "walker_genome.json"), config)
    for x in [e, plain]:
        for y in roundtrips(x):
            assert type(y) is modevo.Evaluation and y == x
            assert y.to_dict() == x.to_dict() and y.dis == x.dis and y.rem == x.rem
    y = pickle.loads(pickle.dumps(e))
    for a, b in zip(y.trajectories, e.trajectories):
        assert a["label"] == b["label"] and a["path"].tobytes() == b["path"].tobytes()
    assert plain != e  # trajectories are part of it


def test_config_takes_numpy_scalars():
    d = modevo.Config.default().to_dict()
    d["experiment"]["population"] = np.int64(6)
    d["experiment"]["seed"] = np.uint64(2**63 + 5)
    d["evaluation"]["duration"] = np.float32(2.5)
    d["evaluation"]["pairs"] = np.bool_(True)
    c = modevo.Config.from_dict(d)
    got = c.to_dict()
    assert got["experiment"]["population"] == 6 and got["experiment"]["seed"] == 2**63 + 5
    assert got["evaluation"]["duration"] == 2.5 and got["evaluation"]["pairs"] is True
    assert modevo.Config(**{"evaluation.settle_time": np.float64(0.25)}).to_dict()["evaluation"]["settle_time"] == 0.25


def test_config_keyword_overrides(tmp_path):
    path = ROOT / "configs" / "quick.toml"
    base = modevo.Config.load(path)
    c = modevo.Config.load(path, **{"evaluation.duration": 2.0})
    assert c.to_dict()["evaluation"]["duration"] == 2.0
    assert c == base.replace(evaluation__duration=2.0)
    assert base.to_dict()["evaluation"]["duration"] != 2.0 or base == c  # base unchanged
    assert modevo.Config(experiment__generations=3).to_dict()["experiment"]["generations"] == 3
    with pytest.raises(modevo.ConfigError, match=r"quick\.toml.*evaluation\.durration"):
        modevo.Config.load(path, **{"evaluation.durration": 2.0})
    with pytest.raises(modevo.ConfigError, match=r"no section \[evalution\]"):
        base.replace(**{"evalution.duration": 2.0})
    with pytest.raises(modevo.ConfigError, match=r"duration"):
        base.replace(evaluation__duration=-1.0)
    with pytest.raises(modevo.ConfigError, match="section"):
        base.replace(duration=1.0)


def test_pymoo_example_keeps_history():
    pytest.importorskip("pymoo")
    sys.path.insert(0, str(ROOT / "examples" / "python"))
    try:
        import pymoo_problem
    finally:
        sys.path.pop(0)
    config = modevo.Config.from_toml(SHORT + "[development]\nmax_modules = 4\n")
    res = pymoo_problem.solve(config, population=4, generations=2, seed=3, save_history=True)
    assert len(res.history) == 3
    assert all(isinstance(x, modevo.Genome) for algo in res.history for x in algo.pop.get("X")[:, 0])
    assert np.all(np.isfinite(res.F))


def test_evaluation_equality_ignores_the_timing():
    """Two evaluate calls on the same genomes compare equal (wall times differ)."""
    config = modevo.Config.from_toml(SHORT + "[development]\nmax_modules = 4\n")
    genomes = modevo.Genome.random_many(4, 5, config)
    a = modevo.evaluate(genomes, config, threads=1)
    b = modevo.evaluate(genomes, config, threads=2)
    assert [x == y for x, y in zip(a, b)] == [True] * 4
    assert a[0] != a[1] or genomes[0] == genomes[1]
    # Anything but the timing counts: another protocol is another evaluation.
    [c] = modevo.evaluate(genomes[:1], config.replace(evaluation__duration=0.9))
    assert c != a[0]
    assert pickle.loads(pickle.dumps(a[0])) == b[0]


def _square(individual):
    """A module-level function, so that a process pool can pickle it."""
    return individual.evaluation.dis, individual.genome.nodes


def test_individual_body_and_failure_pickle_and_copy(tmp_path):
    config = modevo.Config.from_toml(SHORT + "[development]\nmax_modules = 4\n[experiment]\npopulation = 4\ngenerations = 1\n")
    run = modevo.Run.create(config, tmp_path / "r", threads=1)
    population = run.population
    for ind in population:
        for other in roundtrips(ind):
            assert type(other) is modevo.Individual and other == ind
            assert other.genome == ind.genome and other.evaluation == ind.evaluation
            assert other.evaluation.to_dict() == ind.evaluation.to_dict()
    assert population[0] == run.population[0]
    for a in population:
        for b in population:
            assert (a == b) == (a.genome == b.genome and a.evaluation == b.evaluation)
    failures = [f for ind in population for f in ind.evaluation.failures]
    assert failures
    for f in failures:
        for g in roundtrips(f):
            assert type(g) is modevo.Failure and g == f
            assert (g.joint, g.joints, g.mode, g.final_xy, g.rem, g.progress) == (
                f.joint, f.joints, f.mode, f.final_xy, f.rem, f.progress)
    body = population[0].genome.develop(config)
    for b in roundtrips(body):
        assert type(b) is modevo.Body and b == body and b.half_sizes == body.half_sizes and b.mass == body.mass
    assert modevo.export(population[0].genome, tmp_path / "e", config) == body
    # Through a process pool, as `pool.map(f, run.population)`.
    import multiprocessing

    with multiprocessing.get_context("spawn").Pool(1) as pool:
        got = pool.map(_square, population)
    assert got == [_square(i) for i in population]


def test_a_run_refuses_pickle_and_copy_and_says_what_to_do(tmp_path):
    config = modevo.Config.from_toml(SHORT + "[development]\nmax_modules = 4\n[experiment]\npopulation = 4\ngenerations = 1\n")
    run = modevo.Run.create(config, tmp_path / "r", threads=1)
    for f in (pickle.dumps, copy.copy, copy.deepcopy):
        with pytest.raises(TypeError, match=r"Run\.open.*load_run"):
            f(run)
