//! Exact racing of offspring and phenotype-level reuse (`[experiment] racing`,
//! docs/decisions.md "Racing"): the run folders are bit-identical with racing on and off,
//! for any thread count and across kill -9 + resume; only the count of simulated runs
//! differs.

mod common;

use common::in_pool;
use common::run_folder::full_run;

use common::cli::{modevo, text};
use modevo::config::Config;
use modevo::eval::{evaluate, evaluate_raced, Aggregate, Evaluation, RaceStatus, Robot};
use modevo::experiment::{evaluate_offspring, out_of_reach, Individual, SENSES};
use modevo::genome::Genome;
use modevo::moo::survive;
use modevo::sim::mujoco::MujocoBackend;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

/// Small enough for the test suite, big enough that racing stops robots.
const SMALL: &str = r#"
[experiment]
name = "small"
seed = 3
runs = 1
population = 8
generations = 5
[evaluation]
settle_time = 0.5
duration = 1.5
[development]
max_modules = 6
"#;

use common::run_folder::{config, costs};

/// Every result file of a run folder but the run counts, which are all that racing may
/// change.
fn results(dir: &Path) -> Vec<(String, String)> {
    common::run_folder::run_results(dir, false)
}

#[test]
fn racing_on_and_off_give_identical_run_folders_for_1_and_2_threads() {
    on_and_off_identical(SMALL, &[1, 2]);
}

/// Robust evaluation is raced too (a robot's bound is its replicates' aggregate bound):
/// identical folders with the median (raced on 1 thread) and the worst (on 2) of 3
/// replicates, over 3 generations.
#[test]
fn racing_robust_evaluation_gives_identical_run_folders() {
    for (aggregate, threads) in [("median", 1), ("worst", 2)] {
        let text = SMALL.replace("generations = 5", "generations = 3").replace(
            "[evaluation]\n",
            &format!("[evaluation]\nreplicates = 3\naggregate = \"{aggregate}\"\n"),
        );
        let c = config(&text, true);
        assert_eq!(c.evaluation.replicates, 3, "{text}");
        assert_eq!(c.experiment.generations, 3, "{text}");
        on_and_off_identical(&text, &[threads]);
    }
}

/// [`common::run_folder::on_and_off_identical`], expecting racing to stop offspring.
fn on_and_off_identical(text: &str, threads: &[usize]) {
    common::run_folder::on_and_off_identical(text, threads, true);
}

#[test]
fn a_short_paper_config_run_is_identical_with_racing() {
    let base = Config::load(Path::new("configs/paper.toml")).unwrap();
    let short = |racing: bool| {
        let mut c = base.clone();
        c.experiment.generations = 2;
        c.experiment.racing = racing;
        c.evaluation.settle_time = 0.4;
        c.evaluation.duration = 0.6;
        c
    };
    let t = tempfile::tempdir().unwrap();
    let (off, on) = (t.path().join("off"), t.path().join("on"));
    in_pool(2, || full_run(&short(false), &off));
    in_pool(2, || full_run(&short(true), &on));
    assert_eq!(results(&off), results(&on));
    let (c_off, c_on) = (costs(&off), costs(&on));
    for (a, b) in c_off.iter().zip(&c_on) {
        assert_eq!(a.0, b.0 + b.1);
    }
}

#[test]
fn kill_9_in_the_middle_of_a_round_then_resume_is_identical() {
    let t = tempfile::tempdir().unwrap();
    let cfg = t.path().join("small.toml");
    std::fs::write(&cfg, SMALL).unwrap();
    let reference = t.path().join("reference");
    let o = modevo(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        reference.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    let killed = t.path().join("killed");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_modevo"))
        .args(["run", "--config", cfg.to_str().unwrap(), "--out"])
        .arg(&killed)
        .arg("-q")
        .spawn()
        .unwrap();
    // Generations 0 and 1 checkpointed: generation 2 is being raced.
    let csv = killed.join("run_000").join("generations.csv");
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |s| s.lines().count()) < 3 {
        assert!(
            t0.elapsed().as_secs() < 300,
            "the run never reached generation 1"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let o = modevo(&["resume", killed.to_str().unwrap(), "-q"]);
    assert!(o.status.success(), "{:?}", text(&o));
    assert_eq!(
        results(&reference.join("run_000")),
        results(&killed.join("run_000"))
    );
}

/// The racing rule as a race applies it — robots within reach advance one step towards
/// their true point (rem's bound rises, dis's falls, as replicates and failure runs come
/// in), those out of reach wait, and a waiting one resumes when it comes back within reach
/// — ends with survival equal to survival on the true values and no incomplete survivor,
/// on populations with many ties (points on a small grid) and equal points.
#[test]
fn the_racing_rule_never_changes_survival_on_tight_populations() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut stopped_total, mut resumed_total) = (0, 0);
    for trial in 0..2000 {
        let mu = rng.random_range(2..8);
        let grid = |rng: &mut ChaCha8Rng| rng.random_range(0..6) as f64 * 0.1;
        let parents: Vec<[f64; 2]> = (0..mu).map(|_| [grid(&mut rng), grid(&mut rng)]).collect();
        let truth: Vec<[f64; 2]> = (0..mu).map(|_| [grid(&mut rng), grid(&mut rng)]).collect();
        // Steps left to each offspring's true point: one grid step of dis (down) or rem
        // (up) each; 0 = complete.
        let mut steps: Vec<(usize, usize)> = (0..mu)
            .map(|_| (rng.random_range(0..3), rng.random_range(0..3)))
            .collect();
        let point = |t: &[f64; 2], (d, r): (usize, usize)| {
            [t[0] + d as f64 * 0.1, (t[1] - r as f64 * 0.1).max(0.0)]
        };
        let mut was_out = vec![false; mu];
        loop {
            let points: Vec<[f64; 2]> = parents
                .iter()
                .copied()
                .chain(truth.iter().zip(&steps).map(|(t, &s)| point(t, s)))
                .collect();
            let out = out_of_reach(&points, mu, &SENSES);
            let mut moved = false;
            for k in 0..mu {
                let pending = steps[k] != (0, 0);
                if pending && out[mu + k] {
                    if !was_out[k] {
                        stopped_total += 1;
                    }
                    was_out[k] = true;
                } else if pending {
                    if was_out[k] {
                        resumed_total += 1;
                        was_out[k] = false;
                    }
                    let (d, r) = steps[k];
                    steps[k] = if d > 0 { (d - 1, r) } else { (d, r - 1) };
                    moved = true;
                }
            }
            if !moved {
                let exact: Vec<[f64; 2]> = parents.iter().chain(&truth).copied().collect();
                let keep = survive(&exact, &SENSES, mu);
                assert_eq!(keep, survive(&points, &SENSES, mu), "trial {trial}");
                for (k, s) in steps.iter().enumerate() {
                    assert!(
                        !(*s != (0, 0) && keep.contains(&(mu + k))),
                        "trial {trial}: an incomplete one survived"
                    );
                }
                break;
            }
        }
    }
    assert!(
        stopped_total > 500 && resumed_total > 10,
        "the trials rarely stop or resume anyone: {stopped_total} stopped, {resumed_total} resumed"
    );
}

#[test]
fn the_racing_rule_at_its_edges() {
    let mu = 2;
    let out = |points: &[[f64; 2]]| out_of_reach(points, mu, &SENSES);
    // At most μ points: everyone survives.
    assert_eq!(out(&[[0.5, 0.1], [0.0, 1e9]]), [false, false]);
    // The first front fills μ: everything after it is out of reach, the invalid robot's
    // (0, 1e9) too.
    assert_eq!(
        out(&[[0.5, 0.1], [0.6, 0.5], [0.4, 0.5], [0.0, 1e9]]),
        [false, false, true, true]
    );
    // Equal points do not dominate each other: one front of three, cut by crowding.
    assert_eq!(out(&[[0.3, 0.9]; 3]), [false; 3]);
    // Ties in dis: equal dis and a smaller rem dominate; the cut front (the second, which
    // crosses μ) stays within reach, the third does not.
    assert_eq!(
        out(&[[0.3, 0.8], [0.3, 0.9], [0.2, 0.85], [0.3, 1.0], [0.1, 1.0]]),
        [false, false, false, true, true]
    );
    // Ties in rem: a larger dis dominates.
    assert_eq!(
        out(&[[0.4, 0.9], [0.35, 0.9], [0.3, 0.9]]),
        [false, false, true]
    );
}

fn random_robots(seed: u64, count: usize, config: &Config) -> Vec<Robot> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| Robot::develop(&Genome::random(&mut rng, &config.genome), &config.develop()))
        .collect()
}

/// Every bound a race shows is reached by the final values (dis exact, rem from below,
/// penalty included), and a race that stops nobody gives the plain protocol's evaluations.
#[test]
fn race_bounds_hold_and_an_unstopped_race_is_the_plain_protocol() {
    let mut c = config(SMALL, true);
    c.evaluation.duration = 1.0;
    race_bounds_hold(&c, 16);
}

/// The same with robust evaluation: 3 replicates, the median and the worst.
#[test]
fn race_bounds_hold_with_replicates() {
    let mut c = config(SMALL, true);
    c.evaluation.duration = 1.0;
    c.evaluation.replicates = 3;
    for aggregate in [Aggregate::Median, Aggregate::Worst] {
        c.evaluation.aggregate = aggregate;
        race_bounds_hold(&c, 8);
    }
}

fn race_bounds_hold(c: &Config, count: usize) {
    let robots = random_robots(5, count, c);
    let p = c.protocol();
    let mut seen: Vec<Vec<RaceStatus>> = Vec::new();
    let raced = evaluate_raced(&MujocoBackend, &robots, &p, |s| {
        seen.push(s.to_vec());
        vec![]
    });
    let plain = evaluate(&MujocoBackend, &robots, &p);
    assert!(seen.len() >= 2, "one round per failure run");
    for (k, (r, e)) in raced.iter().zip(&plain).enumerate() {
        let (mut a, mut b) = (r.evaluation.clone(), e.clone());
        a.wall_time_s = 0.0;
        b.wall_time_s = 0.0;
        assert_eq!(a, b, "robot {k}");
        assert_eq!(r.runs_simulated, r.runs_total);
        for s in &seen {
            match s[k] {
                RaceStatus::Pending([dis, rem]) => {
                    assert!(rem <= e.rem, "robot {k}: bound {rem} above rem {}", e.rem);
                    // Exact after the intact run without replicates; with them (staged)
                    // the aggregate of the replicates run so far, at least the final one.
                    if c.evaluation.replicates <= 1 {
                        assert!(
                            dis == e.dis || !e.stable,
                            "robot {k}: dis {dis} vs {}",
                            e.dis
                        );
                    } else {
                        assert!(dis >= e.dis, "robot {k}: bound {dis} below dis {}", e.dis);
                    }
                }
                RaceStatus::Complete([dis, rem]) => assert_eq!([dis, rem], [e.dis, e.rem]),
                RaceStatus::Cut(_) => panic!("nobody was stopped"),
            }
        }
    }
}

/// An offspring that differs from its parent only in a node its body never grows is
/// the same robot: its evaluation comes from the parent's, and equals a fresh one.
#[test]
fn a_genome_changed_only_in_an_unexpressed_node_reuses_the_evaluation() {
    let c = config(SMALL, true);
    let robots = random_robots(9, 4, &c);
    let parent = robots.iter().find(|r| !r.body.joints.is_empty()).unwrap();
    let mut child = parent.genome.clone();
    let mut spare = child.nodes[0].clone();
    spare.controller.layers[0].biases[0] += 0.5; // a node no edge leads to
    child.nodes.push(spare);
    child.validate().unwrap();
    assert_ne!(child, parent.genome);
    let p = c.protocol();
    let parent_eval = evaluate(&MujocoBackend, std::slice::from_ref(parent), &p).remove(0);
    let known = vec![Individual {
        genome: parent.genome.clone(),
        evaluation: Evaluation {
            wall_time_s: 0.0,
            ..parent_eval
        },
    }];
    let (kids, stats) = evaluate_offspring(&c, &c.protocol(), vec![child.clone()], &known, 1);
    assert_eq!(stats.reused_phenotype, 1);
    assert_eq!(stats.runs_simulated, 0);
    assert!(stats.runs_skipped > 0);
    let fresh = evaluate(&MujocoBackend, &[Robot::develop(&child, &c.develop())], &p).remove(0);
    assert_eq!(
        kids[0].evaluation,
        Evaluation {
            wall_time_s: 0.0,
            ..fresh
        }
    );
    // A change that is expressed is simulated.
    let mut other = parent.genome.clone();
    other.global.layers[0].biases[0] += 0.5;
    let (_, stats) = evaluate_offspring(&c, &c.protocol(), vec![other], &known, usize::MAX);
    assert_eq!((stats.reused_phenotype, stats.runs_skipped), (0, 0));
    assert!(stats.runs_simulated > 0);
}

#[test]
fn duplicate_elimination_replaces_repeated_robots_and_is_off_by_default() {
    assert!(!Config::default().experiment.eliminate_duplicates);
    let t = tempfile::tempdir().unwrap();
    let run = |eliminate: bool, name: &str| {
        let mut c = config(SMALL, true);
        c.experiment.generations = 3;
        c.experiment.eliminate_duplicates = eliminate;
        let dir = t.path().join(name);
        full_run(&c, &dir);
        let lines = std::fs::read_to_string(dir.join("costs.jsonl")).unwrap();
        let sum = |key: &str| -> u64 {
            lines
                .lines()
                .map(|l| {
                    serde_json::from_str::<serde_json::Value>(l).unwrap()[key]
                        .as_u64()
                        .unwrap()
                })
                .sum()
        };
        (sum("duplicates_replaced"), sum("reused_phenotype"))
    };
    let (replaced_off, reused_off) = run(false, "off");
    let (replaced_on, reused_on) = run(true, "on");
    assert_eq!(replaced_off, 0);
    assert!(
        replaced_on > 0,
        "nothing to replace in {reused_off} repeats"
    );
    assert!(
        reused_on < reused_off.max(1),
        "on: {reused_on}, off: {reused_off}"
    );
}
