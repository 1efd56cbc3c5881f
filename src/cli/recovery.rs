//! `repertoire` and `recover`: behaviour repertoires and Intelligent Trial and Error
//! (docs/recovery.md).

use super::robot::{load_genome, ConfigArg};
use super::run::{pool, stop_flag};
use super::{flags, Outcome};
use anyhow::{bail, Context, Result};
use clap::Args;
use modevo::config::MAX_TRAVEL_DISTANCE;
use modevo::eval::FailureMode;
use modevo::experiment::Edits;
use modevo::moo::map_elites::MapElitesParams;
use modevo::recovery::{
    build_repertoire_with, draw_recovery, recover as itae, RecoverSettings, Recovery,
    RepertoireSettings, RepertoireState, RepertoireStatus,
};
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

/// Largest `--evaluations`: 10⁴× the default (the search shows progress and stops on
/// Ctrl-C, and a finished repertoire can be continued with more).
const MAX_EVALUATIONS: u64 = 100_000_000;
/// Largest `--bins`: a 1000 × 1000 grid (a million cells; the default is 20 × 20).
const MAX_BINS: u64 = 1_000;
/// Largest `--batch` and `--initial`: candidates are drawn and held a batch at a time
/// (`--batch 2147483647` asked for 51 GB at once).
const MAX_BATCH: u64 = 100_000;

#[derive(Args, Debug)]
pub(crate) struct RepertoireArgs {
    /// Genome file (JSON) of the robot.
    genome: PathBuf,
    /// Output folder; a folder holding this robot's repertoire is continued.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    config: ConfigArg,
    /// Total evaluations (intact trials), 1 to 10⁸.
    #[arg(long, default_value_t = 10_000)]
    evaluations: u64,
    /// Cells per side of the (Δx, Δy) grid, at most 1000.
    #[arg(long, default_value_t = 20)]
    bins: usize,
    /// The grid spans [−RANGE, RANGE]² metres (RANGE at most 1000).
    #[arg(long, default_value_t = 1.0)]
    range: f64,
    /// Candidates per batch (one checkpoint per batch), at most 100000.
    #[arg(long, default_value_t = 64)]
    batch: usize,
    /// Candidates drawn at random before variation starts, at most 100000.
    #[arg(long, default_value_t = 128)]
    initial: usize,
    /// Seed of the search.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads (0 = one per core; at most 16 per core, at least 64).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// No progress output.
    #[arg(long, short)]
    quiet: bool,
    /// Continue a repertoire whose repertoire.json or progress.csv was edited since modevo
    /// wrote it; the edit is recorded in repertoire.json. Without it, an edit is refused.
    #[arg(long)]
    accept_edits: bool,
}

pub(crate) fn repertoire(a: RepertoireArgs) -> Result<Outcome> {
    flags::positive("--range", a.range, "metres")?;
    flags::at_most(
        "--range",
        a.range,
        MAX_TRAVEL_DISTANCE,
        "m",
        ", far beyond what a robot travels in a run (the fastest modevo evolved: 1.4 m in 10 s; displacements beyond the range fall into the border cells)",
    )?;
    if a.evaluations == 0 || a.bins == 0 || a.batch == 0 {
        bail!(
            "--evaluations, --bins and --batch must be at least 1, got {}, {} and {}",
            a.evaluations,
            a.bins,
            a.batch
        );
    }
    for (flag, v, max) in [
        ("--evaluations", a.evaluations, MAX_EVALUATIONS),
        ("--bins", a.bins as u64, MAX_BINS),
        ("--batch", a.batch as u64, MAX_BATCH),
        ("--initial", a.initial as u64, MAX_BATCH),
    ] {
        if v > max {
            bail!("{flag} must be at most {max}, got {v}");
        }
    }
    let config = a.config.load()?;
    let genome = load_genome(&a.genome)?;
    let settings = RepertoireSettings {
        evaluations: a.evaluations,
        bins: a.bins,
        range: a.range,
        seed: a.seed,
        map_elites: MapElitesParams {
            batch: a.batch,
            initial: a.initial,
            ..MapElitesParams::default()
        },
    };
    let stop = stop_flag();
    let t = Instant::now();
    let quiet = a.quiet;
    let status = pool(a.threads)?.install(|| {
        let edits = if a.accept_edits {
            Edits::Accept
        } else {
            Edits::Refuse
        };
        build_repertoire_with(
            &a.out,
            &genome,
            &config,
            &settings,
            edits,
            &stop,
            |n, filled| {
                if !quiet {
                    eprintln!(
                        "{n} evaluations, {filled} cells filled ({:.1} evaluations/s)",
                        n as f64 / t.elapsed().as_secs_f64()
                    );
                }
            },
        )
    })?;
    let s = RepertoireState::load(&a.out)?;
    println!(
        "{}: {} of {} cells filled after {} evaluations (QD score {:.2}); archive.csv, archive.png",
        a.out.display(),
        s.search.archive.len(),
        s.search.grid.cells(),
        s.search.evaluations,
        s.search.qd_score()
    );
    Ok(match status {
        RepertoireStatus::Finished => Outcome::Ok,
        RepertoireStatus::Interrupted => {
            eprintln!(
                "interrupted: run the same command again to continue {}",
                a.out.display()
            );
            Outcome::Problem
        }
    })
}

#[derive(Args, Debug)]
pub(crate) struct RecoverArgs {
    /// A repertoire folder (`modevo repertoire --out`).
    dir: PathBuf,
    /// The failed joint (0-based), or `all` for each joint in turn.
    #[arg(long)]
    fail: String,
    /// Damage mode.
    #[arg(long, default_value = "passive")]
    mode: String,
    /// Trial budget.
    #[arg(long, default_value_t = 20)]
    max_trials: usize,
    /// Stop once a trial reaches ALPHA × the best expected progress.
    #[arg(long, default_value_t = 0.9)]
    alpha: f64,
    /// UCB exploration weight (≥ 0).
    #[arg(long, default_value_t = 0.05)]
    kappa: f64,
    /// Print one JSON object per failure (also written to DIR/recovery_jJ.json).
    #[arg(long)]
    json: bool,
}

pub(crate) fn recover(a: RecoverArgs) -> Result<Outcome> {
    flags::within("--alpha", a.alpha, 0.0, 1.0, "")?;
    flags::non_negative("--kappa", a.kappa, "")?;
    let mode = FailureMode::parse(&a.mode).with_context(|| {
        format!(
            "--mode {}: not a damage mode (passive, locked, weak, sensor_loss)",
            a.mode
        )
    })?;
    if mode == FailureMode::LimbLoss {
        bail!("--mode limb_loss changes the body, which a repertoire of this body cannot cover");
    }
    let state = RepertoireState::load(&a.dir)?;
    let config = state.config()?;
    let joints = modevo::phenotype::develop(&state.genome, &config.develop())
        .joints
        .len();
    let list: Vec<usize> = if a.fail == "all" {
        (0..joints).collect()
    } else {
        vec![a
            .fail
            .parse()
            .with_context(|| format!("--fail {}: give a joint number or `all`", a.fail))?]
    };
    let settings = RecoverSettings {
        kappa: a.kappa,
        alpha: a.alpha,
        max_trials: a.max_trials,
        mode,
        ..RecoverSettings::default()
    };
    let mut out = std::io::stdout().lock();
    if !a.json {
        writeln!(
            out,
            "joint  no adaptation  recovered  trials  (progress along the intact direction, m)"
        )?;
    }
    let mut intact_dis = f64::NAN;
    for j in list {
        let t = Instant::now();
        let r: Recovery = itae(&a.dir, j, &settings)?;
        intact_dis = r.intact_dis;
        let path = a.dir.join(format!("recovery_j{j}.json"));
        let text = serde_json::to_string_pretty(&r).expect("a recovery serialises");
        std::fs::write(&path, &text).with_context(|| format!("cannot write {}", path.display()))?;
        draw_recovery(&a.dir, &r)?;
        if a.json {
            writeln!(out, "{}", serde_json::to_string(&r).expect("serialises"))?;
        } else {
            writeln!(
                out,
                "{j:>5}  {:>13.4}  {:>9.4}  {:>6}{}  ({:.1} s)",
                r.no_adaptation,
                r.recovered,
                r.trials_needed,
                if r.converged { "" } else { "+" },
                t.elapsed().as_secs_f64()
            )?;
        }
    }
    if !a.json {
        writeln!(
            out,
            "intact: dis {:.4} m with its own controller; `+`: the trial budget ran out first",
            intact_dis
        )?;
    }
    Ok(Outcome::Ok)
}
