//! Terrain end to end (`[environment]`, docs/config.md): every kind runs through the CLI —
//! run, resume, report, export → the reference driver, render — flat ground written out is
//! the default's bits, and bad sections are refused with the file and key. The physics of
//! the terrain in both engines is checked in tests/physics.rs.

mod common;

use common::cli::{assert_clean_failure, eval_json, modevo, ok, text};
use common::tools::mujoco_222_python;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A tiny experiment on the recommended physics: 4 robots, 1 generation, 1 s runs.
const TINY: &str = r#"
[experiment]
name = "tiny"
seed = 3
runs = 1
population = 4
generations = 1
threads = 1
[physics]
friction_model = "stick"
contacts = "stiff"
joint_limits = "stiff"
[evaluation]
settle_time = 0.5
duration = 1.0
[development]
max_modules = 6
"#;

/// The `[environment]` of every terrain kind; the file kind reads `map.csv` beside it.
fn environments() -> Vec<(&'static str, &'static str)> {
    vec![
        ("slope", "terrain = \"slope\"\nangle = 8\ndirection = 30\n"),
        (
            "rugged",
            "terrain = \"rugged\"\namplitude = 0.03\nsize = 3\n",
        ),
        (
            "steps",
            "terrain = \"steps\"\nheight = 0.02\nstart = 0.15\n",
        ),
        (
            "file",
            "terrain = \"file\"\npath = \"map.csv\"\nsize = [3, 2]\nheight = 0.01\n",
        ),
    ]
}

/// A CSV height map of 21 × 31 points: a ridge along y and a bump (values × 0.01 m).
fn write_map(dir: &Path) {
    let mut csv = String::from("# heights, first row the far (+y) edge\n");
    for r in 0..21 {
        let row: Vec<String> = (0..31)
            .map(|c| {
                let (x, y) = (c as f64 / 30.0 * 3.0 - 1.5, 1.0 - r as f64 / 20.0 * 2.0);
                format!(
                    "{:.4}",
                    2.0 * (3.0 * x).sin().abs() + 3.0 * (-(x * x + y * y) * 4.0).exp()
                )
            })
            .collect();
        csv.push_str(&row.join(","));
        csv.push('\n');
    }
    std::fs::write(dir.join("map.csv"), csv).unwrap();
}

fn config(dir: &Path, name: &str, environment: &str) -> PathBuf {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, format!("{TINY}[environment]\n{environment}")).unwrap();
    path
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The run files that results live in (not timings or locks).
fn results(run: &Path) -> Vec<(String, String)> {
    ["fronts.jsonl", "final_front.json", "final_population.json"]
        .iter()
        .map(|f| (f.to_string(), read(&run.join(f))))
        .collect()
}

/// Exports `genome` under `config` into `export` and drives it with the reference driver
/// run by `python`: the driver's JSON.
fn export_and_drive(
    genome: &Path,
    config: &Path,
    export: &Path,
    python: &Path,
) -> serde_json::Value {
    ok(&modevo(&[
        "export",
        genome.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
        "--out",
        export.to_str().unwrap(),
    ]));
    let d = Command::new(python)
        .args(["python/modevo_drive.py", export.to_str().unwrap()])
        .output()
        .unwrap();
    serde_json::from_slice(&d.stdout).unwrap_or_else(|e| {
        panic!(
            "{}: {e}: {}",
            export.display(),
            String::from_utf8_lossy(&d.stderr)
        )
    })
}

/// Every kind: a run of 1 generation resumed to 2 equals a run of 2; the run folder's
/// config records the terrain; the report is written; the front robot's export carries the
/// ground (robot.xml and, for a field, terrain.bin) and the reference driver reproduces
/// `modevo eval` on it bit for bit on MuJoCo 2.2.2 (without MuJoCo 2.2.2's Python the test
/// fails and says so);
/// a render shows the ground (it differs from flat ground's).
#[test]
fn every_terrain_runs_resumes_reports_exports_and_renders() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    write_map(dir);
    let py222 = mujoco_222_python();
    let flat = config(dir, "flat", "terrain = \"flat\"\n");
    let genome = PathBuf::from("tests/golden/walker_genome.json");
    let flat_png = dir.join("flat.png");
    ok(&modevo(&[
        "render",
        genome.to_str().unwrap(),
        "--config",
        flat.to_str().unwrap(),
        "--out",
        flat_png.to_str().unwrap(),
    ]));
    for (kind, env) in environments() {
        let cfg = config(dir, kind, env);
        let resumed = dir.join(format!("{kind}_resumed"));
        let straight = dir.join(format!("{kind}_straight"));
        let run = |out: &Path, gens: &str| {
            ok(&modevo(&[
                "run",
                "--config",
                cfg.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--generations",
                gens,
                "-q",
            ]))
        };
        run(&resumed, "1");
        let r0 = resumed.join("run_000");
        ok(&modevo(&[
            "resume",
            r0.to_str().unwrap(),
            "--generations",
            "2",
            "-q",
        ]));
        run(&straight, "2");
        assert_eq!(
            results(&r0),
            results(&straight.join("run_000")),
            "{kind}: resumed ≠ uninterrupted"
        );
        let written = read(&r0.join("config.toml"));
        assert!(
            written.contains(&format!("[environment]\nterrain = \"{kind}\"")),
            "{kind}: {written}"
        );
        // The report says which ground it was.
        let report = dir.join(format!("{kind}_report"));
        ok(&modevo(&[
            "report",
            r0.to_str().unwrap(),
            "--out",
            report.to_str().unwrap(),
            "--luck-checks",
            "1",
        ]));
        let summary = read(&report.join("summary.md"));
        assert!(
            summary.contains(&format!("terrain {kind}")),
            "{kind}: {summary}"
        );
        // Export the walker on this ground and drive it from the files alone.
        let export = dir.join(format!("{kind}_export"));
        let theirs = export_and_drive(&genome, &cfg, &export, &py222);
        let xml = read(&export.join("robot.xml"));
        let field = matches!(kind, "rugged" | "file");
        assert_eq!(export.join("terrain.bin").is_file(), field, "{kind}");
        let marker = match kind {
            "slope" => "zaxis=",
            "steps" => "name=\"step1\"",
            _ => "type=\"hfield\"",
        };
        assert!(xml.contains(marker), "{kind}: {xml}");
        let (code, mine) = eval_json(&genome, &cfg, &[]);
        assert_eq!(code, Some(0), "{kind}: {mine}");
        let (a, b) = (
            mine["dis"].as_f64().unwrap(),
            theirs["dis"].as_f64().unwrap(),
        );
        eprintln!(
            "{kind}: modevo dis {a}, driver dis {b} ({})",
            py222.display()
        );
        for k in ["dis", "rem", "failures"] {
            assert_eq!(mine[k], theirs[k], "{kind}: `{k}` differs on MuJoCo 2.2.2");
        }
        // A render on this ground is not the flat one.
        let png = dir.join(format!("{kind}.png"));
        ok(&modevo(&[
            "render",
            genome.to_str().unwrap(),
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            png.to_str().unwrap(),
        ]));
        assert_ne!(
            std::fs::read(&png).unwrap(),
            std::fs::read(&flat_png).unwrap(),
            "{kind}"
        );
        if kind == "rugged" {
            let art = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("terrain_rugged.png");
            std::fs::copy(&png, art).unwrap();
        }
    }
}

/// `[environment] terrain = "flat"` written out is the same evaluation, bit for bit, as no
/// section at all, and in both engines.
#[test]
fn flat_ground_written_out_is_the_default() {
    let tmp = tempfile::tempdir().unwrap();
    let with = config(tmp.path(), "with", "terrain = \"flat\"\n");
    let without = tmp.path().join("without.toml");
    std::fs::write(&without, TINY).unwrap();
    let genome = Path::new("tests/golden/walker_genome.json");
    for engine in [&[][..], &["--engine", "rapier"][..]] {
        let (_, a) = eval_json(genome, &with, engine);
        let (_, b) = eval_json(genome, &without, engine);
        for k in ["dis", "rem", "failures"] {
            assert_eq!(a[k], b[k], "{engine:?} {k}");
        }
    }
}

/// The toppling guard measures the centre of mass's height above the ground under it, not
/// world z: the walker sliding down a 30° slope drops far more than the guard's 5 cm in
/// world z and is not toppled; the tower falling over on a 3° slope or a rugged field is;
/// and the reference driver judges all three alike.
#[test]
fn the_toppling_guard_measures_height_above_the_ground() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let guarded = TINY.replace("[evaluation]\n", "[evaluation]\nmax_com_drop = 0.05\n");
    let py222 = mujoco_222_python();
    for (name, environment, genome, toppled) in [
        ("steep", "slope\"\nangle = 30", "walker", false),
        ("gentle", "slope\"\nangle = 3", "tower", true),
        // The note's drop (to the mm) holds the field's height at both ends.
        (
            "rugged",
            "rugged\"\namplitude = 0.03\nsize = 3",
            "tower",
            true,
        ),
    ] {
        let cfg = dir.join(format!("{name}.toml"));
        std::fs::write(
            &cfg,
            format!("{guarded}[environment]\nterrain = \"{environment}\n"),
        )
        .unwrap();
        let genome = format!("tests/golden/{genome}_genome.json");
        let genome = Path::new(&genome);
        let csv = dir.join(format!("{name}.csv"));
        let (code, mine) = eval_json(genome, &cfg, &["--trajectory", csv.to_str().unwrap()]);
        // An invalid robot's evaluation exits 2.
        assert_eq!(code, Some(if toppled { 2 } else { 0 }), "{name}: {mine}");
        let note = mine["note"].as_str().unwrap_or("");
        assert_eq!(note.starts_with("toppled"), toppled, "{name}: {mine}");
        assert_eq!(mine["stable"], !toppled, "{name}: {mine}");
        // The intact run's centre of mass in world z: far below its start either way.
        let z: Vec<f64> = read(&csv)
            .lines()
            .skip(1)
            .filter(|l| l.starts_with("intact,"))
            .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
            .collect();
        let world_drop = z[0] - z[z.len() - 1];
        assert!(world_drop > 0.05, "{name}: world drop {world_drop}");
        let export = dir.join(format!("{name}_export"));
        let theirs = export_and_drive(genome, &cfg, &export, &py222);
        assert_eq!(theirs["stable"], mine["stable"], "{name}: {theirs}");
        for k in ["dis", "rem", "note", "failures"] {
            assert_eq!(mine[k], theirs[k], "{name}: `{k}` differs on MuJoCo 2.2.2");
        }
    }
}

/// Bad `[environment]` sections: exit 1, the file, the key and the reason, no panic.
#[test]
fn bad_environments_name_the_file_and_key() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("flat.csv"), "1,1\n1,1\n").unwrap();
    std::fs::write(tmp.path().join("ragged.csv"), "1,2,3\n1,2\n").unwrap();
    std::fs::write(tmp.path().join("map.png"), b"not a png").unwrap();
    let cases = [
        ("terrain = \"lava\"\n", "lava"),
        ("terrain = \"slope\"\nangel = 5\n", "angel"),
        ("terrain = \"slope\"\nangle = 75\n", "environment.angle"),
        (
            "terrain = \"rugged\"\namplitude = -1\n",
            "environment.amplitude",
        ),
        (
            "terrain = \"rugged\"\nresolution = 0.001\nsize = 50\n",
            "environment.resolution",
        ),
        ("terrain = \"steps\"\ncount = 0\n", "environment.count"),
        (
            "terrain = \"file\"\npath = \"nope.csv\"\nsize = [2, 2]\n",
            "nope.csv",
        ),
        (
            "terrain = \"file\"\npath = \"flat.csv\"\nsize = [2, 2]\n",
            "flat",
        ),
        (
            "terrain = \"file\"\npath = \"ragged.csv\"\nsize = [2, 2]\n",
            "line 2",
        ),
        (
            "terrain = \"file\"\npath = \"map.png\"\nsize = [2, 2]\n",
            "PNG",
        ),
        ("terrain = \"file\"\npath = \"flat.csv\"\n", "size"),
    ];
    let genome = "tests/golden/walker_genome.json";
    for (i, (env, needle)) in cases.iter().enumerate() {
        let cfg = config(tmp.path(), &format!("bad{i}"), env);
        let o = modevo(&["eval", genome, "--config", cfg.to_str().unwrap()]);
        assert_clean_failure(&o, needle);
        let (_, err) = text(&o);
        assert!(err.contains(&format!("bad{i}.toml")), "{env}: {err}");
    }
}
