//! `modevo run` and `modevo resume`: experiments with progress, checkpoints and Ctrl-C.

use super::Outcome;
use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use modevo::config::Config;
use modevo::experiment::{run_folder_name, Edits, GenerationSummary, Run, RunStatus};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

#[derive(Args, Debug)]
pub(crate) struct RunArgs {
    /// Experiment config (TOML; see docs/config.md).
    #[arg(long, default_value = "configs/quick.toml")]
    config: PathBuf,
    /// Experiment folder; run k goes to DIR/run_00k (default runs/<experiment name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Master seed (overrides experiment.seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Number of runs (overrides experiment.runs).
    #[arg(long)]
    runs: Option<usize>,
    /// Offspring generations (overrides experiment.generations).
    #[arg(long)]
    generations: Option<usize>,
    /// Worker threads (overrides experiment.threads; 0 = one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Physics engine (overrides physics.engine): `mujoco` (MuJoCo 2.2), `mujoco-4` (the
    /// current MuJoCo) or `rapier`.
    #[arg(long, value_parser = super::flags::engine)]
    engine: Option<modevo::sim::Engine>,
    /// Run only run I of the experiment (0-based), e.g. one job of a Slurm job array;
    /// defaults to $SLURM_ARRAY_TASK_ID when that is set (alias: --run-index).
    #[arg(long, value_name = "I", alias = "run-index")]
    array_index: Option<usize>,
    #[command(flatten)]
    output: OutputArgs,
}

#[derive(Args, Debug)]
pub(crate) struct ResumeArgs {
    /// A run folder (holding checkpoint.json) or an experiment folder of run folders.
    dir: PathBuf,
    /// Worker threads (overrides experiment.threads; 0 = one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// New total number of offspring generations: extends finished runs (or ends unfinished
    /// ones earlier); recorded in each run's config.toml. Results are the same as a run
    /// started with this many generations.
    #[arg(long)]
    generations: Option<usize>,
    /// Continue although the records were edited since modevo wrote them (a config key, a
    /// history file, a checkpoint, study.toml): the edits are recorded (run.json's or
    /// study.json's `amendments`) and shown by `modevo status` and the report. Without it
    /// an edit is refused, naming the file and what changed.
    #[arg(long)]
    accept_edits: bool,
    #[command(flatten)]
    output: OutputArgs,
}

#[derive(Args, Debug)]
pub(crate) struct OutputArgs {
    /// No progress output at all.
    #[arg(long, short)]
    quiet: bool,
}

/// Set by Ctrl-C, SIGTERM (Slurm's scancel, preemption, requeue) or SIGHUP: the runs stop
/// after checkpointing their current generation; a second signal exits at once.
pub(crate) fn stop_flag() -> Arc<AtomicBool> {
    static FLAG: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let f = Arc::new(AtomicBool::new(false));
        let g = f.clone();
        let _ = ctrlc::set_handler(move || {
            if g.swap(true, Ordering::SeqCst) {
                std::process::exit(130); // second Ctrl-C: stop now
            }
            eprintln!("\ninterrupt: finishing the current generation (or batch), then checkpointing (interrupt again to quit now)");
        });
        f
    })
    .clone()
}

/// Progress reporting: a bar on a terminal, plain lines otherwise, nothing with --quiet.
struct Progress {
    bar: Option<ProgressBar>,
    plain: bool,
    start: Instant,
    total: u64,
}

impl Progress {
    fn new(quiet: bool, label: &str, total_generations: u64, done: u64) -> Progress {
        let terminal = std::io::stderr().is_terminal();
        let bar = (!quiet && terminal).then(|| {
            let b = ProgressBar::with_draw_target(
                Some(total_generations),
                ProgressDrawTarget::stderr(),
            );
            b.set_style(
                ProgressStyle::with_template("{prefix} [{bar:30}] gen {pos}/{len} {msg} ETA {eta}")
                    .expect("valid template")
                    .progress_chars("=> "),
            );
            b.set_prefix(label.to_owned());
            b.set_position(done);
            b
        });
        Progress {
            bar,
            plain: !quiet && !terminal,
            start: Instant::now(),
            total: total_generations,
        }
    }

    fn update(&self, label: &str, s: &GenerationSummary, evaluated_since_start: u64) {
        let rate = evaluated_since_start as f64 / self.start.elapsed().as_secs_f64().max(1e-9);
        let msg = format!(
            "{rate:.1} robots/s  HV {:.4}  best dis {:.3} m  best rem {:.3} m",
            s.hypervolume, s.best_dis, s.best_rem
        );
        if let Some(b) = &self.bar {
            b.set_position(s.generation as u64);
            b.set_message(msg);
        } else if self.plain {
            eprintln!("{label} gen {}/{}: {msg}", s.generation, self.total);
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish();
        }
    }
}

/// A pool of `threads` workers (0 = one per core), refused above
/// [`modevo::config::max_threads`] so a typo cannot start 100 000 threads.
pub(crate) fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    if let Err(reason) = modevo::config::check_threads(threads) {
        bail!("worker threads (--threads or experiment.threads) {reason}");
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the worker threads")
}

/// Drives one run to the end (or to an interrupt), reporting progress.
pub(crate) fn drive_run(
    mut run: Run,
    quiet: bool,
    stop: &AtomicBool,
    log: &Mutex<()>,
) -> Result<RunStatus> {
    let label = run.dir.display().to_string();
    let start_evals = run.checkpoint.evaluations;
    let progress = Progress::new(
        quiet,
        &label,
        run.config.experiment.generations as u64,
        run.checkpoint.generation as u64,
    );
    let status = run.advance(stop, |s| {
        let _guard = log.lock();
        progress.update(&label, s, s.evaluations - start_evals);
    })?;
    progress.finish();
    Ok(status)
}

pub(crate) fn report(statuses: &[(PathBuf, RunStatus)], quiet: bool) -> Outcome {
    let mut interrupted = false;
    for (dir, s) in statuses {
        match s {
            RunStatus::Finished => {
                if !quiet {
                    println!("finished: {}", dir.display());
                }
            }
            RunStatus::Interrupted(g) => {
                interrupted = true;
                println!(
                    "interrupted after generation {g}: {} (continue with `modevo resume {}`)",
                    dir.display(),
                    dir.display()
                );
            }
        }
    }
    if interrupted {
        Outcome::Problem
    } else {
        Outcome::Ok
    }
}

pub(crate) fn run(a: RunArgs) -> Result<Outcome> {
    if modevo::study::is_study_file(&a.config) {
        // A study given where a config goes (Slurm's experiment.sbatch): its runs, or
        // the one at the array index.
        if a.seed.is_some() || a.runs.is_some() || a.generations.is_some() || a.engine.is_some() {
            bail!(
                "{} is a study file: --seed, --runs, --generations and --engine apply to a config (set them in the study's base or conditions)",
                a.config.display()
            );
        }
        return super::study::run(super::study::StudyArgs {
            study: a.config,
            out: a.out,
            threads: a.threads,
            array_index: a.array_index,
            quiet: a.output.quiet,
        });
    }
    let mut config = Config::load(&a.config)?;
    let e = &mut config.experiment;
    if let Some(s) = a.seed {
        e.seed = s;
    }
    if let Some(r) = a.runs {
        e.runs = r;
    }
    if let Some(g) = a.generations {
        e.generations = g;
    }
    if let Some(t) = a.threads {
        e.threads = t;
    }
    if let Some(engine) = a.engine {
        config.physics.engine = engine.name().to_owned();
    }
    config.validate(&a.config.display().to_string())?;
    if config.task.kind == "external" {
        bail!(
            "{}: `task.kind` is \"external\": this experiment's objectives are computed by \
             the program that drives it (Python: modevo.Run.create / Run.open(..., \
             objectives=f)); modevo run and resume cannot compute them",
            a.config.display()
        );
    }
    let index = super::flags::array_index(a.array_index)?;
    let runs: Vec<usize> = match index {
        Some(i) if i >= config.experiment.runs => {
            bail!(
                "array index {i} is out of range: the experiment has {} runs (0..{})",
                config.experiment.runs,
                config.experiment.runs
            )
        }
        Some(i) => vec![i],
        None => (0..config.experiment.runs).collect(),
    };
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("runs").join(&config.experiment.name));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let stop = stop_flag();
    let log = Mutex::new(());
    let quiet = a.output.quiet;
    let pool = pool(config.experiment.threads)?;
    let one = |i: usize| -> Result<(PathBuf, RunStatus)> {
        let dir = out.join(run_folder_name(i));
        // A requeued array task (or a repeated command) continues its run instead of failing.
        let opened = Run::open_or_create(&config, i, &dir, Edits::Refuse)?;
        if let Some(w) = &opened.warning {
            eprintln!("warning: {w}");
        }
        if opened.continued && !quiet {
            eprintln!(
                "{}: continuing from generation {}",
                dir.display(),
                opened.run.checkpoint.generation
            );
        }
        let run = opened.run;
        Ok((dir.clone(), drive_run(run, quiet, &stop, &log)?))
    };
    let statuses: Vec<(PathBuf, RunStatus)> = pool.install(|| {
        if config.experiment.parallel_runs {
            runs.par_iter().map(|&i| one(i)).collect::<Result<Vec<_>>>()
        } else {
            runs.iter().map(|&i| one(i)).collect::<Result<Vec<_>>>()
        }
    })?;
    if !quiet {
        println!("experiment folder: {}", out.display());
    }
    Ok(report(&statuses, quiet))
}

/// The run folders `modevo resume` continues under `dir` (the library's one rule,
/// `experiment::folders`); a `run_*` folder that never wrote `run.json` cannot be
/// continued, and is named.
pub(crate) fn run_folders(dir: &Path) -> Result<Vec<PathBuf>> {
    let found = modevo::experiment::folders::discover(dir)?;
    for d in &found.unstarted {
        eprintln!(
            "warning: {} has no run.json (its run stopped before writing anything): start it \
             again with `modevo run`",
            d.display()
        );
    }
    if found.runs.is_empty() {
        bail!(
            "{} holds no run folder that can be continued",
            dir.display()
        );
    }
    Ok(found.runs)
}

pub(crate) fn resume(a: ResumeArgs) -> Result<Outcome> {
    let edits = if a.accept_edits {
        Edits::Accept
    } else {
        Edits::Refuse
    };
    if modevo::study::is_study_folder(&a.dir) {
        if a.generations.is_some() {
            bail!(
                "{} is a study folder: --generations applies to run folders (resume each condition's folder)",
                a.dir.display()
            );
        }
        return super::study::resume(&a.dir, a.threads, a.output.quiet, edits);
    }
    let dirs = run_folders(&a.dir)?;
    let stop = stop_flag();
    let log = Mutex::new(());
    let mut statuses = Vec::new();
    for dir in dirs {
        let (mut run, warning) = Run::open_checked(&dir, None, edits)?;
        if let Some(w) = warning {
            eprintln!("warning: {w}");
        }
        if let Some(g) = a.generations {
            run.set_generations(g)?;
        }
        if let Some(t) = a.threads {
            run.config.experiment.threads = t;
        }
        let pool = pool(run.config.experiment.threads)?;
        if !a.output.quiet {
            eprintln!(
                "{}: continuing from generation {}",
                dir.display(),
                run.checkpoint.generation
            );
        }
        let status = pool.install(|| drive_run(run, a.output.quiet, &stop, &log))?;
        statuses.push((dir, status));
    }
    Ok(report(&statuses, a.output.quiet))
}
