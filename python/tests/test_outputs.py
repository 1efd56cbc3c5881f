"""Honest outputs: trajectories named by their run, no placeholder numbers for invalid
robots, and `Evaluation.to_dict()` = `modevo eval --json` field for field."""

import json
import math

import numpy as np
import pytest

import modevo
from conftest import ROOT, cli_json

GOLDEN = ROOT / "tests" / "golden"
# Short runs; the toppling guard makes the tall robots invalid.
SHORT = "[evaluation]\nsettle_time = 0.5\nduration = 1.0\n"
GUARDED = SHORT + "max_com_drop = 0.02\n"


@pytest.fixture(scope="module")
def configs(tmp_path_factory):
    d = tmp_path_factory.mktemp("configs")
    out = {}
    for name, text in [("short", SHORT), ("guarded", GUARDED), ("replicated", SHORT + "replicates = 3\n")]:
        (d / f"{name}.toml").write_text(text)
        out[name] = d / f"{name}.toml"
    return out


def cli_trajectories(cli, genome, config, tmp_path):
    csv = tmp_path / "t.csv"
    cli("eval", genome, "--config", config, "--trajectory", csv, check=False)
    runs = {}
    for line in csv.read_text().splitlines()[1:]:
        run, joint, *xs = line.split(",")
        runs.setdefault((run, joint), []).append([float(x) for x in xs])
    return {k: np.array(v) for k, v in runs.items()}


def test_toppled_robot_trajectories_name_their_runs(cli, configs, tmp_path):
    """A toppled robot has no failures but every run's path: each says which run it is."""
    g = modevo.Genome.load(GOLDEN / "quick_front_genome.json")
    [e] = modevo.evaluate(g, modevo.Config.load(configs["guarded"]), trajectory=True)
    assert not e.stable and e.failures == []
    ts = e.trajectories
    assert len(ts) == 1 + e.joints
    assert [t["run"] for t in ts] == ["intact"] + ["damaged"] * e.joints
    assert ts[0]["mode"] is None and ts[0]["joints"] == [] and ts[0]["label"] == ("intact", "")
    assert [t["joints"] for t in ts[1:]] == [[j] for j in range(e.joints)]
    assert all(t["mode"] == "passive" for t in ts[1:])
    # The same paths, under the same labels, as `eval --trajectory` writes.
    want = cli_trajectories(cli, GOLDEN / "quick_front_genome.json", configs["guarded"], tmp_path)
    assert {t["label"]: t["path"].tolist() for t in ts} == {k: v.tolist() for k, v in want.items()}


def test_pair_failures_are_labelled(configs, tmp_path):
    config = modevo.Config.load(configs["short"], **{"evaluation.pairs": True, "evaluation.failure_modes": ["passive", "weak"]})
    g = modevo.Genome.load(GOLDEN / "quick_front_genome.json")
    [e] = modevo.evaluate(g, config, trajectory=True)
    damaged = [(t["mode"], tuple(t["joints"])) for t in e.trajectories[1:]]
    assert damaged == [(f.mode, tuple(f.joints)) for f in e.failures]
    assert ("weak", (0, 1)) in damaged


def test_invalid_robot_has_no_placeholders(configs):
    g = modevo.Genome.load(GOLDEN / "tower_genome.json")
    [e] = modevo.evaluate(g, modevo.Config.load(configs["guarded"]))
    assert not e.stable and "toppled" in e.note
    assert math.isnan(e.dis) and math.isnan(e.rem) and math.isnan(e.worst_progress)
    assert e.intact_final is None and e.direction is None and e.target is None
    assert e.start is not None  # it did settle: the start is real
    # What NSGA-II ranks by keeps modevo's worst values.
    assert e.objectives == (0.0, modevo.UNSTABLE_REM)
    d = e.to_dict()
    assert d["dis"] is None and d["rem"] is None and d["nominal"]["rem"] is None
    json.dumps(d, allow_nan=False)  # strict JSON: no NaN


def test_jointless_robot_has_an_empty_trajectory_list(configs):
    config = modevo.Config.load(configs["short"], **{"development.max_modules": 1})
    g = modevo.Genome.load(GOLDEN / "walker_genome.json")
    [e] = modevo.evaluate(g, config, trajectory=True)
    assert e.joints == 0 and e.stable
    assert e.trajectories == []
    assert e.dis == 0.0 and e.start == e.intact_final


# The placeholders of `eval --json` for an invalid robot that `to_dict` gives as None.
PLACEHOLDERS = {"dis": 0.0, "rem": 1e9, "intact_final": [0.0, 0.0], "direction": [1.0, 0.0], "target": [0.0, 0.0]}


@pytest.mark.parametrize("genome", ["walker_genome", "tower_genome", "quick_front_genome"])
@pytest.mark.parametrize("config", ["short", "guarded", "replicated"])
def test_to_dict_equals_cli_json(cli, configs, genome, config):
    path = GOLDEN / f"{genome}.json"
    [e] = modevo.evaluate(modevo.Genome.load(path), modevo.Config.load(configs[config]))
    want = json.loads(cli("eval", path, "--config", configs[config], "--json", check=False).stdout)
    got = e.to_dict()
    assert got.pop("wall_time_s") > 0 and want.pop("wall_time_s") > 0
    assert set(got) == set(want)
    if not e.stable:
        # The documented difference: placeholders are None here.
        for k, v in PLACEHOLDERS.items():
            assert got[k] is None and want[k] == v, k
            got[k] = want[k]
        for k in ["dis", "rem", "worst_progress"]:
            assert got["nominal"][k] is None
            got["nominal"][k] = want["nominal"][k]
        for r, w in zip(got.get("replicates", []), want.get("replicates", [])):
            if not r["stable"]:
                r.update({k: w[k] for k in ["dis", "rem", "worst_progress"]})
        if "spread" in got and got["aggregate"]["invalid_replicate"] is not None:
            got["spread"] = want["spread"]
    assert got == want  # floats compared exactly


def test_replay_pairs_paths_by_run(cli, configs, tmp_path):
    """`modevo replay` of a toppled robot shows its damaged runs, named by their run."""
    out = tmp_path / "replay"
    cli("replay", GOLDEN / "quick_front_genome.json", "--config", configs["guarded"], "--out", out, check=False)
    rows = [line.split(",") for line in (out / "trajectories.csv").read_text().splitlines()[1:]]
    runs = sorted({(r[0], r[1], r[2]) for r in rows})
    assert runs == [("damaged", "passive", str(j)) for j in range(3)] + [("intact", "", "")]
    summary = json.loads((out / "replay.json").read_text())
    assert [r["joints"] for r in summary["damaged_runs"]] == [[0], [1], [2]]
