//! `modevo study STUDY.toml --out DIR`: every run of every condition of a study
//! (crates/evolve/src/study, docs/study.md), resumable like an experiment.

use super::run::{drive_run, pool, report, stop_flag};
use super::{flags, Outcome};
use anyhow::{bail, Result};
use clap::Args;
use modevo::config::Config;
use modevo::experiment::Edits;
use modevo::study::{self, Study, StudyRecord, STUDY_FILE};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

#[derive(Args, Debug)]
pub(crate) struct StudyArgs {
    /// Study file (TOML: [study] and [conditions.<name>]; docs/study.md).
    pub(crate) study: PathBuf,
    /// Study folder: one experiment folder per condition (default runs/<study name>).
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Worker threads (overrides experiment.threads; 0 = one per core).
    #[arg(long)]
    pub(crate) threads: Option<usize>,
    /// Run only run K of the study (condition K / runs, run K mod runs), e.g. one job of
    /// a Slurm job array; defaults to $SLURM_ARRAY_TASK_ID when that is set (alias:
    /// --task).
    #[arg(long, value_name = "K", alias = "task")]
    pub(crate) array_index: Option<usize>,
    /// No progress output at all.
    #[arg(long, short)]
    pub(crate) quiet: bool,
}

#[derive(Args, Debug)]
pub(crate) struct CompareArgs {
    /// Study folder (the --out of `modevo study`).
    dir: PathBuf,
    /// Output folder (default DIR/compare).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Skip the held-out damage (MuJoCo and Rapier): only the in-sample numbers.
    #[arg(long)]
    no_held_out: bool,
    /// Skip Rapier's held-out measurement.
    #[arg(long)]
    no_rapier: bool,
    /// Robots walking less than this intact (m) get no kept fraction.
    #[arg(long, default_value_t = 0.05)]
    min_dis: f64,
    /// Worker threads (0 = one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
}

pub(crate) fn compare(a: CompareArgs) -> Result<Outcome> {
    if !study::is_study_folder(&a.dir) {
        bail!(
            "{} is not a study folder (no {STUDY_FILE}): compare takes the --out of `modevo study`",
            a.dir.display()
        );
    }
    if !(a.min_dis.is_finite() && a.min_dis >= 0.0) {
        bail!(
            "--min-dis must be a number of metres ≥ 0, got {}",
            a.min_dis
        );
    }
    let out = a.out.clone().unwrap_or_else(|| a.dir.join("compare"));
    let opts = modevo::report::compare::CompareOptions {
        held_out: !a.no_held_out,
        rapier: !a.no_rapier && cfg!(feature = "rapier"),
        min_dis: a.min_dis,
        progress: true,
        ..Default::default()
    };
    let pool = pool(a.threads)?;
    let c = pool.install(|| modevo::report::compare::compare(&a.dir, &out, &opts))?;
    println!(
        "{} conditions, {} runs, {} robots re-measured, {} comparisons: {}",
        c.conditions.len(),
        c.runs.len(),
        c.robots.len(),
        c.comparisons.len(),
        out.join("compare.md").display()
    );
    Ok(Outcome::Ok)
}

pub(crate) fn run(a: StudyArgs) -> Result<Outcome> {
    let study = Study::load(&a.study)?;
    if let Some(c) = study
        .conditions
        .iter()
        .find(|c| c.config.task.kind == "external")
    {
        bail!(
            "{}: condition {}: `task.kind` is \"external\": its objectives are computed by the \
             program that drives the run (Python: modevo.Run.create); modevo study cannot \
             compute them",
            a.study.display(),
            c.name
        );
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("runs").join(&study.name));
    let (record, conditions) = study::prepare(&study, &out)?;
    let array_index = flags::array_index(a.array_index)?;
    drive(
        &record,
        &conditions,
        &out,
        array_index,
        a.threads,
        a.quiet,
        Edits::Refuse,
    )
}

/// `modevo resume DIR` of a study folder: every run of every condition, continued or
/// started; `edits` says whether records edited since modevo wrote them are accepted.
pub(crate) fn resume(
    dir: &Path,
    threads: Option<usize>,
    quiet: bool,
    edits: Edits,
) -> Result<Outcome> {
    let (record, configs) = study::open(dir, edits)?;
    drive(&record, &configs, dir, None, threads, quiet, edits)
}

/// Runs the study's runs: all of them (run 0 of every condition first, then run 1, …, so
/// that an interrupted study stays balanced), or the run at `array_index` only.
#[allow(clippy::too_many_arguments)]
fn drive(
    record: &StudyRecord,
    configs: &[Config],
    out: &Path,
    array_index: Option<usize>,
    threads: Option<usize>,
    quiet: bool,
    edits: Edits,
) -> Result<Outcome> {
    let stop = stop_flag();
    let log = Mutex::new(());
    let statuses = study::drive(
        record,
        configs,
        out,
        array_index,
        edits,
        |config, opened| {
            if let Some(w) = &opened.warning {
                eprintln!("warning: {w}");
            }
            let pool = pool(threads.unwrap_or(config.experiment.threads))?;
            pool.install(|| drive_run(opened.run, quiet, &stop, &log))
        },
    )?;
    if !quiet {
        println!("study folder: {}", out.display());
    }
    Ok(report(&statuses, quiet))
}
