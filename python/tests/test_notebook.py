"""What a notebook meets: reprs in Python's spelling, a Run that closes (and releases its
folder) by itself or in a `with` block, evaluations as a DataFrame."""

import math

import numpy as np
import pytest

import modevo
from conftest import TINY

SHORT = TINY.replace("generations = 2", "generations = 1").replace(
    "[development]", "[evaluation]\nsettle_time = 0.5\nduration = 1.0\n\n[development]"
)


@pytest.fixture()
def config():
    return modevo.Config.from_toml(SHORT)


def test_reprs_are_pythons(config):
    evs = modevo.evaluate(modevo.Genome.random_many(4, 3, config), config)
    for e in evs:
        r = repr(e)
        assert f"stable={e.stable}" in r and "true" not in r and "false" not in r, r
        assert f"dis={e.dis!r}" in r and f"rem={e.rem!r}" in r, r
        for f in e.failures:
            assert f"rem={f.rem!r}" in repr(f) and f"mode='{f.mode}'" in repr(f)


def test_close_releases_the_folder(config, tmp_path, cli):
    d = tmp_path / "r"
    run = modevo.Run.create(config, d, threads=1)
    p = cli("resume", d, check=False)
    assert p.returncode != 0 and "in use" in p.stderr
    run.close()
    assert run.closed and "closed" in repr(run)
    run.close()  # twice: nothing
    cli("resume", d)
    with pytest.raises(modevo.RunError, match=r"closed.*Run\.open"):
        run.advance(1)
    with pytest.raises(modevo.RunError, match="closed"):
        run.population
    assert run.dir == d


def test_a_run_is_a_context_manager(config, tmp_path, cli):
    d = tmp_path / "r"
    modevo.Run.create(config, d, threads=1).close()
    with modevo.Run.open(d) as run:
        assert run.generation == 0 and not run.closed
    assert run.closed
    with pytest.raises(KeyError):
        with modevo.Run.open(d) as run:
            raise KeyError("inside the block")
    assert run.closed
    cli("resume", d)  # the folder is free again


def test_to_dataframe(config):
    pd = pytest.importorskip("pandas")
    evs = modevo.evaluate(modevo.Genome.random_many(5, 4, config), config)
    df = modevo.to_dataframe(evs)
    assert isinstance(df, pd.DataFrame) and len(df) == 5
    a = modevo.evaluation_arrays(evs)
    for col in ("dis", "rem", "worst_progress", "stable", "modules", "joints", "failures"):
        assert np.array_equal(df[col].to_numpy(), a[col], equal_nan=True), col
    assert df["objective_1"].tolist() == [e.objectives[0] for e in evs]
    assert df["note"].tolist() == [e.note for e in evs] and set(df["engine"]) == {"mujoco"}
    long = modevo.to_dataframe(evs, failures=True)
    assert len(long) == sum(len(e.failures) for e in evs)
    for row in long.itertuples():
        f = evs[row.evaluation].failures[row.failure]
        assert (row.mode, row.joint, row.joints, row.progress, row.rem) == (f.mode, f.joint, tuple(f.joints), f.progress, f.rem)
    assert math.isclose(long.groupby("evaluation")["progress"].min().iloc[0], min(f.progress for f in evs[long["evaluation"].iloc[0]].failures))
    with pytest.raises(TypeError):
        modevo.to_dataframe(["not an evaluation"])
