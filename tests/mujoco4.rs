//! The current MuJoCo as an engine (`[physics] engine = "mujoco-4"`, `--engine mujoco-4`):
//! everything that simulates runs on it — every damage mode (locked joints included),
//! every terrain kind, replicates, racing and the toppling guard, experiments that resume
//! exactly whatever the thread count, repertoires and recovery, renders and the 3-D player
//! — and the run folder records the engine and its exact version, which `resume` checks.
//! Bit-for-bit reproduction by the reference driver is tests/export.rs's; the engine
//! running its own library beside MuJoCo 2.2 is crates/mujoco4/tests/coexist.rs's.

mod common;

use common::cli::{assert_clean_failure, eval_json, modevo, ok};
use common::run_folder::{config, full_run, run_results};
use common::tools::pinned_mujoco;
use modevo::experiment::{Run, RunStatus};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

const WALKER: &str = "tests/golden/walker_genome.json";

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const SHORT: &str =
    "[physics]\nengine = \"mujoco-4\"\n[evaluation]\nsettle_time = 0.5\nduration = 1.0\n";

/// Every damage mode, locked joints included, gives a finite resilience profile on
/// mujoco-4, as on MuJoCo 2.2, and the two engines' intact distances agree within 10 %.
#[test]
fn every_damage_mode_runs_on_mujoco_4() {
    let t = tempfile::tempdir().unwrap();
    let c = write(t.path(), "c.toml", SHORT);
    let run = |engine: &str| -> serde_json::Value {
        let out = ok(&modevo(&[
            "damage",
            WALKER,
            "--config",
            s(&c),
            "--engine",
            engine,
            "--json",
        ]));
        serde_json::from_str(&out).unwrap()
    };
    let (m4, m22) = (run("mujoco-4"), run("mujoco"));
    assert_eq!(m4["stable"], true, "{m4}");
    let modes = m4["summary"].as_array().expect("a summary per mode");
    assert_eq!(modes.len(), 5, "{m4}");
    for m in modes {
        let text = m.to_string();
        assert!(!text.contains("null") && !text.contains("NaN"), "{text}");
        assert_eq!(m["runs"], 6, "{text}");
    }
    let rows = m4["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 30);
    assert!(rows
        .iter()
        .all(|r| r["rem"].as_f64().is_some_and(f64::is_finite)));
    let (a, b) = (m4["dis"].as_f64().unwrap(), m22["dis"].as_f64().unwrap());
    assert!(
        a > 0.05 && (a - b).abs() < 0.1 * b,
        "mujoco-4 {a} vs 2.2 {b}"
    );
}

/// Every terrain kind, replicates and the toppling guard evaluate on mujoco-4: the walker
/// is valid on flat ground, a slope, a rugged field and steps, under worst-of-3
/// replicates with the guard; the tower topples and the guard says so.
#[test]
fn terrains_replicates_and_the_toppling_guard_on_mujoco_4() {
    let t = tempfile::tempdir().unwrap();
    for (name, env) in [
        ("flat", "terrain = \"flat\""),
        ("slope", "terrain = \"slope\"\nangle = 5.0"),
        ("rugged", "terrain = \"rugged\""),
        ("steps", "terrain = \"steps\""),
    ] {
        let c = write(
            t.path(),
            &format!("{name}.toml"),
            &format!(
                "{SHORT}replicates = 3\naggregate = \"worst\"\nmax_com_drop = 0.05\n[environment]\n{env}\n"
            ),
        );
        let (code, v) = eval_json(Path::new(WALKER), &c, &[]);
        assert_eq!(v["engine"], "mujoco-4");
        assert_eq!(code, Some(0), "{name}: {v}");
        assert_eq!(v["stable"], true, "{name}: {v}");
        assert_eq!(v["replicates"].as_array().unwrap().len(), 3, "{name}");
        if name == "flat" {
            let (code, v) = eval_json(Path::new("tests/golden/tower_genome.json"), &c, &[]);
            assert_ne!(code, Some(0));
            assert!(v["note"].as_str().unwrap().contains("toppled"), "{v}");
        }
    }
}

/// An experiment on mujoco-4 with racing gives the same run folder as without it, on 1
/// and 2 threads, and one stopped after a generation and resumed ends identical to one run
/// straight through. Its run.json names the engine and version; a run folder whose
/// record names another version is refused by `resume`.
#[test]
fn experiments_on_mujoco_4_race_resume_exactly_and_record_the_version() {
    let text = format!(
        "{}{SHORT}",
        common::run_folder::TINY_TOML
            .replace("[evaluation]\nsettle_time = 0.5\nduration = 1.0\n", "")
    );
    let t = tempfile::tempdir().unwrap();
    let (off, on1, on2) = (
        t.path().join("off"),
        t.path().join("on1"),
        t.path().join("on2"),
    );
    common::in_pool(2, || full_run(&config(&text, false), &off));
    common::in_pool(1, || full_run(&config(&text, true), &on1));
    common::in_pool(2, || full_run(&config(&text, true), &on2));
    let reference = run_results(&off, false);
    assert_eq!(reference, run_results(&on1, false), "racing, 1 thread");
    assert_eq!(reference, run_results(&on2, false), "racing, 2 threads");
    // Stopped after generation 1, resumed to the end.
    let resumed = t.path().join("resumed");
    let mut c = config(&text, true);
    let total = c.experiment.generations;
    c.experiment.generations = 1;
    {
        let mut run = Run::create(&c, 0, &resumed).unwrap();
        assert_eq!(
            run.advance(&AtomicBool::new(false), |_| {}).unwrap(),
            RunStatus::Finished
        );
    }
    let (mut run, _) = Run::open(&resumed).unwrap();
    run.set_generations(total).unwrap();
    assert_eq!(
        run.advance(&AtomicBool::new(false), |_| {}).unwrap(),
        RunStatus::Finished
    );
    assert_eq!(
        run_results(&on2, true),
        run_results(&resumed, true),
        "resumed"
    );
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(off.join("run.json")).unwrap()).unwrap();
    let seal = record.to_string();
    assert!(seal.contains("\"engine\":\"mujoco-4\""), "{seal}");
    assert!(
        seal.contains(&format!("\"engine_version\":\"{}\"", pinned_mujoco())),
        "{seal}"
    );
    // Another version in the record: resume refuses and names both.
    let path = off.join("run.json");
    let edited = std::fs::read_to_string(&path)
        .unwrap()
        .replace(&format!("\"{}\"", pinned_mujoco()), "\"4.0.0\"");
    std::fs::write(&path, edited).unwrap();
    let o = modevo(&["resume", s(&off)]);
    assert_clean_failure(&o, "4.0.0");
    assert!(
        String::from_utf8_lossy(&o.stderr).contains(&pinned_mujoco()),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A repertoire, recovery, a render and the 3-D player of a robot, all on mujoco-4.
#[test]
fn repertoire_recovery_render_and_player_on_mujoco_4() {
    let t = tempfile::tempdir().unwrap();
    let c = write(t.path(), "c.toml", SHORT);
    let rep = t.path().join("rep");
    ok(&modevo(&[
        "repertoire",
        WALKER,
        "--config",
        s(&c),
        "--out",
        s(&rep),
        "--evaluations",
        "24",
        "--initial",
        "16",
        "--batch",
        "8",
        "--bins",
        "4",
    ]));
    let out = ok(&modevo(&[
        "recover",
        s(&rep),
        "--fail",
        "0",
        "--max-trials",
        "3",
        "--json",
    ]));
    assert!(out.contains("\"trials\""), "{out}");
    let png = t.path().join("walker.png");
    ok(&modevo(&[
        "render",
        WALKER,
        "--config",
        s(&c),
        "--out",
        s(&png),
        "--width",
        "96",
        "--height",
        "72",
    ]));
    assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    let page = t.path().join("walker.html");
    ok(&modevo(&[
        "view",
        WALKER,
        "--config",
        s(&c),
        "--out",
        s(&page),
    ]));
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(
        html.contains("evaluation (mujoco-4)"),
        "the page names the engine"
    );
}
