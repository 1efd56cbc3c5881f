//! Tasks (`[task]`, crates/evolve/src/task): the built-ins end to end — racing on and off identical, any
//! thread count, kill -9 and resume — the explicit choice of failing joints, and a task
//! registered from code. The paper task's bit-identity with the code before tasks is
//! tests/golden_runs.rs.

mod common;

use common::cli::{assert_clean_failure, kill_after, modevo, ok};
use common::run_folder::{costs, full_run, on_and_off_identical, run_results, TINY_TOML};
use modevo::config::Config;
use modevo::eval::{evaluate, FailureMode, Robot};
use modevo::genome::Genome;
use modevo::sim::mujoco::MujocoBackend;
use modevo::task::{self, Measured, ObjectiveParams, Objectives, Task, TaskConfig, TaskRef};
use rand::{Rng, SeedableRng};
use std::path::Path;

/// Big enough that racing stops robots (tests/racing.rs's SMALL, one generation less).
const SMALL: &str = r#"
[experiment]
name = "small"
seed = 3
runs = 1
population = 8
generations = 4
[evaluation]
settle_time = 0.5
duration = 1.5
[development]
max_modules = 6
"#;

fn with_task(text: &str, task: &str) -> String {
    format!("{text}\n[task]\n{task}\n")
}

fn walker() -> (Genome, Config) {
    let g = Genome::load(Path::new("tests/golden/walker_genome.json")).unwrap();
    let c =
        Config::from_toml("[evaluation]\nsettle_time = 0.5\nduration = 2.0\n", "short").unwrap();
    (g, c)
}

#[test]
fn heading_racing_on_and_off_identical_for_1_and_2_threads() {
    on_and_off_identical(
        &with_task(SMALL, "kind = \"heading\"\nheading = 90"),
        &[1, 2],
        true,
    );
}

#[test]
fn damage_blind_racing_on_and_off_identical_and_no_failure_run() {
    let text = with_task(SMALL, "kind = \"damage_blind\"");
    on_and_off_identical(&text, &[1, 2], false);
    // Only intact runs: one per robot simulated, none cut.
    let t = tempfile::tempdir().unwrap();
    let c = Config::from_toml(&text, "blind").unwrap();
    full_run(&c, t.path());
    let pop: Vec<serde_json::Value> = serde_json::from_str(
        &std::fs::read_to_string(t.path().join("final_population.json")).unwrap(),
    )
    .unwrap();
    for ind in &pop {
        let e = &ind["evaluation"];
        assert_eq!(e["failures"].as_array().unwrap().len(), 0, "{e}");
        if e["stable"].as_bool().unwrap() {
            let (dis, rem) = (e["dis"].as_f64().unwrap(), e["rem"].as_f64().unwrap());
            let own = (1.0 - dis).abs() * if dis < 0.2 { 1.5 } else { 1.0 };
            assert!(
                (rem - own).abs() < 1e-9,
                "rem {rem} is the intact run's own: {own}"
            );
        }
    }
    let csv = std::fs::read_to_string(t.path().join("generations.csv")).unwrap();
    let evaluations: Vec<u64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    let c = costs(t.path());
    for (g, ((sim, _), n)) in c.iter().zip(evaluations.windows(2)).enumerate() {
        assert!(
            *sim <= n[1] - n[0],
            "generation {}: {sim} runs for {} robots",
            g + 1,
            n[1] - n[0]
        );
    }
}

/// The same robot under the three built-in tasks: damage_blind runs no failure, heading
/// 0° along a robot's own direction is the paper's distance, and the invalid values
/// follow the task.
#[test]
fn built_in_tasks_score_the_same_runs_differently() {
    let (g, c) = walker();
    let robot = Robot::develop(&g, &c.develop());
    let mut p = c.protocol();
    let paper = evaluate(&MujocoBackend, std::slice::from_ref(&robot), &p).remove(0);
    assert!(paper.stable && paper.failures.len() == robot.body.joints.len());
    p.task = TaskRef::new(task::DamageBlind);
    let blind = evaluate(&MujocoBackend, std::slice::from_ref(&robot), &p).remove(0);
    assert_eq!(blind.dis, paper.dis, "the same intact run");
    assert!(blind.failures.is_empty());
    let d = paper.direction;
    let deg = d[1].atan2(d[0]).to_degrees();
    p.task = TaskConfig {
        kind: "heading".into(),
        heading: Some(deg),
        ..TaskConfig::default()
    }
    .build()
    .unwrap();
    let h = evaluate(&MujocoBackend, std::slice::from_ref(&robot), &p).remove(0);
    assert!(
        (h.dis - paper.dis).abs() < 1e-9,
        "{} vs {}",
        h.dis,
        paper.dis
    );
    for (a, b) in h.failures.iter().zip(&paper.failures) {
        assert!((a.progress - b.progress).abs() < 1e-9);
    }
    // Walking the other way: negative progress.
    p.task = TaskRef::new(task::Heading::degrees(deg + 180.0));
    let back = evaluate(&MujocoBackend, std::slice::from_ref(&robot), &p).remove(0);
    assert!((back.dis + paper.dis).abs() < 1e-9);
}

#[test]
fn damage_blind_run_survives_kill_9_and_resumes_to_the_same_files() {
    let t = tempfile::tempdir().unwrap();
    let cfg = t.path().join("blind.toml");
    let toml = with_task(
        &TINY_TOML
            .replace("population = 4", "population = 6")
            .replace("generations = 3", "generations = 8"),
        "kind = \"damage_blind\"",
    );
    std::fs::write(&cfg, toml).unwrap();
    let c = cfg.to_str().unwrap();
    let reference = t.path().join("reference");
    let start = std::time::Instant::now();
    ok(&modevo(&[
        "run",
        "--config",
        c,
        "--out",
        reference.to_str().unwrap(),
        "--quiet",
    ]));
    let whole = start.elapsed();
    let expected = run_results(&reference.join("run_000"), true);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(26);
    let mut kills = 0;
    for k in 0..3 {
        let out = t.path().join(format!("killed_{k}"));
        let o = out.to_str().unwrap();
        let at = whole.mul_f64(rng.random_range(0.1..0.8));
        if !kill_after(&["run", "--config", c, "--out", o, "--threads", "2"], at) {
            kills += 1;
        }
        if out.join("run_000").exists() {
            ok(&modevo(&["resume", o, "--threads", "1", "--quiet"]));
        } else {
            ok(&modevo(&["run", "--config", c, "--out", o, "--quiet"]));
        }
        assert!(
            run_results(&out.join("run_000"), true) == expected,
            "killed after {at:?}: differs from the uninterrupted run"
        );
    }
    assert!(kills >= 1, "no kill landed before the end ({whole:?})");
    // status and report take the folder.
    ok(&modevo(&["status", reference.to_str().unwrap()]));
    let rep = t.path().join("report");
    ok(&modevo(&[
        "report",
        reference.to_str().unwrap(),
        "--out",
        rep.to_str().unwrap(),
    ]));
    assert!(rep.join("summary.md").exists());
    // Its robots are measured under the damage they never saw: `modevo damage` and
    // crossval run the configured failures.
    let run = reference.join("run_000");
    let genome = run.join("robots/front_00/genome.json");
    let cfg_in_run = run.join("config.toml");
    let out = ok(&modevo(&[
        "damage",
        genome.to_str().unwrap(),
        "--config",
        cfg_in_run.to_str().unwrap(),
        "--modes",
        "passive",
        "--json",
    ]));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let joints = Robot::develop(
        &Genome::load(&genome).unwrap(),
        &Config::load(&cfg_in_run).unwrap().develop(),
    )
    .body
    .joints
    .len();
    assert_eq!(v["rows"].as_array().unwrap().len(), joints, "{v}");
    let cv = t.path().join("crossval");
    let out = ok(&modevo(&[
        "crossval",
        run.to_str().unwrap(),
        "--out",
        cv.to_str().unwrap(),
        "--json",
    ]));
    assert!(out.contains("spearman") || out.contains("rho"), "{out}");
}

#[test]
fn a_damage_blind_experiment_runs_on_slurm() {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(
        t.path().join("blind.toml"),
        with_task(TINY_TOML, "kind = \"damage_blind\""),
    )
    .unwrap();
    let o = common::cli::submit_task_0(t.path(), "blind.toml", "out");
    assert_eq!(ok(&o).trim(), "4242");
    let log = std::fs::read_to_string(t.path().join("out/task.log")).unwrap();
    let run = t.path().join("out/run_000");
    assert!(run.join("final_front.json").is_file(), "{log}");
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(config.contains("kind = \"damage_blind\""), "{config}");
}

#[test]
fn failure_choice_is_explicit_and_validated() {
    let t = tempfile::tempdir().unwrap();
    let bad = [
        ("failure_modes = []", "evaluation.failure_modes"),
        ("failure_joints = []", "evaluation.failure_joints"),
        ("failure_joints = [1, 1]", "names a joint twice"),
        ("failure_joints = \"some\"", "unknown joint choice"),
        (
            "failure_joints = { sample = 0, seed = 1 }",
            "sample must be at least 1",
        ),
    ];
    let bad_tasks = [
        ("kind = \"heading\"", "task.heading"),
        ("kind = \"paper\"\nheading = 3", "task.heading"),
        ("kind = \"heading\"\nheading = 1e9", "task.heading"),
        ("kind = \"walk_far\"", "unknown task \"walk_far\""),
        ("kind = \"paper\"\nspeed = 2", "unknown field"),
    ];
    let cases = bad
        .iter()
        .map(|(l, n)| ("evaluation", l, n))
        .chain(bad_tasks.iter().map(|(l, n)| ("task", l, n)));
    for (section, line, needle) in cases {
        let p = t.path().join("bad.toml");
        std::fs::write(&p, format!("[{section}]\n{line}\n")).unwrap();
        let o = modevo(&[
            "run",
            "--config",
            p.to_str().unwrap(),
            "--out",
            t.path().join("x").to_str().unwrap(),
        ]);
        assert_clean_failure(&o, needle);
    }
    // A list and a sample choose those joints, in every mode.
    let (g, mut c) = walker();
    let robot = Robot::develop(&g, &c.develop());
    let n = robot.body.joints.len();
    assert!(n >= 3, "the walker has {n} joints");
    c.evaluation.failure_modes = vec![FailureMode::Passive, FailureMode::Weak];
    c.evaluation.failure_joints = modevo::eval::JointChoice::List(vec![2, 0, 99]);
    let e = evaluate(&MujocoBackend, std::slice::from_ref(&robot), &c.protocol()).remove(0);
    let runs: Vec<(FailureMode, Vec<usize>)> = e
        .failures
        .iter()
        .map(|f| (f.mode, f.joints.clone()))
        .collect();
    use FailureMode::*;
    assert_eq!(
        runs,
        vec![
            (Passive, vec![2]),
            (Passive, vec![0]),
            (Weak, vec![2]),
            (Weak, vec![0])
        ]
    );
    c.evaluation.failure_joints = modevo::eval::JointChoice::Sample { sample: 2, seed: 4 };
    let e = evaluate(&MujocoBackend, std::slice::from_ref(&robot), &c.protocol()).remove(0);
    assert_eq!(e.failures.len(), 4);
}

/// A task of a user's own, in a few lines: the distance along +x, and the worst damaged
/// run's sideways drift (minimised). It gives no bound, so racing is off for it.
struct Straight;

impl Task for Straight {
    fn name(&self) -> &str {
        "straight"
    }

    fn score(&self, m: &Measured, p: &ObjectiveParams) -> Objectives {
        let mut o = task::Paper.score(m, p);
        o.dis = m.intact[0] - m.start[0];
        o.rem = m
            .failures
            .iter()
            .map(|(_, e)| (e[1] - m.start[1]).abs())
            .fold(0.0, f64::max);
        o
    }

    fn invalid(&self) -> [f64; 2] {
        [-1e9, 1e9]
    }
}

#[test]
fn a_registered_task_runs_resumes_and_is_refused_by_the_cli() {
    task::register("straight", |_| Ok(TaskRef::new(Straight))).unwrap();
    assert!(task::register("paper", |_| Ok(TaskRef::new(Straight))).is_err());
    let text = with_task(TINY_TOML, "kind = \"straight\"");
    let c = Config::from_toml(&text, "straight").unwrap();
    assert!(!c.protocol().task.races());
    let t = tempfile::tempdir().unwrap();
    let whole = t.path().join("whole");
    full_run(&c, &whole);
    let pop = std::fs::read_to_string(whole.join("final_population.json")).unwrap();
    let pop: Vec<serde_json::Value> = serde_json::from_str(&pop).unwrap();
    for ind in &pop {
        let e = &ind["evaluation"];
        if e["stable"].as_bool().unwrap() {
            let dx = e["intact_final"][0].as_f64().unwrap() - e["start"][0].as_f64().unwrap();
            assert_eq!(e["dis"].as_f64().unwrap(), dx);
        }
    }
    // Nothing was cut: every simulated run is the full protocol's or a reused robot's.
    let racing_off = Config {
        experiment: modevo::config::ExperimentConfig {
            racing: false,
            ..c.experiment.clone()
        },
        ..c.clone()
    };
    let off = t.path().join("off");
    full_run(&racing_off, &off);
    assert_eq!(run_results(&whole, false), run_results(&off, false));
    // Interrupted after generation 1 and resumed: the same files.
    let part = t.path().join("part");
    let mut run = modevo::experiment::Run::create(&c, 0, &part).unwrap();
    run.set_generations(1).unwrap();
    run.advance(&std::sync::atomic::AtomicBool::new(false), |_| {})
        .unwrap();
    drop(run);
    let (mut run, _) = modevo::experiment::Run::open(&part).unwrap();
    run.set_generations(c.experiment.generations).unwrap();
    run.advance(&std::sync::atomic::AtomicBool::new(false), |_| {})
        .unwrap();
    assert_eq!(run_results(&whole, true), run_results(&part, true));
    drop(run);
    // The CLI has no such task: a clear refusal naming the run folder's config.
    let o = modevo(&["status", part.to_str().unwrap()]);
    let (out, err) = common::cli::text(&o);
    assert!(
        !o.status.success() || out.contains("straight"),
        "status: {out}{err}"
    );
    let o = modevo(&["resume", part.to_str().unwrap()]);
    assert_clean_failure(&o, "unknown task \"straight\"");
}

/// examples/custom_task.rs: a task in a few dozen lines, run, stopped, resumed and
/// reported (cargo test builds the examples beside the tests).
#[test]
fn the_custom_task_example_runs_resumes_and_reports() {
    let bin = Path::new(env!("CARGO_BIN_EXE_modevo"))
        .parent()
        .unwrap()
        .join("examples/custom_task");
    assert!(
        bin.exists(),
        "{} was not built (`cargo test` builds it; with a --test filter: cargo build --release --example custom_task)",
        bin.display()
    );
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("keep");
    let o = std::process::Command::new(&bin)
        .args(["--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = ok(&o);
    assert!(stdout.contains("resuming from the checkpoint"), "{stdout}");
    assert!(stdout.contains("generation 4"), "{stdout}");
    let summary = std::fs::read_to_string(out.join("report/summary.md")).unwrap();
    assert!(summary.contains("`keep_heading`"), "{summary}");
    let csv = std::fs::read_to_string(out.join("run_000/generations.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 5, "generations 0..=4: {csv}");
    // Its second objective is a worst turn in degrees, within [0, 180] for stable robots.
    let front = std::fs::read_to_string(out.join("run_000/final_front.json")).unwrap();
    let front: Vec<serde_json::Value> = serde_json::from_str(&front).unwrap();
    for ind in front {
        let e = &ind["evaluation"];
        if e["stable"].as_bool().unwrap() {
            let turn = e["rem"].as_f64().unwrap();
            assert!((0.0..=180.0).contains(&turn), "{turn}");
        }
    }
}
