//! Held-out terrain test of a run's final front: every distinct front robot
//! (RUN_DIR/robots/front_NN/genome.json) re-evaluated under the run's own config
//! (RUN_DIR/config.toml) on its home ground (the config's `[environment]`; flat for a
//! flat-ground run) and on held-out terrains: a 10° slope up and down along the robot's own
//! home heading (the direction of its intact run at home, so +10° is uphill along its
//! walk), two rugged fields (amplitudes 0.02 and 0.05 m, field seed `--field-seed`, default
//! 1, so that a run evolved on the default rugged field, seed 0, meets another field), a
//! staircase of 0.02 m steps along its heading, and flat ground when home is not flat.
//!
//! For each robot and terrain: dis, the worst failure progress (the replicates' worst under
//! `aggregate = "worst"`, as crossval reports it) and the fraction of the home values kept.
//! Home and every rugged field are also evaluated in Rapier: Spearman ρ of dis over the
//! robots, heading agreement (fraction within 45°) and the median Rapier/MuJoCo dis ratio,
//! per ground (crates/evolve/src/crossval).
//!
//! Writes OUT/transfer.csv (one row per robot, terrain and engine), OUT/engines.csv (the
//! cross-engine summary per ground) and OUT/transfer.md (both tables), and prints the
//! markdown.
//!
//! cargo run --release --example terrain_transfer -- RUN_DIR [--out DIR] [--field-seed S]
//!     [--no-rapier]

use modevo::config::Config;
use modevo::crossval::{median, summarise, EngineResult, Engines, Row};
use modevo::eval::{evaluate, Evaluation, Protocol, Robot};
use modevo::genome::Genome;
use modevo::sim::mujoco::MujocoBackend;
use modevo::sim::rapier::RapierBackend;
use modevo::terrain::Terrain;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The value, or the error printed to stderr and exit 1 (as the `modevo` CLI does).
fn or_exit<T, E: std::fmt::Display>(result: Result<T, E>) -> T {
    result.unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(1)
    })
}

/// A held-out terrain, possibly oriented along the robot's heading (degrees).
struct Condition {
    name: String,
    /// The terrain for a robot whose home heading is the argument.
    terrain: Box<dyn Fn(f64) -> Terrain + Sync>,
    /// Evaluated in Rapier too.
    rapier: bool,
}

/// One robot on one ground: MuJoCo, and Rapier where it ran.
type Pair = (EngineResult, Option<EngineResult>);

fn rugged(amplitude: f64, seed: u64) -> Terrain {
    let text = format!("terrain = \"rugged\"\namplitude = {amplitude}\nseed = {seed}\n");
    toml::from_str(&text).expect("a rugged terrain parses")
}

fn steps(height: f64, direction: f64) -> Terrain {
    let text = format!("terrain = \"steps\"\nheight = {height}\ndirection = {direction}\n");
    toml::from_str(&text).expect("a staircase parses")
}

fn usage() -> ! {
    eprintln!(
        "usage: terrain_transfer RUN_DIR [--out DIR] [--field-seed S] [--no-rapier]\n\
         RUN_DIR holds config.toml and robots/front_NN/genome.json (a finished `modevo run`)"
    );
    std::process::exit(2)
}

/// The run's distinct front robots (by what their simulation sees), labelled front_NN.
fn front(run: &Path, config: &Config) -> Vec<(String, Robot)> {
    let dir = run.join("robots");
    let mut names: Vec<String> = or_exit(std::fs::read_dir(&dir).map_err(|e| {
        format!(
            "{}: {e} (a finished run has robots/front_NN/)",
            dir.display()
        )
    }))
    .filter_map(|e| e.ok())
    .map(|e| e.file_name().to_string_lossy().into_owned())
    .filter(|n| n.starts_with("front_"))
    .collect();
    names.sort();
    let mut out: Vec<(String, Robot)> = Vec::new();
    for name in names {
        let path = dir.join(&name).join("genome.json");
        let g = or_exit(Genome::load_list(&path)).into_iter().next();
        let Some(g) = g else { continue };
        let robot = Robot::develop(&g, &config.develop());
        if out.iter().all(|(_, r)| r.sim_key() != robot.sim_key()) {
            out.push((name, robot));
        }
    }
    if out.is_empty() {
        or_exit::<(), _>(Err(format!("{} has no front robots", dir.display())));
    }
    out
}

/// Evaluates one robot on `terrain` in MuJoCo or Rapier under `base` with its ground
/// replaced.
fn eval_on(robot: &Robot, base: &Protocol, terrain: &Terrain, rapier: bool) -> Evaluation {
    let mut p = base.clone();
    p.ground = Arc::new(or_exit(terrain.ground()));
    let robots = std::slice::from_ref(robot);
    let mut e = if rapier {
        evaluate(&RapierBackend::default(), robots, &p)
    } else {
        evaluate(&MujocoBackend, robots, &p)
    };
    e.remove(0)
}

fn fmt(x: Option<f64>, digits: usize) -> String {
    x.filter(|v| v.is_finite())
        .map_or("–".into(), |v| format!("{v:.digits$}"))
}

/// `a / b` when `b` is a meaningful baseline (|b| ≥ 1 mm), else None.
fn kept(a: f64, b: f64) -> Option<f64> {
    (b.abs() >= 1e-3).then(|| a / b)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut run: Option<PathBuf> = None;
    let mut out: Option<PathBuf> = None;
    let mut field_seed = 1u64;
    let mut with_rapier = true;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = Some(it.next().unwrap_or_else(|| usage()).into()),
            "--field-seed" => {
                field_seed = or_exit(
                    it.next()
                        .unwrap_or_else(|| usage())
                        .parse::<u64>()
                        .map_err(|e| format!("--field-seed: {e}")),
                )
            }
            "--no-rapier" => with_rapier = false,
            "-h" | "--help" => usage(),
            s if s.starts_with('-') => usage(),
            s => run = Some(s.into()),
        }
    }
    let run = run.unwrap_or_else(|| usage());
    let out = out.unwrap_or_else(|| run.join("terrain_transfer"));
    let config = or_exit(Config::load(&run.join("config.toml")));
    let base = config.protocol();
    let home = config.environment.clone();
    let robots = front(&run, &config);
    let home_name = format!("home ({})", home.kind());
    eprintln!(
        "{}: {} distinct front robots, home ground {}, {} replicate(s) aggregated by {:?}",
        run.display(),
        robots.len(),
        home.kind(),
        config.evaluation.replicates,
        config.evaluation.aggregate
    );

    // Home first, in both engines: its MuJoCo heading orients the slopes and the stairs.
    let home_eval: Vec<(Evaluation, Option<Evaluation>)> = robots
        .par_iter()
        .map(|(_, r)| {
            let mj = eval_on(r, &base, &home, false);
            let ra = with_rapier.then(|| eval_on(r, &base, &home, true));
            (mj, ra)
        })
        .collect();
    let headings: Vec<f64> = home_eval
        .iter()
        .map(|(e, _)| e.direction[1].atan2(e.direction[0]).to_degrees())
        .collect();

    let mut conditions: Vec<Condition> = Vec::new();
    if !home.is_flat() {
        conditions.push(Condition {
            name: "flat".into(),
            terrain: Box::new(|_| Terrain::Flat),
            rapier: false,
        });
    }
    for angle in [10.0, -10.0] {
        conditions.push(Condition {
            name: format!("slope {angle:+}° along heading"),
            terrain: Box::new(move |h| Terrain::Slope {
                angle,
                direction: h,
            }),
            rapier: false,
        });
    }
    for amplitude in [0.02, 0.05] {
        conditions.push(Condition {
            name: format!("rugged {amplitude} m (seed {field_seed})"),
            terrain: Box::new(move |_| rugged(amplitude, field_seed)),
            rapier: with_rapier,
        });
    }
    conditions.push(Condition {
        name: "steps 0.02 m along heading".into(),
        terrain: Box::new(|h| steps(0.02, h)),
        rapier: false,
    });

    // Every (condition, robot, engine) job at once, over the thread pool.
    let jobs: Vec<(usize, usize, bool)> = (0..conditions.len())
        .flat_map(|c| {
            let rapier = conditions[c].rapier;
            (0..robots.len()).flat_map(move |r| {
                std::iter::once((c, r, false)).chain(rapier.then_some((c, r, true)))
            })
        })
        .collect();
    let t = std::time::Instant::now();
    let results: Vec<Evaluation> = jobs
        .par_iter()
        .map(|&(c, r, rapier)| {
            let terrain = (conditions[c].terrain)(headings[r]);
            eval_on(&robots[r].1, &base, &terrain, rapier)
        })
        .collect();
    eprintln!(
        "{} evaluations in {:.0} s",
        jobs.len() + robots.len() * (1 + usize::from(with_rapier)),
        t.elapsed().as_secs_f64()
    );

    let how = config.evaluation.aggregate;
    let of = |e: &Evaluation| EngineResult::of(e, how);
    // Per condition (home first), per robot: (MuJoCo, Rapier if run).
    let mut table: Vec<(String, Vec<Pair>)> = vec![(
        home_name.clone(),
        home_eval
            .iter()
            .map(|(m, r)| (of(m), r.as_ref().map(of)))
            .collect(),
    )];
    for (c, cond) in conditions.iter().enumerate() {
        let mut rows = Vec::new();
        for r in 0..robots.len() {
            let pick = |rapier: bool| {
                jobs.iter()
                    .position(|&j| j == (c, r, rapier))
                    .map(|k| of(&results[k]))
            };
            rows.push((pick(false).expect("MuJoCo ran"), pick(true)));
        }
        table.push((cond.name.clone(), rows));
    }

    // transfer.csv
    let mut csv = String::from(
        "robot,modules,joints,home_heading_deg,terrain,engine,stable,dis,worst_progress,heading_deg,dis_kept,worst_progress_kept\n",
    );
    for (name, rows) in &table {
        for (r, (mj, ra)) in rows.iter().enumerate() {
            let (label, robot) = &robots[r];
            let homes = &table[0].1[r];
            for (engine, e, h) in [
                ("mujoco", Some(mj), Some(&homes.0)),
                ("rapier", ra.as_ref(), homes.1.as_ref()),
            ] {
                let (Some(e), Some(h)) = (e, h) else { continue };
                let _ = writeln!(
                    csv,
                    "{label},{},{},{:.1},\"{name}\",{engine},{},{:.5},{:.5},{:.1},{},{}",
                    robot.body.modules.len(),
                    robot.body.joints.len(),
                    headings[r],
                    e.stable,
                    e.dis,
                    e.worst_progress,
                    e.heading_deg,
                    fmt(kept(e.dis, h.dis), 4),
                    fmt(kept(e.worst_progress, h.worst_progress), 4),
                );
            }
        }
    }

    // transfer.md
    let mut md = String::new();
    let _ = writeln!(
        md,
        "Run {} ({} distinct front robots; config {}; home ground: {}; {} replicate(s), {:?}). \
         Fractions are per robot against its own home value (robots with |home value| < 1 mm left out), then the median over robots.\n",
        run.display(),
        robots.len(),
        run.join("config.toml").display(),
        home.kind(),
        config.evaluation.replicates,
        how
    );
    let _ = writeln!(
        md,
        "| terrain (MuJoCo) | stable | median dis (m) | median worst progress (m) | median dis kept | median worst progress kept | robots with dis kept ≥ ½ |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    for (name, rows) in &table {
        let ok: Vec<usize> = (0..rows.len()).filter(|&r| rows[r].0.stable).collect();
        let dis: Vec<f64> = ok.iter().map(|&r| rows[r].0.dis).collect();
        let wp: Vec<f64> = ok.iter().map(|&r| rows[r].0.worst_progress).collect();
        let dk: Vec<f64> = ok
            .iter()
            .filter_map(|&r| kept(rows[r].0.dis, table[0].1[r].0.dis))
            .collect();
        let wk: Vec<f64> = ok
            .iter()
            .filter_map(|&r| kept(rows[r].0.worst_progress, table[0].1[r].0.worst_progress))
            .collect();
        let half = dk.iter().filter(|&&k| k >= 0.5).count();
        let _ = writeln!(
            md,
            "| {name} | {}/{} | {} | {} | {} | {} | {half}/{} |",
            ok.len(),
            rows.len(),
            fmt(median(&dis), 3),
            fmt(median(&wp), 3),
            fmt(median(&dk), 2),
            fmt(median(&wk), 2),
            dk.len()
        );
    }
    let _ = writeln!(
        md,
        "\nPer robot (MuJoCo): dis (m) / worst failure progress (m).\n"
    );
    let _ = write!(md, "| robot | modules | home heading |");
    for (name, _) in &table {
        let _ = write!(md, " {name} |");
    }
    let _ = writeln!(md);
    let _ = writeln!(md, "|---|---|---|{}", "---|".repeat(table.len()));
    for (r, (label, robot)) in robots.iter().enumerate() {
        let _ = write!(
            md,
            "| {label} | {} | {:.0}° |",
            robot.body.modules.len(),
            headings[r]
        );
        for (_, rows) in &table {
            let e = &rows[r].0;
            let _ = write!(
                md,
                " {:.3} / {:.3}{} |",
                e.dis,
                e.worst_progress,
                if e.stable { "" } else { " (unstable)" }
            );
        }
        let _ = writeln!(md);
    }

    let mut engines = String::from(
        "ground,robots,stable_both,spearman_dis,heading_agreement,median_dis_ratio,spearman_worst_progress,median_dis_mujoco,median_dis_rapier\n",
    );
    if with_rapier {
        let _ = writeln!(
            md,
            "\nMuJoCo against Rapier (crates/evolve/src/crossval; statistics over the robots stable in both).\n"
        );
        let _ = writeln!(
            md,
            "| ground | stable in both | Spearman ρ(dis) | headings within 45° | median Rapier/MuJoCo dis | Spearman ρ(worst progress) | median dis MuJoCo / Rapier (m) |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|");
        for (name, rows) in &table {
            if rows.iter().any(|r| r.1.is_none()) {
                continue;
            }
            let cross: Vec<Row> = rows
                .iter()
                .zip(&robots)
                .map(|((m, r), (label, robot))| Row {
                    label: label.clone(),
                    copies: vec![],
                    modules: robot.body.modules.len(),
                    joints: robot.body.joints.len(),
                    reference: m.clone(),
                    other: r.clone().expect("checked"),
                    progress: [vec![], vec![]],
                })
                .collect();
            let s = summarise(&cross, Engines::MUJOCO_RAPIER);
            let _ = writeln!(
                md,
                "| {name} | {}/{} | {} | {} | {} | {} | {} / {} |",
                s.stable_both,
                s.robots,
                fmt(s.spearman_dis, 2),
                fmt(s.heading_agreement, 2),
                fmt(s.median_dis_ratio, 2),
                fmt(s.spearman_worst_progress, 2),
                fmt(s.median_dis_reference, 3),
                fmt(s.median_dis_other, 3),
            );
            let _ = writeln!(
                engines,
                "\"{name}\",{},{},{},{},{},{},{},{}",
                s.robots,
                s.stable_both,
                fmt(s.spearman_dis, 4),
                fmt(s.heading_agreement, 4),
                fmt(s.median_dis_ratio, 4),
                fmt(s.spearman_worst_progress, 4),
                fmt(s.median_dis_reference, 5),
                fmt(s.median_dis_other, 5),
            );
        }
    }

    or_exit(std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display())));
    for (file, text) in [
        ("transfer.csv", &csv),
        ("engines.csv", &engines),
        ("transfer.md", &md),
    ] {
        let path = out.join(file);
        or_exit(std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display())));
    }
    print!("{md}");
    eprintln!("wrote {}", out.display());
}
