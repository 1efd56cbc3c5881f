//! Behaviour repertoires (MAP-Elites) and recovery after damage (Intelligent Trial and
//! Error): docs/recovery.md.

mod common;

use common::cli::{assert_clean_failure, modevo, text};
use common::in_pool;
use modevo::config::Config;
use modevo::eval::{evaluate, Failure, FailureMode, Robot, RunKind, SettledBody};
use modevo::genome::Genome;
use modevo::moo::map_elites::{Assessment, Grid, MapElites, MapElitesParams, QdProblem};
use modevo::recovery::gp::{matern52, ucb_argmax, Gp};
use modevo::recovery::{
    build_repertoire, recover, ControllerLayout, RecoverSettings, RepertoireSettings,
    RepertoireState, RepertoireStatus,
};
use modevo::sim::mujoco::MujocoBackend;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

// ------------------------------------------------------------------ MAP-Elites (generic)

/// Descriptor (x₀, x₁) in [0, 1]², fitness −(x₂² + x₃²): every cell's optimum is 0.
struct Toy;

impl QdProblem for Toy {
    type Extra = ();
    fn sample(&self, _k: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
        vec![
            rng.random::<f64>(),
            rng.random::<f64>(),
            4.0 * rng.random::<f64>() - 2.0,
            4.0 * rng.random::<f64>() - 2.0,
        ]
    }
    fn assess(&self, x: &[f64]) -> Assessment<()> {
        Assessment {
            fitness: -(x[2] * x[2] + x[3] * x[3]),
            descriptor: vec![x[0], x[1]],
            extra: (),
        }
    }
}

fn toy(seed: u64) -> MapElites<()> {
    MapElites::new(
        Grid::square(2, 0.0, 1.0, 5),
        MapElitesParams {
            batch: 50,
            initial: 100,
            sigma_iso: 0.05,
            sigma_line: 0.2,
        },
        ChaCha8Rng::seed_from_u64(seed),
    )
}

#[test]
fn map_elites_fills_a_toy_archive_and_reaches_every_cells_optimum() {
    let mut me = toy(1);
    while me.evaluations < 6000 {
        me.step(&Toy);
    }
    assert_eq!(me.archive.len(), 25, "every cell filled");
    assert_eq!(me.coverage(), 1.0);
    for (&cell, e) in &me.archive {
        assert_eq!(me.grid.cell(&e.descriptor), Some(cell));
        assert!(e.fitness > -0.01, "cell {cell}: fitness {}", e.fitness);
    }
    // Random search alone (the initial sampling) is far from it.
    let mut random = toy(1);
    random.params.initial = usize::MAX;
    while random.evaluations < 6000 {
        random.step(&Toy);
    }
    let worst = |m: &MapElites<()>| m.archive.values().map(|e| e.fitness).fold(0.0, f64::min);
    assert!(
        worst(&random) < 10.0 * worst(&me),
        "{} vs {}",
        worst(&random),
        worst(&me)
    );
}

#[test]
fn map_elites_is_the_same_for_any_thread_count_and_across_a_checkpoint() {
    let run = |threads| {
        in_pool(threads, || {
            let mut me = toy(7);
            for _ in 0..20 {
                me.step(&Toy);
            }
            serde_json::to_string(&me).unwrap()
        })
    };
    let one = run(1);
    assert_eq!(run(2), one);
    // Ten batches, a checkpoint through JSON, ten more.
    let mut me = toy(7);
    for _ in 0..10 {
        me.step(&Toy);
    }
    let mut back: MapElites<()> =
        serde_json::from_str(&serde_json::to_string(&me).unwrap()).unwrap();
    for _ in 0..10 {
        back.step(&Toy);
    }
    assert_eq!(serde_json::to_string(&back).unwrap(), one);
}

#[test]
fn grid_cells_and_borders() {
    let g = Grid::square(2, -1.0, 1.0, 4);
    assert_eq!(g.cells(), 16);
    assert_eq!(g.cell(&[-1.0, -1.0]), Some(0));
    assert_eq!(g.cell(&[-0.99, 0.6]), Some(3));
    assert_eq!(g.cell(&[0.6, -0.99]), Some(12));
    assert_eq!(g.cell(&[5.0, 5.0]), Some(15), "outside: the border cell");
    assert_eq!(g.cell(&[1.0, 1.0]), Some(15));
    assert_eq!(g.cell(&[f64::NAN, 0.0]), None);
    assert_eq!(g.coordinates(13), vec![3, 1]);
    assert_eq!(g.centre(13), vec![0.75, -0.25]);
}

// ---------------------------------------------------------------------- GP and UCB

#[test]
fn matern_kernel_closed_form() {
    assert_eq!(matern52(0.0, 0.4), 1.0);
    let s5 = 5f64.sqrt();
    let want = (1.0 + s5 + 5.0 / 3.0) * (-s5).exp();
    assert!((matern52(0.4, 0.4) - want).abs() < 1e-15);
    assert!(matern52(0.2, 0.4) > matern52(0.3, 0.4));
}

#[test]
fn gp_posterior_matches_the_closed_form() {
    let (rho, noise) = (0.4, 0.01);
    let mut gp = Gp::new(rho, 1.0, noise);
    // No data: the prior.
    assert_eq!(gp.predict(&[0.3, 0.1], 0.7), (0.7, 1.0));
    // One observation y = 1 at the origin, prior mean 0.2 there.
    gp.fit(&[vec![0.0, 0.0]], &[1.0], &[0.2]);
    let (m, v) = gp.predict(&[0.0, 0.0], 0.2);
    assert!((m - (0.2 + 0.8 / (1.0 + noise))).abs() < 1e-12);
    assert!((v - (1.0 - 1.0 / (1.0 + noise))).abs() < 1e-12);
    let k = matern52(0.5, rho); // at (0.3, 0.4): distance 0.5
    let (m, v) = gp.predict(&[0.3, 0.4], -0.1);
    assert!((m - (-0.1 + k * 0.8 / (1.0 + noise))).abs() < 1e-12);
    assert!((v - (1.0 - k * k / (1.0 + noise))).abs() < 1e-12);
    // Two observations: the 2×2 system solved by hand.
    let xs = [vec![0.0], vec![0.3]];
    let (ys, ms) = ([1.0, -0.5], [0.0, 0.1]);
    gp.fit(&xs, &ys, &ms);
    let k12 = matern52(0.3, rho);
    let (a, b, d) = (1.0 + noise, k12, 1.0 + noise);
    let det = a * d - b * b;
    let r = [ys[0] - ms[0], ys[1] - ms[1]];
    let alpha = [(d * r[0] - b * r[1]) / det, (-b * r[0] + a * r[1]) / det];
    let x = [0.1];
    let kx = [matern52(0.1, rho), matern52(0.2, rho)];
    let mean = 0.05 + kx[0] * alpha[0] + kx[1] * alpha[1];
    let inv_kx = [
        (d * kx[0] - b * kx[1]) / det,
        (-b * kx[0] + a * kx[1]) / det,
    ];
    let var = 1.0 - (kx[0] * inv_kx[0] + kx[1] * inv_kx[1]);
    let (m, v) = gp.predict(&x, 0.05);
    assert!((m - mean).abs() < 1e-12, "{m} vs {mean}");
    assert!((v - var).abs() < 1e-12, "{v} vs {var}");
}

#[test]
fn ucb_picks_the_known_argmax() {
    let post = [(0.5, 0.0), (0.4, 1.0), (0.6, 0.0), (0.6, 0.0)];
    assert_eq!(
        ucb_argmax(&post, 0.05),
        Some(2),
        "exploitation; first of a tie"
    );
    assert_eq!(ucb_argmax(&post, 1.0), Some(1), "exploration: 0.4 + 1·1");
    assert_eq!(ucb_argmax(&[], 1.0), None);
}

// ------------------------------------------------------------- robots: trials, layout

fn walker() -> Genome {
    Genome::load("tests/golden/walker_genome.json").unwrap()
}

#[test]
fn trials_are_the_evaluations_runs() {
    let config = Config::default();
    let robot = Robot::develop(&walker(), &config.develop());
    let p = config.protocol();
    let e = evaluate(&MujocoBackend, std::slice::from_ref(&robot), &p).remove(0);
    let bench = SettledBody::new(&MujocoBackend, &robot.body, &p).unwrap();
    let intact = bench.run(&robot.genome, &RunKind::Intact);
    assert_eq!(intact.start, e.start);
    assert_eq!(intact.end, e.intact_final);
    assert!(intact.path_length >= e.dis);
    let failed = bench.run(
        &robot.genome,
        &RunKind::Damaged(Failure {
            mode: FailureMode::Passive,
            joints: vec![3],
        }),
    );
    assert_eq!(failed.end, e.failures[3].final_xy);
    assert_eq!(failed.progress(e.direction), e.failures[3].progress);
}

#[test]
fn controller_layout_round_trips_and_leaves_the_body_alone() {
    let config = Config::default();
    let g = walker();
    let robot = Robot::develop(&g, &config.develop());
    let layout = ControllerLayout::of(&robot);
    let x = layout.get(&g);
    assert!(x.len() > 20, "{} parameters", x.len());
    assert_eq!(layout.set(&g, &x), g);
    let y: Vec<f64> = x.iter().map(|v| v + 0.5).collect();
    let h = layout.set(&g, &y);
    assert_eq!(layout.get(&h), y);
    let other = Robot::develop(&h, &config.develop());
    assert_eq!(other.body, robot.body, "same body");
    assert_ne!(other.sim_key(), robot.sim_key(), "other controllers");
}

// ------------------------------------------------------------ repertoire and recovery

/// The paper's protocol with 4 s runs (cheaper trials). The walker fixture's joints 0
/// and 1 are crucial under it: failed, the robot makes 12–13 % of its 0.57 m.
fn short_config() -> Config {
    let mut c = Config::default();
    c.evaluation.duration = 4.0;
    c
}

fn settings(evaluations: u64) -> RepertoireSettings {
    RepertoireSettings {
        evaluations,
        bins: 10,
        range: 0.8,
        seed: 3,
        map_elites: MapElitesParams {
            batch: 32,
            initial: 64,
            ..MapElitesParams::default()
        },
    }
}

fn build(dir: &Path, g: &Genome, c: &Config, s: &RepertoireSettings) -> RepertoireStatus {
    build_repertoire(dir, g, c, s, &AtomicBool::new(false), |_, _| {}).unwrap()
}

#[test]
fn recovery_walks_again_where_the_failure_stopped_the_robot() {
    let (g, c) = (walker(), short_config());
    let robot = Robot::develop(&g, &c.develop());
    assert_eq!(robot.body.joints.len(), 6);
    let e = evaluate(&MujocoBackend, std::slice::from_ref(&robot), &c.protocol()).remove(0);
    let dir = tempfile::tempdir().unwrap();
    assert_eq!(
        build(dir.path(), &g, &c, &settings(256)),
        RepertoireStatus::Finished
    );
    for f in [
        "archive.csv",
        "archive.png",
        "archive.svg",
        "progress.csv",
        "repertoire.json",
    ] {
        assert!(dir.path().join(f).exists(), "{f}");
    }
    let s = RecoverSettings {
        max_trials: 10,
        ..RecoverSettings::default()
    };
    let r = recover(dir.path(), 0, &s).unwrap();
    assert_eq!(r.intact_dis, e.dis);
    assert_eq!(r.no_adaptation, e.failures[0].progress);
    assert!(
        r.no_adaptation < 0.2 * e.dis,
        "joint 0 is crucial: {} of {} m",
        r.no_adaptation,
        e.dis
    );
    assert!(r.trials_needed >= 1 && r.trials_needed <= 10, "{r:?}");
    assert!(
        r.recovered >= 2.0 * r.no_adaptation && r.recovered >= 0.25 * e.dis,
        "recovered {} m (intact {}, without adaptation {})",
        r.recovered,
        e.dis,
        r.no_adaptation
    );
}

#[test]
fn repertoire_and_recovery_are_the_same_for_1_and_2_threads_and_across_an_interrupt() {
    let (g, c) = (walker(), short_config());
    let s = settings(128);
    let dirs: Vec<tempfile::TempDir> = (0..3).map(|_| tempfile::tempdir().unwrap()).collect();
    in_pool(1, || build(dirs[0].path(), &g, &c, &s));
    in_pool(2, || build(dirs[1].path(), &g, &c, &s));
    // Interrupted after the first batch, then continued by the same call.
    let stop = AtomicBool::new(false);
    let status = build_repertoire(dirs[2].path(), &g, &c, &s, &stop, |_, _| {
        stop.store(true, Ordering::SeqCst)
    })
    .unwrap();
    assert_eq!(status, RepertoireStatus::Interrupted);
    assert_eq!(
        build(dirs[2].path(), &g, &c, &s),
        RepertoireStatus::Finished
    );
    let read = |d: &tempfile::TempDir, f: &str| std::fs::read(d.path().join(f)).unwrap();
    for f in ["repertoire.json", "archive.csv"] {
        assert_eq!(read(&dirs[1], f), read(&dirs[0], f), "{f}: 2 threads");
        assert_eq!(read(&dirs[2], f), read(&dirs[0], f), "{f}: interrupted");
    }
    let strip = |p: Vec<u8>| -> Vec<String> {
        String::from_utf8(p)
            .unwrap()
            .lines()
            .map(|l| l.rsplit_once(',').map_or(l, |(a, _)| a).to_owned())
            .collect()
    };
    assert_eq!(
        strip(read(&dirs[2], "progress.csv")),
        strip(read(&dirs[0], "progress.csv")),
        "progress rows but the wall times"
    );
    let rs = RecoverSettings::default();
    let one = in_pool(1, || recover(dirs[0].path(), 1, &rs).unwrap());
    let two = in_pool(2, || recover(dirs[1].path(), 1, &rs).unwrap());
    assert_eq!(one, two);
    // The state says what was built.
    let state = RepertoireState::load(dirs[0].path()).unwrap();
    assert_eq!(state.search.evaluations, 128);
    assert_eq!(state.genome, g);
}

#[test]
fn repertoire_and_recover_refuse_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    assert_clean_failure(&modevo(&["recover", d, "--fail", "0"]), "repertoire.json");
    let (g, c) = (walker(), short_config());
    build(dir.path(), &g, &c, &settings(32));
    assert_clean_failure(
        &modevo(&["recover", d, "--fail", "7"]),
        "the robot has 6 joints",
    );
    assert_clean_failure(
        &modevo(&["recover", d, "--fail", "x"]),
        "give a joint number or `all`",
    );
    assert_clean_failure(
        &modevo(&["recover", d, "--fail", "0", "--mode", "limb_loss"]),
        "limb_loss",
    );
    // Another robot into the same folder is refused, not mixed in.
    assert_clean_failure(
        &modevo(&[
            "repertoire",
            "tests/golden/walker_genome.json",
            "--out",
            d,
            "--evaluations",
            "32",
        ]),
        "another robot",
    );
    let o = modevo(&["recover", d, "--fail", "all", "--max-trials", "2"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let rows = out
        .lines()
        .filter(|l| l.trim_start().starts_with(|c: char| c.is_ascii_digit()));
    assert_eq!(rows.count(), 6, "{out}");
    assert!(dir.path().join("recovery_j5.json").exists());
    assert!(dir.path().join("recovery_j5.png").exists());
}

/// A repertoire folder edited since modevo wrote it is refused (a missing progress row, a
/// digit of repertoire.json or progress.csv), changing nothing, unless the edit is
/// accepted; then it is recorded in repertoire.json.
#[test]
fn edited_repertoires_are_refused_unless_accepted() {
    let (g, c) = (walker(), short_config());
    let s = settings(64); // two batches of 32: two progress rows
    let base = tempfile::tempdir().unwrap();
    build(base.path(), &g, &c, &s);
    let more = settings(96);
    let copy = || {
        let d = tempfile::tempdir().unwrap();
        for f in ["repertoire.json", "progress.csv", "archive.csv"] {
            std::fs::copy(base.path().join(f), d.path().join(f)).unwrap();
        }
        d
    };
    let edit = |d: &Path, f: &str, e: &dyn Fn(String) -> String| {
        let p = d.join(f);
        std::fs::write(&p, e(std::fs::read_to_string(&p).unwrap())).unwrap();
    };
    let refused = |d: &Path, needle: &str| {
        let before: Vec<Vec<u8>> = ["repertoire.json", "progress.csv"]
            .iter()
            .map(|f| std::fs::read(d.join(f)).unwrap())
            .collect();
        let e = build_repertoire(d, &g, &c, &more, &AtomicBool::new(false), |_, _| {})
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "{e}");
        let after: Vec<Vec<u8>> = ["repertoire.json", "progress.csv"]
            .iter()
            .map(|f| std::fs::read(d.join(f)).unwrap())
            .collect();
        assert_eq!(before, after, "the refusal changed the folder");
    };
    // The first data row deleted: a gap, refused (docs/recovery.md).
    let d = copy();
    edit(d.path(), "progress.csv", &|t| {
        let mut l: Vec<&str> = t.lines().collect();
        l.remove(1);
        l.join("\n") + "\n"
    });
    refused(d.path(), "the rows of batches 1 to 1 are missing");
    // One digit of a row's QD score.
    let d = copy();
    edit(d.path(), "progress.csv", &|t| {
        let mut l: Vec<String> = t.lines().map(str::to_owned).collect();
        let mut f: Vec<String> = l[1].split(',').map(str::to_owned).collect();
        f[4] = format!("{}1", f[4]);
        l[1] = f.join(",");
        l.join("\n") + "\n"
    });
    refused(
        d.path(),
        "progress.csv: its rows are not the ones repertoire.json records",
    );
    // One digit inside repertoire.json (the search's evaluations count).
    let d = copy();
    edit(d.path(), "repertoire.json", &|t| {
        t.replacen("\"found_at\":1", "\"found_at\":7", 1)
    });
    refused(
        d.path(),
        "repertoire.json: its contents do not match its digest",
    );
    let o = modevo(&["recover", d.path().to_str().unwrap(), "--fail", "0"]);
    assert_clean_failure(&o, "--accept-edits");
    // Accepted: continued, and recorded.
    let stop = AtomicBool::new(false);
    modevo::recovery::build_repertoire_with(
        d.path(),
        &g,
        &c,
        &more,
        modevo::experiment::Edits::Accept,
        &stop,
        |_, _| {},
    )
    .unwrap();
    let state = std::fs::read_to_string(d.path().join("repertoire.json")).unwrap();
    assert!(state.contains("amendments") && state.contains("do not match its digest"));
    assert_eq!(
        RepertoireState::load(d.path()).unwrap().search.evaluations,
        96
    );
}
