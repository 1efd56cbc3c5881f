"""Bad input raises a Python exception carrying the CLI's message; nothing aborts."""

import pytest

import modevo


def cli_error(cli, *args) -> str:
    p = cli(*args, check=False)
    assert p.returncode == 1, p.stderr
    line = p.stderr.strip()
    assert line.startswith("error: ")
    return line[len("error: "):]


def test_malformed_genome(cli, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format_version": 1, "nodes": [}')
    with pytest.raises(modevo.GenomeError) as e:
        modevo.Genome.load(bad)
    assert str(e.value) == cli_error(cli, "eval", bad)
    assert str(bad) in str(e.value)
    with pytest.raises(modevo.GenomeError):
        modevo.Genome.from_json("[]")


def test_invalid_genome_values(cli, tmp_path):
    g = modevo.Genome.random(1)
    text = g.to_json().replace('"freq_range": [', '"freq_range": [-5.0, ', 1)
    bad = tmp_path / "bad_values.json"
    bad.write_text(text)
    with pytest.raises(modevo.ModevoError) as e:
        modevo.Genome.load(bad)
    assert str(e.value) == cli_error(cli, "eval", bad)


def test_unknown_config_key(cli, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[experiment]\npopulaton = 12\n")
    with pytest.raises(modevo.ConfigError) as e:
        modevo.Config.load(bad)
    assert str(e.value) == cli_error(cli, "run", "--config", bad, "--out", tmp_path / "out")
    assert "populaton" in str(e.value) and str(bad) in str(e.value)


def test_bad_config_value(cli, tmp_path):
    bad = tmp_path / "bad_value.toml"
    bad.write_text("[experiment]\npopulation = 1\n")
    with pytest.raises(modevo.ConfigError) as e:
        modevo.Config.load(bad)
    assert str(e.value) == cli_error(cli, "run", "--config", bad, "--out", tmp_path / "out")
    assert "experiment.population" in str(e.value)
    with pytest.raises(modevo.ConfigError, match="experiment.population"):
        modevo.Config.from_dict({"experiment": {"population": 1}})
    with pytest.raises(modevo.ConfigError, match="nonsense"):
        modevo.Config.from_dict({"nonsense": {}})


def test_missing_files(cli, tmp_path):
    missing = tmp_path / "nope.json"
    with pytest.raises(modevo.GenomeError) as e:
        modevo.Genome.load(missing)
    assert str(e.value) == cli_error(cli, "eval", missing)
    # The OS error once, not once per cause that quotes it.
    assert str(e.value).count("No such file or directory") == 1, str(e.value)
    with pytest.raises(modevo.ConfigError) as e:
        modevo.Config.load(tmp_path / "nope.toml")
    assert str(e.value) == cli_error(cli, "eval", missing, "--config", tmp_path / "nope.toml")
    with pytest.raises(modevo.RunError) as e:
        modevo.load_run(tmp_path)
    assert str(e.value) == cli_error(cli, "report", tmp_path, "--out", tmp_path / "r")
    with pytest.raises(modevo.RunError) as e:
        modevo.Run.open(tmp_path)
    # `modevo resume` also takes experiment folders, so its message adds "and holds none".
    assert cli_error(cli, "resume", tmp_path).startswith(str(e.value).replace(": is", " is"))


def test_wrong_types_are_type_errors():
    with pytest.raises(TypeError):
        modevo.evaluate(["not a genome"])
    with pytest.raises(TypeError):
        modevo.Genome.random("seed")


def test_rapier_refuses_locked_joints(cli, tmp_path):
    g = modevo.Genome.random(2)
    g.save(tmp_path / "g.json")
    config = tmp_path / "locked.toml"
    config.write_text('[evaluation]\nfailure_modes = ["locked"]\n')
    with pytest.raises(modevo.ConfigError) as e:
        modevo.evaluate(g, modevo.Config.load(config), engine="rapier")
    assert "evaluation.failure_modes" in str(e.value)
    assert cli_error(cli, "eval", tmp_path / "g.json", "--config", config, "--engine", "rapier") == f"{config}: {e.value}"


def test_one_hierarchy_each_class_a_python_built_in_too():
    assert issubclass(modevo.ConfigError, modevo.ModevoError) and issubclass(modevo.ConfigError, ValueError)
    assert issubclass(modevo.GenomeError, modevo.ModevoError) and issubclass(modevo.GenomeError, ValueError)
    assert issubclass(modevo.RunError, modevo.ModevoError) and issubclass(modevo.RunError, RuntimeError)
    for cls, parent in [
        (modevo.ConfigFileNotFoundError, modevo.ConfigError),
        (modevo.GenomeFileNotFoundError, modevo.GenomeError),
        (modevo.RunFolderNotFoundError, modevo.RunError),
    ]:
        assert issubclass(cls, FileNotFoundError) and issubclass(cls, parent)
    # Bad input is a ValueError whatever its kind, and still a ModevoError.
    with pytest.raises(ValueError):
        modevo.Genome.from_json("[]")
    with pytest.raises(ValueError):
        modevo.Config(**{"experiment.population": 1})
    with pytest.raises(modevo.ConfigError, match="nope"):
        modevo.evaluate(modevo.Genome.random(1), engine="nope")


def test_missing_files_are_file_not_found_errors(tmp_path):
    with pytest.raises(FileNotFoundError) as e:
        modevo.Genome.load(tmp_path / "nope.json")
    assert isinstance(e.value, modevo.GenomeError) and "nope.json" in str(e.value)
    with pytest.raises(FileNotFoundError) as e:
        modevo.Config.load(tmp_path / "nope.toml")
    assert isinstance(e.value, modevo.ConfigError)
    for call in (
        lambda: modevo.load_run(tmp_path / "nothing"),
        lambda: modevo.Run.open(tmp_path / "nothing"),
        lambda: modevo.Run.open(tmp_path / "nothing", objectives=lambda es: []),
    ):
        with pytest.raises(FileNotFoundError) as e:
            call()
        assert isinstance(e.value, modevo.RunError), repr(e.value)
    # An existing folder that is not a run is no missing file.
    with pytest.raises(modevo.RunError) as e:
        modevo.Run.open(tmp_path)
    assert not isinstance(e.value, FileNotFoundError)


def test_a_non_finite_override_names_its_key():
    with pytest.raises(modevo.ConfigError, match=r"evaluation\.duration.*nan"):
        modevo.Config(**{"evaluation.duration": float("nan")})
    with pytest.raises(modevo.ConfigError, match=r"evaluation__settle_time.*inf"):
        modevo.Config.default().replace(evaluation__settle_time=float("inf"))
    d = modevo.Config.default().to_dict()
    d["evaluation"]["duration"] = float("nan")
    with pytest.raises(modevo.ConfigError, match=r"evaluation\.duration = nan"):
        modevo.Config.from_dict(d)


def test_task_and_environment_overrides():
    c = modevo.Config(**{"task.kind": "damage_blind"})
    assert c.to_dict()["task"]["kind"] == "damage_blind"
    c = modevo.Config(task__kind="heading", task__heading=90.0)
    assert c.to_dict()["task"] == {"kind": "heading", "heading": 90.0}
    c = modevo.Config(**{"environment.terrain": "slope", "environment.angle": 5.0, "environment.direction": 0.0})
    assert c.to_dict()["environment"]["terrain"] == "slope"
    assert modevo.Config().to_dict().get("task", {"kind": "paper"})["kind"] == "paper"
    with pytest.raises(modevo.ConfigError, match=r"no section \[tsk\]"):
        modevo.Config(**{"tsk.kind": "paper"})


def test_senses_take_only_the_documented_spellings(tmp_path):
    c = modevo.Config(**{"experiment.population": 4})
    for bad in ("maximize", "maximise", "MAX", "minimise"):
        with pytest.raises(modevo.ConfigError, match=r"senses.*\"max\" or \"min\""):
            modevo.Run.create(c, tmp_path / bad, objectives=lambda es: [], senses=(bad, "min"))
        assert not (tmp_path / bad).exists()
