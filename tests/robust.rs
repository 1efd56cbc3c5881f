//! Robust evaluation (`[evaluation] replicates`, docs/decisions.md "Robust evaluation"):
//! the nominal protocol plus seeded joint-speed perturbations, aggregated.

mod common;

use common::cli::{modevo, text};
use common::in_pool;
use modevo::config::Config;
use modevo::eval::{evaluate, Aggregate, Evaluation, Protocol, Robot};
use modevo::experiment::evaluate_offspring;
use modevo::sim::mujoco::MujocoBackend;
use modevo::Genome;
use std::path::Path;

fn short(replicates: usize) -> Protocol {
    let mut p = Protocol::default();
    p.eval.settle_time = 0.5;
    p.eval.duration = 2.0;
    p.eval.replicates = replicates;
    p
}

fn walker() -> Robot {
    let g = Genome::load(Path::new("tests/golden/walker_genome.json")).unwrap();
    Robot::develop(&g, &Config::default().develop())
}

fn no_wall(mut e: Evaluation) -> Evaluation {
    e.wall_time_s = 0.0;
    e
}

#[test]
fn one_replicate_is_the_plain_protocol() {
    let r = [walker()];
    let plain = no_wall(evaluate(&MujocoBackend, &r, &short(1)).remove(0));
    assert!(plain.replicates.is_empty(), "K = 1 records no replicates");
    let mut p = short(1);
    p.eval.replicate_joint_speed = 0.5; // unused with one replicate
    p.eval.aggregate = Aggregate::Worst;
    assert_eq!(plain, no_wall(evaluate(&MujocoBackend, &r, &p).remove(0)));
    let json = serde_json::to_string(&plain).unwrap();
    assert!(!json.contains("replicates"), "files unchanged: {json}");
}

#[test]
fn replicates_are_perturbed_aggregated_and_identical_for_1_2_and_8_threads() {
    let r = [walker()];
    let p = short(4);
    let e = no_wall(in_pool(1, || evaluate(&MujocoBackend, &r, &p)).remove(0));
    for threads in [2, 8] {
        let other = no_wall(in_pool(threads, || evaluate(&MujocoBackend, &r, &p)).remove(0));
        assert_eq!(e, other, "{threads} threads");
    }
    assert_eq!(e.replicates.len(), 4);
    let nominal = no_wall(evaluate(&MujocoBackend, &r, &short(1)).remove(0));
    assert_eq!(
        e.replicates[0].dis, nominal.dis,
        "replicate 0 is the nominal run"
    );
    assert_eq!(
        e.failures, nominal.failures,
        "details stay the nominal run's"
    );
    let dis: Vec<f64> = e.replicates.iter().map(|x| x.dis).collect();
    assert!(
        dis[1..].iter().all(|&d| d != dis[0]),
        "a ±1e-3 rad/s start changes the outcome: {dis:?}"
    );
    let mut sorted = dis.clone();
    sorted.sort_by(f64::total_cmp);
    assert_eq!(e.dis, 0.5 * (sorted[1] + sorted[2]), "median of 4");
    let mut worst = p.clone();
    worst.eval.aggregate = Aggregate::Worst;
    let w = evaluate(&MujocoBackend, &r, &worst).remove(0);
    assert_eq!(w.dis, sorted[0]);
    let rem_max = e.replicates.iter().map(|x| x.rem).fold(f64::MIN, f64::max);
    assert_eq!(w.rem, rem_max);
    // Replicate k perturbs alike whatever the robot; another seed perturbs otherwise.
    let mut reseeded = p.clone();
    reseeded.eval.replicate_seed = 1;
    assert_eq!(
        p.eval.replicate_speeds(2, 3),
        p.eval.replicate_speeds(2, 5)[..3]
    );
    assert_ne!(
        p.eval.replicate_speeds(2, 3),
        reseeded.eval.replicate_speeds(2, 3)
    );
    assert!(p.eval.replicate_speeds(0, 3).is_empty());
    assert!(p
        .eval
        .replicate_speeds(3, 4)
        .iter()
        .all(|v| v.abs() <= 1e-3));
}

/// An offspring nothing can stop runs every run of every replicate, and says so.
#[test]
fn robust_offspring_count_the_runs_of_every_replicate() {
    let c = Config {
        evaluation: short(2).eval,
        ..Config::default()
    };
    let g = walker().genome;
    let (kids, stats) = evaluate_offspring(&c, &c.protocol(), vec![g.clone()], &[], 1);
    assert!(kids[0].evaluation.complete);
    assert_eq!(kids[0].evaluation.replicates.len(), 2);
    assert_eq!(stats.runs_skipped, 0);
    let joints = walker().body.joints.len() as u64;
    assert_eq!(stats.runs_simulated, 2 * (1 + joints));
}

#[test]
fn eval_replicates_prints_the_spread() {
    let t = tempfile::tempdir().unwrap();
    let cfg = t.path().join("short.toml");
    std::fs::write(&cfg, "[evaluation]\nsettle_time = 0.5\nduration = 1.0\n").unwrap();
    let g = "tests/golden/walker_genome.json";
    let c = cfg.to_str().unwrap();
    let o = modevo(&["eval", g, "--config", c, "--replicates", "3"]);
    let (so, se) = text(&o);
    assert!(o.status.success(), "{so}{se}");
    assert!(
        so.contains("replicates (3;") && so.contains("spread (max − min) / median: dis"),
        "{so}"
    );
    let o = modevo(&["eval", g, "--config", c, "--replicates", "3", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["replicates"].as_array().unwrap().len(), 3);
    assert!(v["spread"]["dis"].as_f64().unwrap() >= 0.0);
    common::cli::assert_clean_failure(
        &modevo(&["eval", g, "--config", c, "--replicates", "0"]),
        "--replicates must be between 1 and 1000, got 0",
    );
    std::fs::write(&cfg, "[evaluation]\nreplicates = 0\n").unwrap();
    common::cli::assert_clean_failure(
        &modevo(&["eval", g, "--config", c]),
        "evaluation.replicates",
    );
}

#[test]
fn crossval_combines_the_replicates_worst_progress_like_dis() {
    use modevo::crossval::EngineResult;
    let r = [walker()];
    let e = evaluate(&MujocoBackend, &r, &short(3)).remove(0);
    let mut w: Vec<f64> = e.replicates.iter().map(|x| x.worst_progress).collect();
    w.sort_by(f64::total_cmp);
    assert!(
        w[0] < w[2],
        "the perturbation moves the worst failure: {w:?}"
    );
    assert_eq!(EngineResult::of(&e, Aggregate::Median).worst_progress, w[1]);
    assert_eq!(EngineResult::of(&e, Aggregate::Worst).worst_progress, w[0]);
    let plain = evaluate(&MujocoBackend, &r, &short(1)).remove(0);
    assert_eq!(
        EngineResult::of(&plain, Aggregate::Median).worst_progress,
        plain
            .failures
            .iter()
            .map(|f| f.progress)
            .fold(f64::INFINITY, f64::min),
        "one replicate: the nominal failures"
    );
}

/// Crossval's and the replicates' worst progress is the failures' (the intact distance
/// only for a robot without any), not capped at dis as the reports' is: a robot that
/// goes further under every failure than intact keeps its smallest failure progress.
#[test]
fn worst_failure_progress_is_not_capped_at_the_intact_run() {
    use modevo::crossval::EngineResult;
    let mut e = evaluate(&MujocoBackend, &[walker()], &short(1)).remove(0);
    for (k, f) in e.failures.iter_mut().enumerate() {
        f.progress = e.dis + 0.1 + k as f64;
    }
    assert_eq!(e.worst_failure_progress(), e.dis + 0.1);
    assert_eq!(e.worst_progress(), e.dis, "the reports cap it at dis");
    assert_eq!(
        EngineResult::of(&e, Aggregate::Median).worst_progress,
        e.dis + 0.1
    );
    let three = evaluate(&MujocoBackend, &[walker()], &short(3)).remove(0);
    assert_eq!(
        three.replicates[0].worst_progress,
        three.worst_failure_progress(),
        "replicate 0 is the nominal run, recorded uncapped"
    );
    e.failures.clear();
    assert_eq!(e.worst_failure_progress(), e.dis, "no failure run: dis");
}
