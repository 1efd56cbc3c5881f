"""evaluate() from Python is `modevo eval --json`, bit for bit, for any thread count."""

import threading
import time

import numpy as np
import pytest

import modevo
from conftest import ROOT, cli_json

FIELDS = ["dis", "rem", "stable", "note", "start", "intact_final", "direction", "target"]


def as_cli(e: modevo.Evaluation) -> dict:
    """An Evaluation in the shape of `modevo eval --json` (format 2: a failure names its mode
    and every joint; `joint` is the joint's number, or "a+b" for a pair)."""
    d = {k: getattr(e, k) for k in FIELDS}
    for k in ["start", "intact_final", "direction", "target"]:
        d[k] = list(d[k])
    d["failures"] = [
        {
            "mode": f.mode,
            "joints": list(f.joints),
            "joint": f.joints[0] if len(f.joints) == 1 else "+".join(map(str, f.joints)),
            "final": list(f.final_xy),
            "rem": f.rem,
            "progress": f.progress,
        }
        for f in e.failures
    ]
    return d


@pytest.fixture(scope="module")
def genomes(tmp_path_factory, quick_config_path):
    """Three random robots with joints, saved as files for the CLI."""
    config = modevo.Config.load(quick_config_path)
    out = tmp_path_factory.mktemp("genomes")
    picked = []
    for g in modevo.Genome.random_many(12, 5, config):
        if g.develop(config).joints >= 2:
            path = out / f"g{len(picked)}.json"
            g.save(path)
            picked.append((g, path))
        if len(picked) == 3:
            break
    assert len(picked) == 3
    return picked


@pytest.mark.parametrize("threads", [1, 2])
def test_evaluate_equals_cli_json(cli, genomes, quick_config_path, threads):
    config = modevo.Config.load(quick_config_path)
    evals = modevo.evaluate([g for g, _ in genomes], config, threads=threads)
    assert len(evals) == len(genomes)
    for e, (_, path) in zip(evals, genomes):
        want = cli_json(cli, "eval", path, "--config", quick_config_path, "--json", "--threads", threads)
        got = as_cli(e)
        for k in FIELDS + ["failures"]:
            assert got[k] == want[k], k  # floats compared exactly: JSON round-trips them


def test_thread_counts_agree(genomes, quick_config_path):
    config = modevo.Config.load(quick_config_path)
    gs = [g for g, _ in genomes]
    one = [e.to_dict() for e in modevo.evaluate(gs, config, threads=1)]
    for d in one:
        d.pop("wall_time_s")
    for t in [2, 8]:
        other = [e.to_dict() for e in modevo.evaluate(gs, config, threads=t)]
        for d in other:
            d.pop("wall_time_s")
        assert other == one


def test_trajectory_arrays(genomes, quick_config_path):
    config = modevo.Config.load(quick_config_path)
    g, _ = genomes[0]
    [e] = modevo.evaluate(g, config, trajectory=True)
    ts = e.trajectories
    assert len(ts) == 1 + len(e.failures)
    assert [(t["mode"], t["joints"]) for t in ts[1:]] == [(f.mode, f.joints) for f in e.failures]
    intact = ts[0]["path"]
    assert isinstance(intact, np.ndarray) and intact.dtype == np.float64 and intact.shape[1] == 4
    # The intact run ends where the evaluation says it does.
    assert intact[-1, 1:3].tolist() == list(e.intact_final)
    assert np.all(np.diff(intact[:, 0]) > 0)
    [plain] = modevo.evaluate(g, config)
    assert plain.trajectories is None and plain.dis == e.dis


def test_trajectory_equals_cli_csv(cli, genomes, quick_config_path, tmp_path):
    config = modevo.Config.load(quick_config_path)
    g, path = genomes[1]
    [e] = modevo.evaluate(g, config, trajectory=True)
    csv = tmp_path / "t.csv"
    cli("eval", path, "--config", quick_config_path, "--trajectory", csv)
    rows = [line.split(",") for line in csv.read_text().splitlines()[1:]]
    intact = np.array([[float(x) for x in r[2:]] for r in rows if r[0] == "intact"])
    assert e.trajectories[0]["run"] == "intact"
    assert np.array_equal(intact, e.trajectories[0]["path"])


def test_rapier_engine(cli, genomes, quick_config_path):
    config = modevo.Config.load(quick_config_path)
    g, path = genomes[0]
    [e] = modevo.evaluate(g, config, engine="rapier")
    want = cli_json(cli, "eval", path, "--config", quick_config_path, "--json", "--engine", "rapier")
    assert e.dis == want["dis"] and e.rem == want["rem"]
    with pytest.raises(modevo.ModevoError, match="unknown engine"):
        modevo.evaluate(g, config, engine="bullet")


def test_gil_is_released_during_evaluate(genomes, quick_config_path):
    """A Python thread keeps running while evaluate() simulates on one worker."""
    config = modevo.Config.load(quick_config_path)
    gs = [g for g, _ in genomes] * 2
    ticks = []
    done = threading.Event()

    def ticker():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.005)

    t = threading.Thread(target=ticker)
    t0 = time.perf_counter()
    t.start()
    modevo.evaluate(gs, config, threads=1)
    t1 = time.perf_counter()
    done.set()
    t.join()
    during = [x for x in ticks if t0 < x < t1]
    # With the GIL held for the whole call the ticker could not tick during it at all.
    assert t1 - t0 > 0.1
    assert len(during) >= 5, f"{len(during)} ticks in {t1 - t0:.2f} s"


def test_replicates_exposed(genomes, quick_config_path):
    d = modevo.Config.load(quick_config_path).to_dict()
    d["evaluation"]["replicates"] = 3
    d["evaluation"]["aggregate"] = "median"
    config = modevo.Config.from_dict(d)
    g, _ = genomes[0]
    [e] = modevo.evaluate(g, config)
    assert len(e.replicates) == 3
    assert sorted(r["dis"] for r in e.replicates)[1] == e.dis  # the median of three
    [w] = modevo.evaluate(g, config.replace(evaluation__aggregate="worst"))
    assert min(r["dis"] for r in w.replicates) == w.dis  # the worst of three


def test_terrain_reaches_python_evaluate(cli, genomes, tmp_path):
    """A config's `[environment]` (here a rugged field) is the ground Python evaluates on,
    bit for bit as `modevo eval --json`, and it is not the flat floor's result."""
    base = (ROOT / "configs" / "quick.toml").read_text()
    rugged = tmp_path / "rugged.toml"
    rugged.write_text(base + '\n[environment]\nterrain = "rugged"\namplitude = 0.04\n')
    g, path = genomes[0]
    on_field = modevo.evaluate([g], modevo.Config.load(rugged), threads=1)[0]
    flat = modevo.evaluate([g], modevo.Config.load(ROOT / "configs" / "quick.toml"), threads=1)[0]
    want = cli_json(cli, "eval", path, "--config", rugged, "--json")
    got = as_cli(on_field)
    for k in ["dis", "rem", "intact_final"]:
        assert got[k] == want[k], k
    assert on_field.intact_final != flat.intact_final


def test_current_mujoco_engine(cli, genomes, quick_config_path, tmp_path):
    """engine="mujoco-4" (and a config's [physics] engine) evaluate in the current MuJoCo,
    exactly as `modevo eval --engine mujoco-4`; the Env runs and renders in it too."""
    config = modevo.Config.load(quick_config_path)
    g, path = genomes[0]
    [e] = modevo.evaluate(g, config, engine="mujoco-4")
    want = cli_json(cli, "eval", path, "--config", quick_config_path, "--json", "--engine", "mujoco-4")
    assert e.engine == "mujoco-4"
    assert e.dis == want["dis"] and e.rem == want["rem"]
    [by_config] = modevo.evaluate(g, modevo.Config.load(quick_config_path, **{"physics.engine": "mujoco-4"}))
    assert by_config.engine == "mujoco-4"
    assert (by_config.dis, by_config.rem) == (e.dis, e.rem)
    env = modevo.Env(g, modevo.Config.load(quick_config_path, **{"physics.engine": "mujoco-4"}), render_mode="rgb_array")
    env.reset()
    frame = env.render()
    assert frame.shape[2] == 3 and frame.std() > 1.0
