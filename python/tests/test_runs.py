"""Run from Python = `modevo run`; load_run = the folder's files; the examples run."""

import csv
import json
import pathlib
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import modevo
from conftest import ROOT

# Files of a run folder that must be identical between two runs with the same results
# (generations.csv compared without its wall-time column).
SAME = ["fronts.jsonl", "final_front.json", "final_population.json", "checkpoint.json"]


def csv_rows(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        r.pop("wall_time_s")
    return rows


@pytest.fixture()
def cli_run(cli, tiny_config_path, tmp_path):
    out = tmp_path / "cli"
    cli("run", "--config", tiny_config_path, "--out", out, "-q", "--threads", 2)
    return out / "run_000"


def test_run_driven_from_python_equals_cli(cli_run, tiny_config_path, tmp_path):
    config = modevo.Config.load(tiny_config_path)
    run = modevo.Run.create(config, tmp_path / "py" / "run_000", threads=1)
    assert run.generation == 0 and not run.finished and run.generations == 2
    assert len(run.population) == 4
    rows = run.advance(1)
    assert [r["generation"] for r in rows] == [1] and run.generation == 1
    # A fresh handle on the folder continues it (a notebook restarted, or a cell run
    # again): the older handle, superseded, refuses to write.
    old = run
    run = modevo.Run.open(run.dir, threads=2)
    with pytest.raises(modevo.RunError, match="opened again in this process"):
        old.advance(1)
    del old
    rest = run.resume()
    assert [r["generation"] for r in rest] == [2] and run.finished
    assert run.advance(1) == []
    py_dir = pathlib.Path(run.dir)
    for f in SAME:
        assert (py_dir / f).read_bytes() == (cli_run / f).read_bytes(), f
    assert csv_rows(py_dir / "generations.csv") == csv_rows(cli_run / "generations.csv")
    assert run.seed == json.loads((cli_run / "run.json").read_text())["seed"]


def test_extend_a_finished_run(cli_run, tmp_path):
    import shutil

    d = tmp_path / "copy"
    shutil.copytree(cli_run, d)
    run = modevo.Run.open(d)
    run.set_generations(3)
    assert [r["generation"] for r in run.resume()] == [3]
    with pytest.raises(modevo.RunError, match="below"):
        run.set_generations(1)


def test_load_run_equals_the_csv(cli_run):
    data = modevo.load_run(cli_run)
    df = data.generations
    assert isinstance(df, pd.DataFrame)
    with open(cli_run / "generations.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(df) == len(rows)
    for col in rows[0]:
        want = [float(r[col]) for r in rows]
        got = df[col].astype(float).tolist()
        if col == "wall_time_s":  # written with 3 decimals
            assert got == pytest.approx(want, abs=5e-4)
        else:
            assert got == want, col
    fronts = data.fronts
    lines = [json.loads(x) for x in (cli_run / "fronts.jsonl").read_text().splitlines()]
    assert len(fronts) == len(lines)
    assert fronts["dis"].tolist() == [x["dis"] for x in lines]
    assert fronts["rem"].tolist() == [x["rem"] for x in lines]
    assert fronts["generation"].tolist() == [x["generation"] for x in lines]
    assert fronts["genome"].iloc[0] == modevo.Genome.from_json(json.dumps(lines[0]["genome"]))
    assert data.info["seed"] == json.loads((cli_run / "run.json").read_text())["seed"]
    assert data.config.to_dict()["experiment"]["population"] == 4


def test_load_experiment_stacks_runs(cli, tiny_config_path, tmp_path):
    out = tmp_path / "exp"
    cli("run", "--config", tiny_config_path, "--out", out, "-q", "--runs", 2, "--generations", 1)
    exp = modevo.load_experiment(out)
    assert len(exp.runs) == 2
    assert sorted(set(exp.generations["run"])) == ["run_000", "run_001"]
    assert len(exp.generations) == sum(len(r.generations) for r in exp.runs)
    assert list(exp.generations.columns)[0] == "run"


def test_load_run_without_pandas(cli_run, monkeypatch):
    from modevo import runs

    monkeypatch.setattr(runs, "_pd", None)
    data = modevo.load_run(cli_run)
    assert isinstance(data.generations, dict)
    assert isinstance(data.generations["hypervolume"], np.ndarray)
    assert data.generations["generation"].dtype == np.int64


def run_example(name, *args):
    return subprocess.run(
        [sys.executable, str(ROOT / "examples" / "python" / name), *map(str, args)],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )


def test_pymoo_example_runs_and_is_reproducible(tmp_path):
    sys.path.insert(0, str(ROOT / "examples" / "python"))
    try:
        import pymoo_problem
    finally:
        sys.path.pop(0)
    config = modevo.Config.load(ROOT / "configs" / "quick.toml")
    a = pymoo_problem.solve(config, population=6, generations=2, seed=3)
    b = pymoo_problem.solve(config, population=6, generations=2, seed=3, threads=1)
    assert len(np.atleast_2d(a.F)) > 0
    assert np.array_equal(a.F, b.F)
    p = run_example("pymoo_problem.py", "--population", 6, "--generations", 1)
    assert p.returncode == 0, p.stderr
    assert "front of" in p.stdout


def test_quick_example_draws_fig3a(tmp_path, tiny_config_path):
    p = run_example("evolve_quick.py", "--config", tiny_config_path, "--out", tmp_path / "q", "--generations", 1)
    assert p.returncode == 0, p.stderr
    png = tmp_path / "q" / "fig3a.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "generation   1" in p.stdout


def test_a_study_run_and_resumed_from_python_equals_the_cli(cli, tiny_config_path, tmp_path):
    study = tmp_path / "study.toml"
    study.write_text(
        f'[study]\nname = "tiny"\nbase = "{tiny_config_path.name}"\nruns = 1\n\n'
        '[conditions.paper]\n\n[conditions.blind.task]\nkind = "damage_blind"\n'
    )
    cli("study", study, "--out", tmp_path / "cli", "-q")
    # One array index (condition-major over the conditions in name order, blind then
    # paper: index 1 is paper's run 0) ...
    done = modevo.run_study(study, tmp_path / "py", threads=1, array_index=1)
    assert done == [(tmp_path / "py" / "paper" / "run_000", "finished")]
    # ... then the rest, continued from the folder as `modevo resume` does.
    done = modevo.resume_study(tmp_path / "py", threads=2)
    assert [d.relative_to(tmp_path / "py").as_posix() for d, _ in done] == ["blind/run_000", "paper/run_000"]
    assert all(status == "finished" for _, status in done)
    for run in ["paper/run_000", "blind/run_000"]:
        py_dir, cli_dir = tmp_path / "py" / run, tmp_path / "cli" / run
        for f in SAME:
            assert (py_dir / f).read_bytes() == (cli_dir / f).read_bytes(), (run, f)
        assert csv_rows(py_dir / "generations.csv") == csv_rows(cli_dir / "generations.csv")
    with pytest.raises(modevo.RunError, match="array index 2 is out of range"):
        modevo.run_study(study, tmp_path / "py", array_index=2)
    with pytest.raises(modevo.RunError, match="not a study folder|study.json"):
        modevo.resume_study(tmp_path / "cli" / "paper")
