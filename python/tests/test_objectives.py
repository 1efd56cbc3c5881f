"""Objectives from Python: `Run.create(..., objectives=f)` — the paper's (dis, rem) from a
callable gives the built-in run folder; resume needs the callable; other senses; errors."""

import csv
import json
import math

import numpy as np
import pytest

import modevo
from conftest import TINY

SAME = ["fronts.jsonl", "final_front.json", "final_population.json", "checkpoint.json"]
SHORT = TINY.replace("[development]", "[evaluation]\nsettle_time = 0.5\nduration = 1.0\n\n[development]")


def results(run_dir):
    """The result files, generations.csv without wall time and run counts (racing is off
    for external objectives, so only the counts of simulated runs may differ)."""
    with open(run_dir / "generations.csv") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k in ("wall_time_s", "runs_simulated", "runs_skipped"):
            r.pop(k)
    out = {"generations.csv": rows}
    for name in SAME:
        out[name] = (run_dir / name).read_text()
    for p in sorted((run_dir / "robots").rglob("*")):
        if p.is_file():
            out[str(p.relative_to(run_dir))] = p.read_text()
    return out


def paper(evaluations):
    """The paper's objectives, as the built-in task computes them."""
    return [(e.dis, e.rem) if e.stable else (math.nan, math.nan) for e in evaluations]


@pytest.fixture()
def config():
    return modevo.Config.from_toml(SHORT)


def test_a_callable_returning_dis_and_rem_writes_the_built_in_run_folder(config, tmp_path):
    built_in = modevo.Run.create(config, tmp_path / "built_in", threads=2)
    built_in.resume()
    seen = []

    def objectives(evaluations):
        seen.append(len(evaluations))
        for e in evaluations:
            # Every run's trajectory comes with it (a robot without joints has no run).
            assert e.trajectories is not None
            if e.stable and e.failures:
                assert len(e.trajectories) == 1 + len(e.failures)
        return np.array(paper(evaluations))

    run = modevo.Run.create(config, tmp_path / "external", threads=1, objectives=objectives)
    run.resume()
    built_in, external = results(tmp_path / "built_in"), results(tmp_path / "external")
    # The exports name the task whose objectives they carry; everything else is the same.
    for name in [n for n in external if n.endswith("controller.json")]:
        assert '"task": "external"' in external[name] and '"task": "paper"' in built_in[name]
        external[name] = external[name].replace('"task": "external"', '"task": "paper"')
    assert built_in == external
    assert seen[0] == 4, "generation 0: every robot"
    assert len(seen) == 3, "once per generation"
    assert 'kind = "external"' in (tmp_path / "external" / "config.toml").read_text()


def test_resume_needs_the_callable_and_then_continues_exactly(config, tmp_path, cli):
    whole = modevo.Run.create(config, tmp_path / "whole", objectives=paper)
    whole.resume()
    part = modevo.Run.create(config, tmp_path / "part", objectives=paper)
    part.advance(1)
    del part
    with pytest.raises(modevo.RunError, match="external"):
        modevo.Run.open(tmp_path / "part")
    p = cli("resume", tmp_path / "part", check=False)
    assert p.returncode == 1 and "external" in p.stderr and "panicked" not in p.stderr
    again = modevo.Run.open(tmp_path / "part", objectives=paper)
    again.resume()
    assert results(tmp_path / "whole") == results(tmp_path / "part")


def test_declared_senses_are_optimised(config, tmp_path):
    """(dis, worst progress), both maximised: the stored front is non-dominated in them."""

    def both_max(evaluations):
        return [(e.dis, e.worst_progress) if e.stable else (0.0, 0.0) for e in evaluations]

    run = modevo.Run.create(
        config, tmp_path / "r", objectives=both_max, senses=("max", "max"), names=("dis", "worst_progress")
    )
    run.resume()
    stored = json.loads((tmp_path / "r" / "final_front.json").read_text())
    front = [(i["evaluation"]["dis"], i["evaluation"]["rem"]) for i in stored]
    assert front
    for a in front:
        for b in front:
            assert not (b[0] >= a[0] and b[1] >= a[1] and b != a), f"{b} dominates {a} when both are maximised"
    for i in run.population:
        e = i.evaluation
        if e.stable:
            assert e.rem == e.worst_progress, "objective 2 is what the callable returned"
    text = (tmp_path / "r" / "config.toml").read_text()
    assert "senses" in text and "worst_progress" in text


def test_a_raising_callable_raises_its_own_exception_and_loses_only_that_generation(config, tmp_path):
    calls = {"n": 0}

    def flaky(evaluations):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyError("boom in generation 1")
        return paper(evaluations)

    run = modevo.Run.create(config, tmp_path / "r", objectives=flaky)
    with pytest.raises(KeyError, match="boom"):
        run.advance(1)
    assert run.generation == 0
    del run
    again = modevo.Run.open(tmp_path / "r", objectives=paper)
    again.resume()
    whole = modevo.Run.create(config, tmp_path / "whole", objectives=paper)
    whole.resume()
    assert results(tmp_path / "r") == results(tmp_path / "whole")


@pytest.mark.parametrize(
    "bad, error",
    [
        (lambda es: [(1.0,)] * len(es), ValueError),
        (lambda es: [(1.0, 2.0)], Exception),
        (lambda es: "no", TypeError),
        (lambda es: [(math.inf, 0.0)] * len(es), Exception),
    ],
)
def test_bad_objectives_are_refused(config, tmp_path, bad, error):
    with pytest.raises(error):
        modevo.Run.create(config, tmp_path / "r", objectives=bad)


def test_objectives_replace_only_the_paper_task(tmp_path):
    c = modevo.Config.from_toml(SHORT + '\n[task]\nkind = "damage_blind"\n')
    with pytest.raises(modevo.ConfigError, match="damage_blind"):
        modevo.Run.create(c, tmp_path / "r", objectives=paper)
    with pytest.raises(ValueError, match="callable"):
        modevo.Run.create(modevo.Config.from_toml(SHORT), tmp_path / "s", senses=("max", "min"))
    with pytest.raises(modevo.ConfigError, match="senses"):
        modevo.Run.create(modevo.Config.from_toml(SHORT), tmp_path / "t", objectives=paper, senses=("up", "min"))


def test_a_retried_advance_after_the_callable_raised_continues_the_clean_run(config, tmp_path):
    """The notebook retry loop: the failed generation is redone from the last checkpoint,
    so the run is the one an uninterrupted call gives, not one with other offspring."""
    calls = {"n": 0}

    def flaky(evaluations):
        calls["n"] += 1
        if calls["n"] == 2:
            raise RuntimeError("once, in generation 1")
        return paper(evaluations)

    run = modevo.Run.create(config, tmp_path / "r", objectives=flaky)
    failures = 0
    while run.generation < 1:
        try:
            run.advance(1)
        except RuntimeError:
            failures += 1
            assert run.generation == 0
    assert failures == 1
    population = run.population
    run.resume()
    clean = modevo.Run.create(config, tmp_path / "clean", objectives=paper)
    clean.advance(1)
    assert [i.genome for i in population] == [i.genome for i in clean.population], "other offspring"
    assert population == clean.population
    clean.resume()
    assert results(tmp_path / "r") == results(tmp_path / "clean")


def test_a_failed_create_leaves_no_folder_and_a_rerun_works(config, tmp_path):
    d = tmp_path / "new" / "run_000"
    with pytest.raises(TypeError, match="callable"):
        modevo.Run.create(config, d, objectives=5)
    assert not (tmp_path / "new").exists()

    def broken(evaluations):
        raise ValueError("a bug in generation 0")

    with pytest.raises(ValueError, match="a bug"):
        modevo.Run.create(config, d, objectives=broken)
    assert not (tmp_path / "new").exists(), "the folders it made are removed, parents too"
    # In a folder that existed, only what the run wrote goes.
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    with pytest.raises(ValueError, match="a bug"):
        modevo.Run.create(config, mine, objectives=broken)
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]
    # The rerun is not refused.
    run = modevo.Run.create(config, d, objectives=paper)
    assert run.generation == 0
    # A folder that does hold a run is refused in Python's words, never `modevo resume`'s.
    with pytest.raises(modevo.RunError) as e:
        modevo.Run.create(config, d, objectives=paper)
    assert "modevo.Run.open(dir, objectives=f)" in str(e.value) and "modevo resume" not in str(e.value)
    assert (d / "checkpoint.json").exists(), "the refused create removed nothing"


def test_an_edited_external_run_is_refused_in_pythons_words(config, tmp_path):
    d = tmp_path / "r"
    run = modevo.Run.create(config, d, objectives=paper)
    del run
    p = d / "config.toml"
    p.write_text(p.read_text().replace("duration = 1.0", "duration = 1.5"))
    with pytest.raises(modevo.RunError) as e:
        modevo.Run.open(d, objectives=paper)
    assert "modevo.Run.open(dir, objectives=f, accept_edits=True)" in str(e.value)
    assert "modevo resume" not in str(e.value)
    again = modevo.Run.open(d, objectives=paper, accept_edits=True)
    assert again.generation == 0 and "amendments" in (d / "run.json").read_text()
