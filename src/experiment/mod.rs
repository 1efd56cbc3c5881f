//! The experiment runner (paper §3.3, DESIGN §6): a run is a seed and a config; each
//! generation selects, crosses, mutates, evaluates and keeps the best μ of parents and
//! offspring (NSGA-II), and leaves its results and a checkpoint in the run folder.
//!
//! Run folder (docs/runs.md):
//! `config.toml` (resolved), `run.json`, `generations.csv`, `fronts.jsonl`,
//! `checkpoint.json` (+ `checkpoint.prev.json`), and at the end `final_population.json`,
//! `final_front.json` and `robots/front_NN/{robot.xml,controller.json,genome.json}`.

pub mod files;
pub mod history;
pub(crate) mod lock;
mod racing;
mod variation;

use history::History;
use lock::FolderLock;

pub use racing::{
    evaluate_external, evaluate_offspring, out_of_reach, EvalStats, ExternalObjectives, Simulated,
};

pub use variation::RobotVariation;

use crate::config::{Config, ConfigError};
use crate::eval::{Evaluation, Robot, TaskRef};
use crate::export::export_robot_with_protocol;
use crate::genome::Genome;
use crate::moo::{
    hypervolume_2d, make_offspring, replace_duplicates, survive, RankCrowding, Sense,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// The paper task's objectives as NSGA-II sees them: maximise dis, minimise rem (a run
/// uses its task's `senses`).
pub const SENSES: [Sense; 2] = [Sense::Maximize, Sense::Minimize];
/// The paper task's hypervolume reference point (dis = 0, rem = 1.5; a run uses its
/// task's `reference`).
pub const HV_REFERENCE: [f64; 2] = [0.0, 1.5];
/// Format version of `checkpoint.json`.
pub const CHECKPOINT_VERSION: u32 = 1;

/// Errors of the runner: bad input or I/O, each naming the file.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {reason}")]
    BadRunFolder { path: PathBuf, reason: String },
    /// The external objectives (`[task] kind = "external"`) failed; the generation in
    /// flight was not recorded.
    #[error("the run's objectives failed: {0}")]
    Objectives(String),
}

/// Whether `config`'s task and `external` go together: external objectives exactly when
/// `[task] kind = "external"`. `path` names the config in the error.
fn check_external(
    config: &Config,
    external: &Option<ExternalObjectives>,
    path: &str,
) -> Result<(), RunError> {
    let bad = |reason: &str| {
        RunError::Config(ConfigError::BadValue {
            path: path.to_owned(),
            field: "task.kind".into(),
            reason: reason.into(),
        })
    };
    match (config.task.kind == "external", external.is_some()) {
        (true, false) => Err(bad(
            "is \"external\": this run's objectives are computed by the program that drives it \
             (Python: modevo.Run.create / Run.open(..., objectives=f)); modevo run and resume \
             cannot compute them",
        )),
        (false, true) => Err(bad(&format!(
            "is \"{}\", but objectives were given: they need kind = \"external\"",
            config.task.kind
        ))),
        _ => Ok(()),
    }
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.to_owned(),
        source,
    }
}

/// One member of a population.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Individual {
    pub genome: Genome,
    pub evaluation: Evaluation,
}

impl Individual {
    fn objectives(&self) -> [f64; 2] {
        [self.evaluation.dis, self.evaluation.rem]
    }

    /// Worst forward progress over the failures (the intact distance if there are none).
    pub fn worst_progress(&self) -> f64 {
        self.evaluation.worst_progress()
    }
}

/// Everything needed to continue a run exactly.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Checkpoint {
    pub format_version: u32,
    /// Last completed generation (0 = the random initial population).
    pub generation: usize,
    /// Robots simulated so far.
    pub evaluations: u64,
    pub rng: ChaCha8Rng,
    pub population: Vec<Individual>,
}

/// `run.json`: where a run folder came from.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunInfo {
    pub experiment: String,
    pub run_index: usize,
    pub seed: u64,
    pub modevo_version: String,
    pub mujoco_version: String,
    pub started: String,
}

/// One row of `generations.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct GenerationSummary {
    pub generation: usize,
    pub evaluations: u64,
    pub hypervolume: f64,
    pub front_size: usize,
    pub best_dis: f64,
    pub best_dis_worst_progress: f64,
    pub best_dis_rem: f64,
    pub best_rem: f64,
    pub best_rem_dis: f64,
    pub best_rem_worst_progress: f64,
    pub median_dis: f64,
    pub median_rem: f64,
    pub wall_time_s: f64,
    /// Intact and failure runs simulated in this generation (`None`: a row written before
    /// the count was recorded).
    pub runs_simulated: Option<u64>,
    /// Runs that racing and phenotype reuse saved (0 with `racing = false`).
    pub runs_skipped: Option<u64>,
}

/// Header of `generations.csv`. The last three columns — the wall time and the cost in
/// simulated runs — are the only ones that vary between runs with the same results
/// (another machine, `racing` on or off).
pub const CSV_HEADER: &str = "generation,evaluations,hypervolume,front_size,best_dis,best_dis_worst_progress,best_dis_rem,best_rem,best_rem_dis,best_rem_worst_progress,median_dis,median_rem,wall_time_s,runs_simulated,runs_skipped";
/// The header before the run counts were added: folders that have it get empty counts for
/// their earlier rows when resumed.
pub const CSV_HEADER_V1: &str = "generation,evaluations,hypervolume,front_size,best_dis,best_dis_worst_progress,best_dis_rem,best_rem,best_rem_dis,best_rem_worst_progress,median_dis,median_rem,wall_time_s";

impl GenerationSummary {
    fn csv_row(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{:.3},{},{}\n",
            self.generation,
            self.evaluations,
            self.hypervolume,
            self.front_size,
            self.best_dis,
            self.best_dis_worst_progress,
            self.best_dis_rem,
            self.best_rem,
            self.best_rem_dis,
            self.best_rem_worst_progress,
            self.median_dis,
            self.median_rem,
            self.wall_time_s,
            count(self.runs_simulated),
            count(self.runs_skipped)
        )
    }
}

/// A count for the CSV: empty when unknown.
fn count(c: Option<u64>) -> String {
    c.map(|c| c.to_string()).unwrap_or_default()
}

/// Seed of run `index` of an experiment with master seed `seed` (SplitMix64 of both), so
/// runs are independent and any run can be started alone (cluster array tasks).
pub fn derive_seed(seed: u64, index: usize) -> u64 {
    let mut z = seed
        ^ (index as u64)
            .wrapping_add(1)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Folder name of run `index`.
pub fn run_folder_name(index: usize) -> String {
    format!("run_{index:03}")
}

/// A generation's offspring evaluated: by the external objectives when the run has them,
/// else with racing for a (μ+λ) survival keeping `mu` (racing.rs).
fn evaluate_generation(
    config: &Config,
    protocol: &crate::eval::Protocol,
    external: Option<&mut ExternalObjectives>,
    genomes: Vec<Genome>,
    known: &[Individual],
    mu: usize,
) -> Result<(Vec<Individual>, EvalStats), RunError> {
    match external {
        Some(f) => racing::evaluate_external(config, protocol, genomes, known, f)
            .map_err(RunError::Objectives),
        None => Ok(racing::evaluate_offspring(
            config, protocol, genomes, known, mu,
        )),
    }
}

/// Indices of the first front, ascending.
fn first_front(pop: &[Individual], task: &TaskRef) -> Vec<usize> {
    let pts: Vec<[f64; 2]> = pop.iter().map(Individual::objectives).collect();
    crate::moo::fast_non_dominated_sort(&pts, &task.senses())
        .into_iter()
        .next()
        .unwrap_or_default()
}

fn summarise(
    generation: usize,
    evaluations: u64,
    pop: &[Individual],
    wall: f64,
    stats: &EvalStats,
    task: &TaskRef,
) -> GenerationSummary {
    let front = first_front(pop, task);
    let pts: Vec<[f64; 2]> = front.iter().map(|&i| pop[i].objectives()).collect();
    let senses = task.senses();
    let hv = hypervolume_2d(&pts, &senses, task.reference());
    let better = |a: f64, b: f64, s: Sense| match s {
        Sense::Maximize => a > b,
        Sense::Minimize => a < b,
    };
    // First index wins ties, so the choice is deterministic.
    let best_dis = (0..pop.len()).fold(0, |b, i| {
        if better(pop[i].evaluation.dis, pop[b].evaluation.dis, senses[0]) {
            i
        } else {
            b
        }
    });
    let best_rem = (0..pop.len()).fold(0, |b, i| {
        if better(pop[i].evaluation.rem, pop[b].evaluation.rem, senses[1]) {
            i
        } else {
            b
        }
    });
    let (d, r) = (&pop[best_dis], &pop[best_rem]);
    GenerationSummary {
        generation,
        evaluations,
        hypervolume: hv,
        front_size: front.len(),
        best_dis: d.evaluation.dis,
        best_dis_worst_progress: d.worst_progress(),
        best_dis_rem: d.evaluation.rem,
        best_rem: r.evaluation.rem,
        best_rem_dis: r.evaluation.dis,
        best_rem_worst_progress: r.worst_progress(),
        median_dis: crate::eval::damage::median(pop.iter().map(|i| i.evaluation.dis).collect()),
        median_rem: crate::eval::damage::median(pop.iter().map(|i| i.evaluation.rem).collect()),
        wall_time_s: wall,
        runs_simulated: Some(stats.runs_simulated),
        runs_skipped: Some(stats.runs_skipped),
    }
}

#[derive(Serialize)]
struct FrontLine<'a> {
    generation: usize,
    index: usize,
    dis: f64,
    rem: f64,
    worst_progress: f64,
    stable: bool,
    failures: &'a [crate::eval::FailureOutcome],
    genome: &'a Genome,
}

/// How a call to [`Run::advance`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunStatus {
    Finished,
    /// Stopped on request after checkpointing this generation.
    Interrupted(usize),
}

/// A run in progress, bound to its folder.
pub struct Run {
    pub dir: PathBuf,
    pub config: Config,
    pub info: RunInfo,
    pub checkpoint: Checkpoint,
    /// This handle's claim on the folder (lock.rs).
    lock: FolderLock,
    /// The objectives of a `kind = "external"` task.
    external: Option<ExternalObjectives>,
}

const CHECKPOINT: &str = "checkpoint.json";
/// Fresh variations tried for an offspring that duplicates a robot, before it is kept.
const DUPLICATE_TRIES: usize = 16;

/// Gives a `generations.csv` of an earlier version the run-count columns (empty in the
/// rows it already has), so resumed rows line up with the header.
fn upgrade_csv_header(path: &Path) -> std::io::Result<()> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(e),
    };
    let mut lines = text.lines();
    if lines.next() != Some(CSV_HEADER_V1) {
        return Ok(());
    }
    let mut out = format!("{CSV_HEADER}\n");
    for l in lines {
        out.push_str(l);
        out.push_str(",,\n");
    }
    files::write_atomic(path, out.as_bytes())
}
const CHECKPOINT_PREV: &str = "checkpoint.prev.json";

impl Run {
    /// Creates run `index` of `config` in `dir` (which must not hold a run yet), and
    /// evaluates the random initial population (generation 0).
    pub fn create(config: &Config, index: usize, dir: &Path) -> Result<Run, RunError> {
        Run::create_with(config, index, dir, None)
    }

    /// [`Run::create`] with the objectives of a `[task] kind = "external"` config.
    pub fn create_with(
        config: &Config,
        index: usize,
        dir: &Path,
        external: Option<ExternalObjectives>,
    ) -> Result<Run, RunError> {
        check_external(config, &external, "config")?;
        if dir.join(CHECKPOINT).exists() || dir.join("run.json").exists() {
            return Err(RunError::BadRunFolder {
                path: dir.to_owned(),
                reason:
                    "already holds a run: continue it with `modevo resume`, or choose another --out"
                        .into(),
            });
        }
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let lock = FolderLock::acquire(dir)?;
        if dir.join("run.json").exists() {
            // Another process created it between the check above and the lock.
            return Err(RunError::BadRunFolder {
                path: dir.to_owned(),
                reason: "already holds a run: continue it with `modevo resume`".into(),
            });
        }
        let seed = derive_seed(config.experiment.seed, index);
        let info = RunInfo {
            experiment: config.experiment.name.clone(),
            run_index: index,
            seed,
            modevo_version: env!("CARGO_PKG_VERSION").into(),
            mujoco_version: crate::mujoco::version_string(),
            started: files::utc_now(),
        };
        // Fixed-body mode: the folder keeps its own copy of the body and its config.toml
        // names that copy, so resume, status and report need nothing outside the folder.
        let mut config = config.clone();
        if let Some(body) = &config.genome.fixed_body_genome {
            let p = dir.join(crate::genome::FIXED_BODY_FILE);
            files::write_atomic(&p, format!("{}\n", body.to_json_pretty()).as_bytes())
                .map_err(io_err(&p))?;
            config.genome.fixed_body = Some(crate::genome::FIXED_BODY_FILE.into());
        }
        let config = &config;
        let p = dir.join("config.toml");
        files::write_atomic(&p, config.to_toml().as_bytes()).map_err(io_err(&p))?;
        let p = dir.join("run.json");
        let json = serde_json::to_string_pretty(&info).expect("run info serialises");
        files::write_atomic(&p, json.as_bytes()).map_err(io_err(&p))?;
        Run::first_generation(config, dir, info, lock, external)
    }

    /// Writes the history files empty and evaluates the random initial population
    /// (generation 0) into them and the first checkpoint.
    fn first_generation(
        config: &Config,
        dir: &Path,
        info: RunInfo,
        lock: FolderLock,
        mut external: Option<ExternalObjectives>,
    ) -> Result<Run, RunError> {
        for name in [CHECKPOINT, CHECKPOINT_PREV] {
            let p = dir.join(name);
            match std::fs::remove_file(&p) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(io_err(&p)(e)),
                _ => {}
            }
        }
        for (name, header) in [
            (history::GENERATIONS, Some(CSV_HEADER)),
            (history::FRONTS, None),
            (history::COSTS, None),
        ] {
            let p = dir.join(name);
            let text = header.map(|h| format!("{h}\n")).unwrap_or_default();
            files::write_atomic(&p, text.as_bytes()).map_err(io_err(&p))?;
        }
        let t = Instant::now();
        let mut rng = ChaCha8Rng::seed_from_u64(info.seed);
        let genomes: Vec<Genome> = (0..config.experiment.population)
            .map(|_| Genome::random_initial(&mut rng, &config.genome))
            .collect();
        // The initial population survives whole: nobody can be stopped.
        let (population, stats) = evaluate_generation(
            config,
            &config.protocol(),
            external.as_mut(),
            genomes,
            &[],
            usize::MAX,
        )?;
        let mut run = Run {
            dir: dir.to_owned(),
            config: config.clone(),
            lock,
            external,
            info,
            checkpoint: Checkpoint {
                format_version: CHECKPOINT_VERSION,
                generation: 0,
                evaluations: population.len() as u64,
                rng,
                population,
            },
        };
        run.record_generation(t.elapsed().as_secs_f64(), &stats)?;
        Ok(run)
    }

    /// Opens a run folder to continue it from its last good checkpoint, after checking
    /// its history against it (history.rs; docs/runs.md, "Checkpoints and resume"):
    /// - rows past the checkpoint (a kill between the appends and the checkpoint) and a
    ///   torn last line are dropped, to be recomputed identically;
    /// - history that lacks the checkpoint's own generation (its last rows cut or lost)
    ///   continues from the previous checkpoint, which recomputes that generation;
    /// - a run stopped before its first checkpoint starts over (generation 0 is
    ///   deterministic);
    /// - any other gap or broken line is refused, naming the file and the line; nothing is
    ///   changed then.
    ///
    /// The warning says what was repaired.
    pub fn open(dir: &Path) -> Result<(Run, Option<String>), RunError> {
        Run::open_with(dir, None)
    }

    /// [`Run::open`] with the objectives of a `[task] kind = "external"` run.
    pub fn open_with(
        dir: &Path,
        external: Option<ExternalObjectives>,
    ) -> Result<(Run, Option<String>), RunError> {
        let bad = |reason: String| RunError::BadRunFolder {
            path: dir.to_owned(),
            reason,
        };
        if !dir.is_dir() {
            return Err(bad("is not a folder".into()));
        }
        if !dir.join("run.json").exists() {
            return Err(bad("is not a modevo run folder (no run.json)".into()));
        }
        let lock = FolderLock::acquire(dir)?;
        let p = dir.join("config.toml");
        // An empty file would load as the defaults, and then blame the checkpoint.
        if std::fs::read(&p).is_ok_and(|t| t.iter().all(u8::is_ascii_whitespace)) {
            return Err(RunError::BadRunFolder {
                path: p,
                reason: "is empty: it should hold the run's resolved config (restore it, e.g. \
                         from the experiment's config with the run's seed)"
                    .into(),
            });
        }
        let config = Config::load(&p)?;
        check_external(&config, &external, &p.display().to_string())?;
        let p = dir.join("run.json");
        let text = std::fs::read_to_string(&p).map_err(io_err(&p))?;
        let info: RunInfo = serde_json::from_str(&text).map_err(|e| RunError::BadRunFolder {
            path: p.clone(),
            reason: format!("not a valid run.json: {e}"),
        })?;
        if !dir.join(CHECKPOINT).exists() && !dir.join(CHECKPOINT_PREV).exists() {
            // Stopped during generation 0, before anything was checkpointed.
            let run = Run::first_generation(&config, dir, info, lock, external)?;
            let w = "no checkpoint yet (the run was stopped during generation 0): \
                     started generation 0 over"
                .to_owned();
            return Ok((run, Some(w)));
        }
        let (mut checkpoint, mut warning, from_prev) =
            match load_checkpoint(&dir.join(CHECKPOINT), &config) {
                Ok(c) => (c, None, false),
                Err(first) => match load_checkpoint(&dir.join(CHECKPOINT_PREV), &config) {
                    Ok(c) => {
                        let w = format!(
                            "{first}; continuing from {} (generation {})",
                            dir.join(CHECKPOINT_PREV).display(),
                            c.generation
                        );
                        (c, Some(w), true)
                    }
                    Err(_) => return Err(bad(format!("no usable checkpoint: {first}"))),
                },
            };
        let h = History::scan(dir).map_err(io_err(dir))?;
        let g = checkpoint.generation;
        let whole = h.whole();
        if whole <= g {
            // The history lacks generations the checkpoint has.
            let short = h.shortest().describe();
            let prev = (!from_prev && whole == g && g > 0)
                .then(|| load_checkpoint(&dir.join(CHECKPOINT_PREV), &config).ok())
                .flatten()
                .filter(|c| c.generation + 1 == g);
            if let Some(prev) = prev {
                checkpoint = prev;
                warning = Some(format!(
                    "{short}: continuing from {} (generation {}), which recomputes \
                     generation {g} identically",
                    dir.join(CHECKPOINT_PREV).display(),
                    g - 1
                ));
            } else if g == 0 {
                let run = Run::first_generation(&config, dir, info, lock, external)?;
                let w = format!("{short}: started generation 0 over");
                return Ok((run, Some(w)));
            } else {
                return Err(bad(format!(
                    "its history lacks what the checkpoint holds: {short}. Every history \
                     file is whole through generation {} only, the checkpoint is at \
                     generation {g}, and resume can rebuild only the checkpoint's own \
                     generation. Restore the file from a backup, or delete the folder and \
                     run it again (the same config and seed give the same results); \
                     nothing was changed",
                    whole as isize - 1
                )));
            }
        }
        let g = checkpoint.generation;
        let row = &h.rows[g];
        if row.evaluations != checkpoint.evaluations {
            return Err(bad(format!(
                "{}: generation {g}'s row counts {} evaluations, the checkpoint {}: the \
                 history and the checkpoint are not of the same run; nothing was changed",
                h.generations.path.display(),
                row.evaluations,
                checkpoint.evaluations
            )));
        }
        h.truncate_to(g + 1).map_err(io_err(dir))?;
        if warning.is_some() {
            // Continuing from checkpoint.prev.json: make it checkpoint.json too, so the
            // folder says what this handle continues from even if nothing else is written
            // (e.g. `resume --generations` ending the run at this generation).
            let p = dir.join(CHECKPOINT);
            let json = serde_json::to_vec(&checkpoint).expect("checkpoint serialises");
            files::write_atomic(&p, &json).map_err(io_err(&p))?;
        }
        let p = dir.join(history::GENERATIONS);
        upgrade_csv_header(&p).map_err(io_err(&p))?;
        Ok((
            Run {
                dir: dir.to_owned(),
                config,
                info,
                checkpoint,
                lock,
                external,
            },
            warning,
        ))
    }

    /// Sets the run's last generation to `generations` (to extend a finished run, or to end
    /// an unfinished one earlier) and records it in the run's `config.toml`. The number of
    /// generations only decides when a run stops, so a run of 15 generations extended to 25
    /// is bit-identical to a run of 25. Refuses a target below the generation already done.
    pub fn set_generations(&mut self, generations: usize) -> Result<(), RunError> {
        self.lock.check()?;
        let done = self.checkpoint.generation;
        if generations > crate::config::MAX_GENERATIONS {
            return Err(RunError::BadRunFolder {
                path: self.dir.clone(),
                reason: format!(
                    "--generations {generations} is above modevo's limit of {} (docs/config.md)",
                    crate::config::MAX_GENERATIONS
                ),
            });
        }
        if generations < done {
            return Err(RunError::BadRunFolder {
                path: self.dir.clone(),
                reason: format!(
                    "--generations {generations} is below the {done} generations already done"
                ),
            });
        }
        self.config.experiment.generations = generations;
        let p = self.dir.join("config.toml");
        files::write_atomic(&p, self.config.to_toml().as_bytes()).map_err(io_err(&p))
    }

    /// True once every generation is done.
    pub fn is_finished(&self) -> bool {
        self.checkpoint.generation >= self.config.experiment.generations
    }

    /// Runs generations until the end or until `stop` is set (checked after each
    /// checkpoint); `on_generation` sees every new row. Writes the final files at the end.
    pub fn advance(
        &mut self,
        stop: &AtomicBool,
        mut on_generation: impl FnMut(&GenerationSummary),
    ) -> Result<RunStatus, RunError> {
        self.lock.check()?;
        while !self.is_finished() {
            let t = Instant::now();
            let stats = self.step_generation()?;
            let summary = self.record_generation(t.elapsed().as_secs_f64(), &stats)?;
            on_generation(&summary);
            if stop.load(Ordering::SeqCst) && !self.is_finished() {
                return Ok(RunStatus::Interrupted(self.checkpoint.generation));
            }
        }
        self.write_final()?;
        Ok(RunStatus::Finished)
    }

    /// One NSGA-II generation: offspring by crowded tournament, crossover and mutation,
    /// evaluation (raced when `racing` is on), (μ+λ) survival.
    fn step_generation(&mut self) -> Result<EvalStats, RunError> {
        let cfg = &self.config;
        let e = &cfg.experiment;
        let ck = &mut self.checkpoint;
        let protocol = cfg.protocol();
        let senses = protocol.task.senses();
        let pts: Vec<[f64; 2]> = ck.population.iter().map(Individual::objectives).collect();
        let rc = RankCrowding::new(&pts, &senses);
        let parents: Vec<Genome> = ck.population.iter().map(|i| i.genome.clone()).collect();
        let variation = RobotVariation {
            params: &cfg.genome,
            graft_fraction: e.graft_fraction,
        };
        let mut kids = make_offspring(
            &variation,
            &parents,
            &rc,
            e.population,
            e.crossover_rate,
            e.mutation_rate,
            &mut ck.rng,
        );
        let mut replaced = 0;
        if e.eliminate_duplicates {
            let dev = cfg.develop();
            let key = |g: &Genome| Robot::develop(g, &dev).sim_key();
            replaced = replace_duplicates(
                &variation,
                &parents,
                &rc,
                &mut kids,
                key,
                DUPLICATE_TRIES,
                &mut ck.rng,
            );
        }
        let (offspring, mut stats) = evaluate_generation(
            cfg,
            &protocol,
            self.external.as_mut(),
            kids,
            &ck.population,
            e.population,
        )?;
        stats.duplicates_replaced = replaced;
        ck.evaluations += stats.robots as u64;
        let mut merged = std::mem::take(&mut ck.population);
        merged.extend(offspring);
        let pts: Vec<[f64; 2]> = merged.iter().map(Individual::objectives).collect();
        let keep = survive(&pts, &senses, e.population);
        let mut slots: Vec<Option<Individual>> = merged.into_iter().map(Some).collect();
        ck.population = keep
            .into_iter()
            .map(|i| slots[i].take().expect("survivors are distinct"))
            .collect();
        // Racing stops only offspring that cannot survive (docs/decisions.md, "Racing"):
        // one that did would be a bug of ours, and must not reach a file.
        assert!(
            ck.population.iter().all(|i| i.evaluation.complete),
            "racing stopped an individual that survived selection"
        );
        ck.generation += 1;
        Ok(stats)
    }

    /// Appends the generation's CSV row and front, then checkpoints (in that order, so a
    /// kill in between only leaves rows that resume drops and recomputes).
    fn record_generation(
        &mut self,
        wall: f64,
        stats: &EvalStats,
    ) -> Result<GenerationSummary, RunError> {
        self.lock.check()?;
        let ck = &self.checkpoint;
        let task = self.config.task_ref();
        let s = summarise(
            ck.generation,
            ck.evaluations,
            &ck.population,
            wall,
            stats,
            &task,
        );
        let p = self.dir.join("generations.csv");
        files::append(&p, &s.csv_row()).map_err(io_err(&p))?;
        let mut lines = String::new();
        for (k, &i) in first_front(&ck.population, &task).iter().enumerate() {
            let ind = &ck.population[i];
            let line = FrontLine {
                generation: ck.generation,
                index: k,
                dis: ind.evaluation.dis,
                rem: ind.evaluation.rem,
                worst_progress: ind.worst_progress(),
                stable: ind.evaluation.stable,
                failures: &ind.evaluation.failures,
                genome: &ind.genome,
            };
            lines.push_str(&serde_json::to_string(&line).expect("front line serialises"));
            lines.push('\n');
        }
        let p = self.dir.join("fronts.jsonl");
        files::append(&p, &lines).map_err(io_err(&p))?;
        #[derive(Serialize)]
        struct CostLine<'a> {
            generation: usize,
            #[serde(flatten)]
            stats: &'a EvalStats,
        }
        let line = CostLine {
            generation: ck.generation,
            stats,
        };
        let p = self.dir.join(history::COSTS);
        let line = serde_json::to_string(&line).expect("cost line serialises") + "\n";
        files::append(&p, &line).map_err(io_err(&p))?;
        self.save_checkpoint()?;
        Ok(s)
    }

    fn save_checkpoint(&self) -> Result<(), RunError> {
        let p = self.dir.join(CHECKPOINT);
        let json = serde_json::to_vec(&self.checkpoint).expect("checkpoint serialises");
        if p.exists() {
            let prev = self.dir.join(CHECKPOINT_PREV);
            std::fs::rename(&p, &prev).map_err(io_err(&prev))?;
        }
        files::write_atomic(&p, &json).map_err(io_err(&p))
    }

    /// Final population and front (JSON) and the front's robots exported for other tools.
    fn write_final(&self) -> Result<(), RunError> {
        self.lock.check()?;
        let pop = &self.checkpoint.population;
        let p = self.dir.join("final_population.json");
        let json = serde_json::to_string_pretty(pop).expect("population serialises");
        files::write_atomic(&p, json.as_bytes()).map_err(io_err(&p))?;
        let task = self.config.task_ref();
        let front: Vec<&Individual> = first_front(pop, &task)
            .into_iter()
            .map(|i| &pop[i])
            .collect();
        let p = self.dir.join("final_front.json");
        let json = serde_json::to_string_pretty(&front).expect("front serialises");
        files::write_atomic(&p, json.as_bytes()).map_err(io_err(&p))?;
        let robots = self.dir.join("robots");
        let c = &self.config;
        for (k, ind) in front.iter().enumerate() {
            let d = robots.join(format!("front_{k:02}"));
            export_robot_with_protocol(
                &ind.genome,
                &c.develop(),
                &c.protocol(),
                &d,
                &format!("front_{k:02}"),
            )
            .map_err(io_err(&d))?;
        }
        // A run extended after it finished may have a smaller front than before: drop the
        // exports of robots that are no longer on it.
        if let Ok(entries) = std::fs::read_dir(&robots) {
            for e in entries.flatten() {
                let name = e.file_name();
                let stale = name
                    .to_str()
                    .and_then(|n| n.strip_prefix("front_"))
                    .and_then(|k| k.parse::<usize>().ok())
                    .is_some_and(|k| k >= front.len());
                if stale {
                    let p = e.path();
                    std::fs::remove_dir_all(&p).map_err(io_err(&p))?;
                }
            }
        }
        Ok(())
    }
}

fn load_checkpoint(path: &Path, config: &Config) -> Result<Checkpoint, String> {
    let text = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let c: Checkpoint = serde_json::from_slice(&text)
        .map_err(|e| format!("{} is corrupt ({e})", path.display()))?;
    if c.format_version != CHECKPOINT_VERSION {
        return Err(format!(
            "{}: checkpoint format {} is not {CHECKPOINT_VERSION}",
            path.display(),
            c.format_version
        ));
    }
    if c.population.len() != config.experiment.population {
        return Err(format!(
            "{}: holds {} individuals, the run's config.toml says {} (is config.toml this \
             run's?)",
            path.display(),
            c.population.len(),
            config.experiment.population
        ));
    }
    for (k, ind) in c.population.iter().enumerate() {
        ind.genome
            .validate()
            .map_err(|e| format!("{}: population[{k}].genome: {e}", path.display()))?;
        if !ind.evaluation.complete {
            return Err(format!(
                "{}: population[{k}] has an incomplete (raced) evaluation",
                path.display()
            ));
        }
    }
    Ok(c)
}
