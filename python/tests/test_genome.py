"""Genomes and configs: round trips, seeded operators, the CLI's genomes and bodies."""

import json

import pytest

import modevo


def test_random_is_the_cli_random(cli, quick_config_path, tmp_path):
    config = modevo.Config.load(quick_config_path)
    p = cli("random", "--seed", 11, "--count", 3, "--out", tmp_path, "--config", quick_config_path)
    mine = modevo.Genome.random_many(3, 11, config)
    assert mine[0] == modevo.Genome.random(11, config)
    lines = p.stdout.splitlines()
    for k, g in enumerate(mine):
        assert g == modevo.Genome.load(tmp_path / f"genome_{k:03}.json")
        body = g.develop(config)
        assert f": {body.modules} modules, {body.joints} joints," in lines[k]
        assert g.to_mjcf(config, name=f"random_11_{k:03}") == (tmp_path / f"robot_{k:03}.xml").read_text()


def test_json_round_trips(tmp_path):
    g = modevo.Genome.random(3)
    assert modevo.Genome.from_json(g.to_json()) == g
    path = tmp_path / "g.json"
    g.save(path)
    assert modevo.Genome.load(path) == g
    assert modevo.Genome.from_json(path.read_text()) == g
    # The file is the CLI's format: a JSON object with the format version.
    assert json.loads(path.read_text())["format_version"] >= 1


def test_operators_are_seeded():
    a, b = modevo.Genome.random(1), modevo.Genome.random(2)
    assert a.mutate(5) == a.mutate(5)
    assert a.crossover(b, 9) == a.crossover(b, 9)
    assert a.graft(b, 4) == a.graft(b, 4)
    # Different seeds explore: over a few seeds some mutation changes the genome.
    assert any(a.mutate(s) != a for s in range(10))
    c1, c2 = a.crossover(b, 9)
    assert isinstance(c1, modevo.Genome) and isinstance(c2, modevo.Genome)


def test_body_summary():
    config = modevo.Config()
    g = modevo.Genome.random(1, config)
    body = g.develop(config)
    assert body.joints == body.modules - 1
    assert len(body.half_sizes) == body.modules
    # Density × volume, summed.
    density = config.to_dict()["physics"]["density"]
    mass = sum(8 * x * y * z * density for x, y, z in body.half_sizes)
    assert body.mass == pytest.approx(mass, rel=1e-12)


def test_config_round_trips(quick_config_path):
    c = modevo.Config.load(quick_config_path)
    assert modevo.Config.from_toml(c.to_toml()) == c
    assert modevo.Config.from_dict(c.to_dict()) == c
    assert c.to_dict()["experiment"]["population"] == 12
    assert modevo.Config.default() == modevo.Config()
    assert modevo.Config() != c


def test_export_writes_the_cli_files(cli, quick_config_path, tmp_path):
    config = modevo.Config.load(quick_config_path)
    g = modevo.Genome.random(2, config)
    g.save(tmp_path / "robot.json")
    cli("export", tmp_path / "robot.json", "--out", tmp_path / "cli", "--config", quick_config_path)
    body = modevo.export(g, tmp_path / "py", config, name="robot")
    assert body.modules == g.develop(config).modules
    for f in ["robot.xml", "controller.json", "genome.json"]:
        assert (tmp_path / "py" / f).read_text() == (tmp_path / "cli" / f).read_text(), f


def test_render_writes_the_cli_png(cli, tmp_path):
    g = modevo.Genome.random(4)
    g.save(tmp_path / "g.json")
    modevo.render(g, tmp_path / "py.png", width=160, height=120)
    cli("render", tmp_path / "g.json", "--out", tmp_path / "cli.png", "--width", 160, "--height", 120)
    png = (tmp_path / "py.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert png == (tmp_path / "cli.png").read_bytes()
