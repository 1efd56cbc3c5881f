"""modevo.Env (Gymnasium) and evaluate's failures/arrays: check_env passes; driven by modevo's
own controller the Env reproduces evaluate's dis and every failure's progress bit for bit."""

import pathlib
import subprocess
import sys

import numpy as np
import pytest

import modevo

gymnasium = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
MODES = ["passive", "weak", "locked", "limb_loss", "sensor_loss"]


@pytest.fixture(scope="module")
def walker():
    return modevo.Genome.load(ROOT / "tests" / "golden" / "walker_genome.json")


@pytest.fixture(scope="module")
def short():
    return modevo.Config(
        **{"evaluation.duration": 0.8, "evaluation.settle_time": 0.4, "evaluation.failure_modes": MODES}
    )


@pytest.fixture(scope="module")
def evaluation(walker, short):
    [e] = modevo.evaluate([walker], short, threads=1)
    assert e.stable and len(e.failures) == len(MODES) * e.joints
    return e


def same(a, b):
    """Equal evaluations but the wall time."""
    da, db = a.to_dict(), b.to_dict()
    da.pop("wall_time_s"), db.pop("wall_time_s")
    return da == db


def bits(x):
    return np.float64(x).tobytes()


def test_check_env_passes(walker, short):
    check_env(modevo.Env(walker, short, render_mode="rgb_array"), skip_render_check=False)
    check_env(modevo.Env(walker, short, failure=1, mode="limb_loss"))
    check_env(modevo.Env(walker, short, failure=[0, 2], action="torque"))


def test_intact_env_with_modevos_controller_is_evaluate(walker, short, evaluation):
    env = modevo.Env(walker, short)
    total, info = modevo.rollout(env)
    assert bits(info["dis"]) == bits(evaluation.dis)
    assert list(info["final_xy"]) == list(evaluation.intact_final)
    assert list(info["direction"]) == list(evaluation.direction)
    assert info["stable"] and info["time"] == pytest.approx(0.8)
    # The rewards telescope to the progress along the intact direction (= dis here).
    assert total == pytest.approx(evaluation.dis, abs=1e-12)
    # A second episode on the same Env (reset) is the same run.
    total2, info2 = modevo.rollout(env)
    assert bits(info2["dis"]) == bits(evaluation.dis) and total2 == total


@pytest.mark.parametrize("mode", MODES)
def test_every_failure_env_is_evaluates_failure(walker, short, evaluation, mode):
    for f in [f for f in evaluation.failures if f.mode == mode]:
        env = modevo.Env(walker, short, failure=f.joints, mode=mode)
        assert env.failure == (mode, f.joints)
        _, info = modevo.rollout(env)
        assert bits(info["progress"]) == bits(f.progress), (mode, f.joints)
        assert bits(info["rem"]) == bits(f.rem), (mode, f.joints)
        assert list(info["final_xy"]) == list(f.final_xy), (mode, f.joints)


def test_observation_layout_and_the_law(walker, short):
    env = modevo.Env(walker, short, failure=2, mode="sensor_loss")
    obs, info = env.reset(seed=3)
    assert obs.dtype == np.float64 and obs.shape == env.observation_space.shape
    lay = env.observation_layout()
    assert obs[lay["global"]][0] == 0.0 and np.all(obs[lay["global"]][1:] == 0.0)
    # Module 3 (beyond joint 2) is blind: its readings and slots are zeros.
    assert np.all(obs[lay["raw"][3]] == 0.0) and np.all(obs[lay["slots"][3]] == 0.0)
    # The root sees gravity about (0, 0, -1) in its frame when settled.
    root = obs[lay["raw"][0]]
    assert np.linalg.norm(root[3:6]) == pytest.approx(1.0, abs=1e-6)
    # Before the law: a constant command is cut by the speed-torque law and the clamp.
    big = np.full(env.action_space.shape, 1e3)
    _, _, _, _, info = env.step(big)
    limit = env.action_space.high.max()
    assert np.all(np.abs(info["torques"]) <= limit) and np.any(info["torques"] != 1e3)
    # After the law ("torque"): applied as given, clamped to the limit.
    env = modevo.Env(walker, short, action="torque")
    env.reset()
    a = np.linspace(-0.5, 0.5, env.joints)
    _, _, _, _, info = env.step(a)  # (joints,) is held over the period
    assert info["torques"].shape == (env.substeps, env.joints)
    assert np.all(info["torques"] == a)


def test_heading_reward_and_termination(walker, short, evaluation):
    env = modevo.Env(walker, short, heading=(0.0, 3.0))
    assert env.heading == (0.0, 1.0)
    policy = env.modevo_policy()
    obs, _ = env.reset()
    total, steps, done = 0.0, 0, False
    while not done:
        obs, r, terminated, truncated, info = env.step(policy.act(obs))
        total, steps, done = total + r, steps + 1, terminated or truncated
    assert truncated and not terminated and steps == env.periods
    dy = info["final_xy"][1] - info["start"][1]
    assert total == pytest.approx(dy, abs=1e-12)
    with pytest.raises(ValueError, match="over"):
        env.step(env.action_space.sample())


def test_bad_arguments_are_refused(walker, short, evaluation):
    n = evaluation.joints
    with pytest.raises(ValueError, match="does not exist"):
        modevo.Env(walker, short, failure=n)
    with pytest.raises(ValueError, match="named twice"):
        modevo.Env(walker, short, failure=[1, 1])
    with pytest.raises(ValueError, match="unknown failure mode"):
        modevo.Env(walker, short, failure=0, mode="broken")
    with pytest.raises(ValueError, match="needs a failure"):
        modevo.Env(walker, short, mode="weak")
    with pytest.raises(ValueError, match="negative"):
        modevo.Env(walker, short, failure=-1)
    with pytest.raises(ValueError, match="action="):
        modevo.Env(walker, short, action="velocity")
    with pytest.raises(ValueError, match="render_mode"):
        modevo.Env(walker, short, render_mode="human")
    env = modevo.Env(walker, short)
    env.reset()
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(n + 1))
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.full(n, np.nan))


def test_render_is_a_nonblank_rgb_image(walker, short):
    env = modevo.Env(walker, short, render_mode="rgb_array", width=160, height=120)
    env.reset()
    img = env.render()
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    assert img.std() > 5 and len(np.unique(img.reshape(-1, 3), axis=0)) > 50
    for _ in range(20):
        env.step(np.zeros(env.joints))
    assert not np.array_equal(env.render(), img), "the robot moved"
    assert modevo.Env(walker, short).render() is None


def test_evaluate_failures_choose_the_runs(walker, short, evaluation):
    n = evaluation.joints
    # The config's whole set, spelled out, is the default evaluation bit for bit.
    spelled = modevo.evaluate([walker], short, threads=1, failures=[(m, j) for m in MODES for j in range(n)])
    assert same(spelled[0], evaluation)
    assert same(modevo.evaluate([walker], short, threads=1, failures="all")[0], evaluation)
    # A subset: the same runs, in the given order; rem the worst of them.
    [e] = modevo.evaluate([walker], short, threads=1, failures=[3, ("weak", 1)])
    full = {(f.mode, tuple(f.joints)): f for f in evaluation.failures}
    want = [full[(m, (3,))] for m in MODES] + [full[("weak", (1,))]]
    assert [(f.mode, f.joints, f.progress, f.rem) for f in e.failures] == [
        (f.mode, f.joints, f.progress, f.rem) for f in want
    ]
    assert e.dis == evaluation.dis and e.rem == max(f.rem for f in want) * (1.5 if e.dis < 0.2 else 1.0)
    # A pair, and a callable of the joint count.
    [p] = modevo.evaluate([walker], short, threads=1, failures=[("passive", [0, 1])])
    assert [(f.mode, f.joints) for f in p.failures] == [("passive", [0, 1])]
    [c] = modevo.evaluate([walker], short, threads=1, failures=lambda joints: [("passive", joints - 1)])
    assert [(f.mode, f.joints) for f in c.failures] == [("passive", [n - 1])]
    assert c.failures[0].progress == full[("passive", (n - 1,))].progress


def test_evaluate_failures_are_validated(walker, short, evaluation):
    n = evaluation.joints
    with pytest.raises(ValueError, match=f"genome 0.*joint {n} does not exist"):
        modevo.evaluate([walker, walker], short, failures=[n])
    with pytest.raises(ValueError, match="unknown failure mode"):
        modevo.evaluate([walker], short, failures=[("stuck", 0)])
    with pytest.raises(ValueError, match="named twice"):
        modevo.evaluate([walker], short, failures=[[2, 2]])
    with pytest.raises(ValueError, match='"all"'):
        modevo.evaluate([walker], short, failures="every")
    with pytest.raises(TypeError):
        modevo.evaluate([walker], short, failures=[1.5])
    with pytest.raises(ZeroDivisionError):
        modevo.evaluate([walker], short, failures=lambda j: 1 / 0)


def test_evaluate_returns_arrays(walker, short, evaluation):
    genomes = [walker, modevo.Genome.random(1, short), walker]
    es, a = modevo.evaluate(genomes, short, threads=1, arrays=True)
    assert all(same(x, y) for x, y in zip(es, modevo.evaluate(genomes, short, threads=1)))
    assert a["dis"].dtype == np.float64 and a["dis"].shape == (3,)
    np.testing.assert_array_equal(a["dis"], [e.dis for e in es])
    np.testing.assert_array_equal(a["rem"], [e.rem for e in es])
    np.testing.assert_array_equal(a["worst_progress"], [e.worst_progress for e in es])
    np.testing.assert_array_equal(a["objectives"], [e.objectives for e in es])
    np.testing.assert_array_equal(a["stable"], [e.stable for e in es])
    np.testing.assert_array_equal(a["joints"], [e.joints for e in es])
    width = max(len(e.failures) for e in es)
    assert a["progress"].shape == (3, width)
    for row, e in zip(a["progress"], es):
        k = len(e.failures) if e.stable else 0
        np.testing.assert_array_equal(row[:k], [f.progress for f in e.failures][:k])
        assert np.all(np.isnan(row[k:]))
    b = modevo.evaluation_arrays(es)
    assert set(b) == set(a) and all(np.array_equal(a[k], b[k], equal_nan=True) for k in a)


def test_import_error_names_the_extra():
    code = (
        "import sys; sys.modules['gymnasium'] = None\n"
        "import modevo\n"
        "try:\n    modevo.Env\nexcept ImportError as e:\n    print(e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "modevo[gym]" in out


def test_policy_search_example_runs(tmp_path):
    p = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "python" / "policy_search.py"), "--iterations", "6", "--out", tmp_path],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    assert "modevo's controller" in p.stdout and "best" in p.stdout
