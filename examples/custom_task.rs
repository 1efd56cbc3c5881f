//! A task of your own, run as an experiment: checkpoints, exact resume and the report.
//!
//! `KeepHeading` keeps the paper's first objective (the intact distance, maximised) and
//! replaces rem by the worst change of heading over the damaged runs, in degrees
//! (minimised; 180° for a robot that walks less than 5 cm): "keep walking in
//! the same direction when a motor fails", without a target. It can bound its objectives
//! from partial runs, so racing stays exact.
//!
//!     cargo run --release --example custom_task -- --out runs/keep_heading
//!
//! runs 2 generations, stops, resumes from the checkpoint to 4 and writes the report into
//! `<out>/report`. Run it again with the same `--out` and it only resumes (nothing left).

use modevo::config::Config;
use modevo::experiment::Run;
use modevo::moo::Sense;
use modevo::task::{self, Measured, ObjectiveParams, Objectives, Task, TaskRef};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// Below this intact distance (m) a robot has no heading to keep.
const MIN_DIS: f64 = 0.05;

struct KeepHeading;

impl KeepHeading {
    /// The angle (degrees) between the intact direction `d` and a damaged run's
    /// displacement; 180 for a run that does not move.
    fn turn(m: &Measured, d: [f64; 2], end: [f64; 2]) -> f64 {
        let v = [end[0] - m.start[0], end[1] - m.start[1]];
        let len = v[0].hypot(v[1]);
        if len < 1e-9 {
            return 180.0;
        }
        ((v[0] * d[0] + v[1] * d[1]) / len)
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    }
}

impl Task for KeepHeading {
    fn name(&self) -> &str {
        "keep_heading"
    }

    fn objective_names(&self) -> [&str; 2] {
        ["dis", "worst_turn_deg"]
    }

    fn senses(&self) -> [Sense; 2] {
        [Sense::Maximize, Sense::Minimize]
    }

    /// A robot that does not move (dis 0) turning the whole way round.
    fn reference(&self) -> [f64; 2] {
        [0.0, 180.0]
    }

    fn invalid(&self) -> [f64; 2] {
        [0.0, 1e9]
    }

    fn score(&self, m: &Measured, p: &ObjectiveParams) -> Objectives {
        // The paper's geometry gives the direction, the target and one outcome per run.
        let mut o = task::Paper.score(m, p);
        o.rem = m
            .failures
            .iter()
            .map(|(_, end)| Self::turn(m, o.direction, *end))
            .reduce(f64::max)
            .unwrap_or(180.0); // no joint: it cannot keep walking at all
        if o.dis < MIN_DIS {
            o.rem = 180.0; // below 5 cm there is no heading worth keeping
        }
        o
    }

    /// dis is exact after the intact run; the worst turn can only grow with more runs
    /// (0 bounds it before the first).
    fn bound(&self, m: &Measured, p: &ObjectiveParams) -> Option<[f64; 2]> {
        let o = self.score(m, p);
        let rem = if m.failures.is_empty() && m.pending > 0 && o.dis >= MIN_DIS {
            0.0
        } else {
            o.rem
        };
        Some([o.dis, rem])
    }
}

const CONFIG: &str = r#"
[experiment]
name = "keep_heading"
seed = 5
runs = 1
population = 8
generations = 4
[evaluation]
settle_time = 1.0
duration = 3.0
[development]
max_modules = 6
[task]
kind = "keep_heading"
"#;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let out = match args.iter().position(|a| a == "--out") {
        Some(k) => PathBuf::from(args.get(k + 1).expect("--out DIR")),
        None => PathBuf::from("runs/keep_heading"),
    };
    // Registered before any config naming it is read: run, resume and report alike.
    task::register("keep_heading", |_| Ok(TaskRef::new(KeepHeading)))
        .map_err(anyhow::Error::msg)?;
    let config = Config::from_toml(CONFIG, "examples/custom_task.rs")?;
    let dir = out.join("run_000");
    let stop = AtomicBool::new(false);
    let show = |s: &modevo::experiment::GenerationSummary| {
        println!(
            "generation {}: best dis {:.3} m, least worst turn {:.1}°",
            s.generation, s.best_dis, s.best_rem
        )
    };
    if !dir.join("checkpoint.json").exists() {
        let mut run = Run::create(&config, 0, &dir)?;
        run.set_generations(2)?;
        run.advance(&stop, show)?;
        println!("stopped after generation 2; resuming from the checkpoint");
    }
    let (mut run, note) = Run::open(&dir)?;
    if let Some(n) = note {
        println!("{n}");
    }
    run.set_generations(config.experiment.generations)?;
    run.advance(&stop, show)?;
    drop(run);
    let report = out.join("report");
    modevo::report::write_report(&[dir], &report)?;
    println!("report: {}", report.display());
    Ok(())
}
