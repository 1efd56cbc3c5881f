//! The experiment runner (paper §3.3; docs/decisions.md, "Optimisation"): a run is a seed
//! and a config; each generation selects, crosses, mutates, evaluates and keeps the best μ
//! of parents and offspring (NSGA-II), and leaves its results and a checkpoint in the run
//! folder.
//!
//! Run folder (docs/runs.md):
//! `config.toml` (resolved), `run.json`, `generations.csv`, `fronts.jsonl`,
//! `checkpoint.json` (+ `checkpoint.prev.json`), and at the end `final_population.json`,
//! `final_front.json` and `robots/front_NN/{robot.xml,controller.json,genome.json}`.

pub mod files;
pub mod folders;
pub mod health;
pub mod history;
pub(crate) mod lock;
mod offspring;
pub mod record;
mod variation;

use history::History;
use lock::FolderLock;

pub use offspring::{
    evaluate_external, evaluate_offspring, out_of_reach, EvalStats, ExternalObjectives, Simulated,
};

pub use variation::RobotVariation;

use crate::config::{Config, ConfigError};
use crate::eval::{Cancel, Evaluation, Robot, TaskRef};
use crate::export::export_robot_with_protocol;
use modevo_model::genome::Genome;
use modevo_moo::{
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
    /// A request the folder cannot serve (an array task past the study's last run).
    #[error("{0}")]
    OutOfRange(String),
    /// The generation in flight was abandoned ([`Run::set_cancel`]'s flag was set); it was
    /// not recorded.
    #[error("the generation in flight was interrupted; it was not recorded")]
    Interrupted,
}

/// A run [`Run::open_or_create`] made ready to advance.
pub struct Opened {
    pub run: Run,
    /// What opening repaired (a cut last line, a missing checkpoint), if anything.
    pub warning: Option<String>,
    /// Whether the folder already held the run (else it was created).
    pub continued: bool,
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

/// The chained digest ([`record::chain`]) of each history file's lines through a
/// generation: generation 0's lines (with the CSV's header), then 1's, and so on.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct HistoryDigests {
    pub generations: String,
    pub fronts: String,
    pub costs: String,
}

impl HistoryDigests {
    /// The digests in the order of [`History::files`].
    fn as_array(&self) -> [&String; 3] {
        [&self.generations, &self.fronts, &self.costs]
    }
}

/// `digests.json`: what the last two checkpoints are, byte for byte, and the history each
/// continues from (record.rs). Beside the checkpoints rather than in them, so that a
/// checkpoint is the same file whatever the wall times (which the history's digest
/// covers).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Digests {
    pub checkpoint: Option<CheckpointDigest>,
    pub prev: Option<CheckpointDigest>,
}

/// One checkpoint's entry in `digests.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckpointDigest {
    pub generation: usize,
    /// SHA-256 of the checkpoint file.
    pub sha256: String,
    /// The history through its generation.
    pub history: HistoryDigests,
}

const DIGESTS: &str = "digests.json";

impl Digests {
    /// Reads `dir/digests.json`: `None` when there is none; an error (the edit) when its
    /// own digest differs or it does not parse.
    fn read(dir: &Path) -> Result<Option<Digests>, String> {
        let p = dir.join(DIGESTS);
        let bytes = match std::fs::read(&p) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(format!("{}: {e}", p.display())),
        };
        if record::check_digest(&bytes) != record::SelfDigest::Matches {
            return Err(format!(
                "{DIGESTS}: its contents do not match its digest: the file was edited after \
                 modevo wrote it"
            ));
        }
        serde_json::from_slice(&bytes)
            .map(Some)
            .map_err(|e| format!("{DIGESTS} is not modevo's: {e}"))
    }

    fn write(&self, dir: &Path) -> Result<(), RunError> {
        let p = dir.join(DIGESTS);
        let json = record::with_digest(serde_json::to_vec(self).expect("digests serialise"));
        files::write_atomic(&p, &json).map_err(io_err(&p))
    }

    /// How the checkpoint file `name`, holding generation `g` as `bytes`, stands against
    /// these digests.
    fn verdict(&self, name: &str, g: usize, bytes: &[u8], path: &Path) -> Verdict {
        let entry = [&self.checkpoint, &self.prev]
            .into_iter()
            .flatten()
            .find(|e| e.generation == g);
        match entry {
            Some(e) if e.sha256 == record::sha256_hex(bytes) => {
                Verdict::Verified(e.history.clone())
            }
            Some(_) => Verdict::Edited(format!(
                "{}: its contents are not the ones {DIGESTS} records for generation {g}: the \
                 file was edited after modevo wrote it",
                path.display()
            )),
            None if name == CHECKPOINT
                && self.checkpoint.as_ref().map_or(0, |e| e.generation + 1) == g =>
            {
                Verdict::Unrecorded
            }
            None => Verdict::Edited(format!(
                "{}: holds generation {g}, which {DIGESTS} does not record: the file was \
                 edited or replaced",
                path.display()
            )),
        }
    }
}

/// A checkpoint file against `digests.json`.
enum Verdict {
    Verified(HistoryDigests),
    /// The newest checkpoint, written just before a kill kept its digest from being
    /// recorded: continued from the previous one.
    Unrecorded,
    Edited(String),
    /// A folder from before digests.
    Unsealed,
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
    /// What the run was started with (record.rs); absent in folders from before seals,
    /// which are sealed when next resumed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub record: Option<record::Seal>,
    /// Edits the user accepted (`resume --accept-edits`) and the sealing of an older
    /// folder, oldest first.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub amendments: Vec<record::Amendment>,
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
/// else with racing for a (μ+λ) survival keeping `mu` (offspring.rs).
fn evaluate_generation(
    config: &Config,
    protocol: &crate::eval::Protocol,
    external: Option<&mut ExternalObjectives>,
    genomes: Vec<Genome>,
    known: &[Individual],
    mu: usize,
) -> Result<(Vec<Individual>, EvalStats), RunError> {
    let done = match external {
        Some(f) => offspring::evaluate_external(config, protocol, genomes, known, f)
            .map_err(RunError::Objectives),
        None => Ok(offspring::evaluate_offspring(
            config, protocol, genomes, known, mu,
        )),
    };
    // A cancelled evaluation's results mean nothing, whatever came of them.
    if protocol.cancel.is_set() {
        return Err(RunError::Interrupted);
    }
    done
}

/// Indices of the first front, ascending.
fn first_front(pop: &[Individual], task: &TaskRef) -> Vec<usize> {
    let pts: Vec<[f64; 2]> = pop.iter().map(Individual::objectives).collect();
    modevo_moo::fast_non_dominated_sort(&pts, &task.senses())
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
        median_dis: modevo_stats::median(&pop.iter().map(|i| i.evaluation.dis).collect::<Vec<_>>()),
        median_rem: modevo_stats::median(&pop.iter().map(|i| i.evaluation.rem).collect::<Vec<_>>()),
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
    /// The recorded history being recomputed, when both checkpoints were lost.
    replay: Option<Replay>,
    /// The history's digests through the checkpoint's generation.
    history: HistoryDigests,
    /// What `digests.json` holds.
    digests: Digests,
    /// Abandons the generation in flight when set ([`Run::set_cancel`]).
    cancel: Cancel,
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
        Run::create_cancellable(config, index, dir, external, Cancel::default())
    }

    /// [`Run::create_with`] whose generation 0 is abandoned when `cancel` is set
    /// ([`RunError::Interrupted`]; the folder is left as a run stopped before its first
    /// checkpoint, which opening starts over); the run keeps `cancel` ([`Run::set_cancel`]).
    pub fn create_cancellable(
        config: &Config,
        index: usize,
        dir: &Path,
        external: Option<ExternalObjectives>,
        cancel: Cancel,
    ) -> Result<Run, RunError> {
        check_external(config, &external, "the run's config")?;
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
            mujoco_version: modevo_sim::mujoco::version_string(),
            started: files::utc_now(),
            record: None,
            amendments: Vec::new(),
        };
        // Fixed-body mode: the folder keeps its own copy of the body and its config.toml
        // names that copy, so resume, status and report need nothing outside the folder.
        let mut config = config.clone();
        if let Some(body) = &config.genome.fixed_body_genome {
            let p = dir.join(modevo_model::genome::FIXED_BODY_FILE);
            files::write_atomic(&p, format!("{}\n", body.to_json_pretty()).as_bytes())
                .map_err(io_err(&p))?;
            config.genome.fixed_body = Some(modevo_model::genome::FIXED_BODY_FILE.into());
        }
        let config = &config;
        let p = dir.join("config.toml");
        files::write_atomic(&p, config.to_toml().as_bytes()).map_err(io_err(&p))?;
        let info = RunInfo {
            record: Some(record::Seal::of(config)),
            ..info
        };
        write_info(dir, &info)?;
        Run::first_generation(config, dir, info, lock, external, None, cancel)
    }

    /// Evaluates the random initial population (generation 0) and checkpoints it. Without
    /// `replay` the history files are first written anew; with one (both checkpoints lost,
    /// the history kept) the generations the history records are recomputed and checked
    /// against it instead of appended, and the first checkpoint is written when the last
    /// of them is reached.
    fn first_generation(
        config: &Config,
        dir: &Path,
        info: RunInfo,
        lock: FolderLock,
        mut external: Option<ExternalObjectives>,
        replay: Option<Replay>,
        cancel: Cancel,
    ) -> Result<Run, RunError> {
        if replay.is_none() {
            for name in [CHECKPOINT, CHECKPOINT_PREV] {
                let p = dir.join(name);
                match std::fs::remove_file(&p) {
                    Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                        return Err(io_err(&p)(e))
                    }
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
        }
        let t = Instant::now();
        let mut rng = ChaCha8Rng::seed_from_u64(info.seed);
        let genomes: Vec<Genome> = (0..config.experiment.population)
            .map(|_| Genome::random_initial(&mut rng, &config.genome))
            .collect();
        // The initial population survives whole: nobody can be stopped.
        let protocol = crate::eval::Protocol {
            cancel: cancel.clone(),
            ..config.protocol()
        };
        let (population, stats) = evaluate_generation(
            config,
            &protocol,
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
            history: HistoryDigests::default(),
            digests: Digests::default(),
            replay,
            cancel,
        };
        run.record_generation(t.elapsed().as_secs_f64(), &stats)?;
        Ok(run)
    }

    /// Opens a run folder to continue it from its last good checkpoint, after checking
    /// it ([`inspect`]; docs/runs.md, "Checkpoints and resume"):
    /// - rows past the checkpoint (a kill between the appends and the checkpoint) and a
    ///   torn last line are dropped, to be recomputed identically;
    /// - history that lacks the checkpoint's own generation (its last rows cut or lost)
    ///   continues from the previous checkpoint, which recomputes that generation;
    /// - a run stopped before its first checkpoint starts over (generation 0 is
    ///   deterministic); one whose two checkpoints were deleted is recomputed from
    ///   generation 0 and checked against its history, which it keeps;
    /// - any other gap or broken line is refused, naming the file and the line, and so is
    ///   an edit (the seal, a checkpoint's or the history's digest differs); nothing is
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
        Run::open_checked(dir, external, Edits::Refuse)
    }

    /// Run `index` of `config` in `dir`: continued when the folder already holds a run
    /// (a requeued array task, a repeated command: [`Run::open_checked`] with `edits`),
    /// created otherwise. The warning says what opening repaired; `continued` whether
    /// the run existed.
    pub fn open_or_create(
        config: &Config,
        index: usize,
        dir: &Path,
        edits: Edits,
    ) -> Result<Opened, RunError> {
        if folders::is_run_folder(dir) {
            let (run, warning) = Run::open_checked(dir, None, edits)?;
            Ok(Opened {
                run,
                warning,
                continued: true,
            })
        } else {
            Ok(Opened {
                run: Run::create(config, index, dir)?,
                warning: None,
                continued: false,
            })
        }
    }

    /// [`Run::open_with`] that, with [`Edits::Accept`], continues a folder edited since
    /// modevo wrote it: the edits are recorded in `run.json` (`amendments`) and the folder
    /// sealed anew as it stands.
    pub fn open_checked(
        dir: &Path,
        external: Option<ExternalObjectives>,
        edits: Edits,
    ) -> Result<(Run, Option<String>), RunError> {
        inspect_folder(dir)?;
        let lock = FolderLock::acquire(dir)?;
        let ins = inspect(dir)?;
        let p = dir.join("config.toml");
        check_external(&ins.config, &external, &p.display().to_string())?;
        if !ins.edits.is_empty() && edits == Edits::Refuse {
            return Err(edited(dir, &ins.edits));
        }
        let Inspection {
            config,
            mut info,
            start,
            repair: warning,
            edits: accepted,
            history: h,
            verified,
            digests,
        } = ins;
        let digests_before = digests.clone();
        let legacy = info.record.is_none();
        let mut changes = accepted;
        let amend = |info: &mut RunInfo, changes: Vec<String>| -> Result<(), RunError> {
            info.record = Some(record::Seal::of(&config));
            info.amendments.push(record::Amendment::now(changes));
            write_info(dir, info)
        };
        let checkpoint = match start {
            Start::Fresh => {
                if legacy || !changes.is_empty() {
                    amend(&mut info, changes)?;
                }
                let run = Run::first_generation(
                    &config,
                    dir,
                    info,
                    lock,
                    external,
                    None,
                    Cancel::default(),
                )?;
                return Ok((run, warning));
            }
            Start::Replay => {
                h.truncate_to(h.whole()).map_err(io_err(dir))?;
                let replay = Replay::read(&h)?;
                if legacy || !changes.is_empty() {
                    if legacy {
                        changes.push(SEALED_OLD.into());
                    }
                    amend(&mut info, changes)?;
                }
                let run = Run::first_generation(
                    &config,
                    dir,
                    info,
                    lock,
                    external,
                    Some(replay),
                    Cancel::default(),
                )?;
                return Ok((run, warning));
            }
            Start::Checkpoint(c) => c,
        };
        let g = checkpoint.generation;
        let checkpoint = *checkpoint;
        h.truncate_to(g + 1).map_err(io_err(dir))?;
        let p = dir.join(history::GENERATIONS);
        upgrade_csv_header(&p).map_err(io_err(&p))?;
        let from_prev = warning.is_some();
        if from_prev {
            // Continuing from checkpoint.prev.json: make it checkpoint.json too, so the
            // folder says what this handle continues from even if nothing else is written
            // (e.g. `resume --generations` ending the run at this generation).
            write_checkpoint(&dir.join(CHECKPOINT), &checkpoint)?;
        }
        let history = match verified {
            Some(h) if changes.is_empty() => h,
            _ => {
                // Sealed as it stands: the history's digests from the files.
                if legacy || verified.is_none() {
                    changes.push(SEALED_OLD.into());
                }
                let h = History::scan(dir).map_err(io_err(dir))?;
                h.digests(g + 1).map_err(io_err(dir))?
            }
        };
        if legacy || !changes.is_empty() {
            changes.dedup();
            amend(&mut info, changes)?;
        }
        let bytes = std::fs::read(dir.join(CHECKPOINT)).map_err(io_err(dir))?;
        let entry = CheckpointDigest {
            generation: g,
            sha256: record::sha256_hex(&bytes),
            history: history.clone(),
        };
        // checkpoint.prev.json as it is (verified, or its edit accepted).
        let prev = std::fs::read(dir.join(CHECKPOINT_PREV))
            .ok()
            .and_then(|bytes| {
                let c: Checkpoint = serde_json::from_slice(&bytes).ok()?;
                let history = if c.generation == g {
                    history.clone()
                } else {
                    History::scan(dir).ok()?.digests(c.generation + 1).ok()?
                };
                (c.generation <= g).then(|| CheckpointDigest {
                    generation: c.generation,
                    sha256: record::sha256_hex(&bytes),
                    history,
                })
            });
        let digests = Digests {
            prev,
            checkpoint: Some(entry),
        };
        if Some(&digests) != digests_before.as_ref() {
            digests.write(dir)?;
        }
        Ok((
            Run {
                dir: dir.to_owned(),
                config,
                info,
                checkpoint,
                lock,
                external,
                replay: None,
                history,
                digests,
                cancel: Cancel::default(),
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

    /// Abandons the generation in flight whenever `flag` is set: its runs not yet started
    /// are skipped and [`Run::advance`] returns [`RunError::Interrupted`] without
    /// recording it. The handle's state in memory has then moved past the checkpoint (the
    /// offspring were drawn): open the folder again to continue.
    pub fn set_cancel(&mut self, flag: std::sync::Arc<AtomicBool>) {
        self.cancel = Cancel::on(flag);
    }

    /// Whether this handle still writes to its folder: false once a later open in this
    /// process superseded it (lock.rs).
    pub fn holds_folder(&self) -> bool {
        self.lock.check().is_ok()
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
        let protocol = crate::eval::Protocol {
            cancel: self.cancel.clone(),
            ..cfg.protocol()
        };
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

    /// Appends the generation's CSV row, front and cost line, then checkpoints (in that
    /// order, so a kill in between only leaves rows that resume drops and recomputes). The
    /// history's digests take the new lines in. While replaying (both
    /// checkpoints lost), a generation the history records is checked against it and kept
    /// as recorded instead, and nothing is checkpointed before the last of them.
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
        let mut fronts = String::new();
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
            fronts.push_str(&serde_json::to_string(&line).expect("front line serialises"));
            fronts.push('\n');
        }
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
        let cost = serde_json::to_string(&line).expect("cost line serialises") + "\n";
        let g = ck.generation;
        // Generation 0's lines of generations.csv are digested with the header.
        let header = if g == 0 {
            format!("{CSV_HEADER}\n")
        } else {
            String::new()
        };
        let texts = [header + &s.csv_row(), fronts, cost];
        let replaying = self.replay.as_ref().filter(|r| g < r.generations());
        let texts = match replaying {
            Some(r) => {
                r.check(g, &texts)?;
                [0, 1, 2].map(|k| r.chunks[k][g].clone())
            }
            None => {
                let rows = [s.csv_row(), texts[1].clone(), texts[2].clone()];
                for (name, text) in [history::GENERATIONS, history::FRONTS, history::COSTS]
                    .into_iter()
                    .zip(&rows)
                {
                    let p = self.dir.join(name);
                    files::append(&p, text).map_err(io_err(&p))?;
                }
                texts
            }
        };
        let d = &mut self.history;
        for (digest, text) in [&mut d.generations, &mut d.fronts, &mut d.costs]
            .into_iter()
            .zip(&texts)
        {
            *digest = record::chain(digest, text.as_bytes());
        }
        match &self.replay {
            Some(r) if g + 1 < r.generations() => {}
            _ => {
                self.replay = None;
                self.save_checkpoint()?;
            }
        }
        Ok(s)
    }

    /// Writes the checkpoint, the one it replaces kept as `checkpoint.prev.json`: the old
    /// one is linked there first, so `checkpoint.json` never goes missing, even for a
    /// reader between the two steps.
    fn save_checkpoint(&mut self) -> Result<(), RunError> {
        let p = self.dir.join(CHECKPOINT);
        if p.exists() {
            let prev = self.dir.join(CHECKPOINT_PREV);
            let tmp = self.dir.join(".checkpoint.prev.json.tmp");
            let _ = std::fs::remove_file(&tmp);
            std::fs::hard_link(&p, &tmp)
                .or_else(|_| std::fs::copy(&p, &tmp).map(|_| ()))
                .map_err(io_err(&tmp))?;
            std::fs::rename(&tmp, &prev).map_err(io_err(&prev))?;
        }
        let bytes = write_checkpoint(&p, &self.checkpoint)?;
        // Then its digest: a kill in between leaves a checkpoint one generation newer
        // than digests.json records, which resume recognises and recomputes.
        self.digests = Digests {
            prev: self.digests.checkpoint.take(),
            checkpoint: Some(CheckpointDigest {
                generation: self.checkpoint.generation,
                sha256: record::sha256_hex(&bytes),
                history: self.history.clone(),
            }),
        };
        self.digests.write(&self.dir)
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

/// Whether `open` refuses a folder edited since modevo wrote it, or continues it and
/// records the edits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Edits {
    Refuse,
    Accept,
}

/// The amendment recorded when a folder from before seals is first resumed.
const SEALED_OLD: &str = "sealed as it stood: the folder was made before modevo recorded \
                          digests, so edits made before this cannot be detected";

/// Adds to `edits` a sentence for each history file whose lines through generation `g`
/// (when it holds them whole) are not the ones `want` records.
fn chain_edits(
    h: &History,
    g: usize,
    want: &HistoryDigests,
    edits: &mut Vec<String>,
) -> std::io::Result<()> {
    for (scan, want) in h.files().into_iter().zip(want.as_array()) {
        if scan.whole() > g && scan.chain(g + 1)? != *want {
            let e = format!(
                "{}: its lines of generations 0 to {g} differ from their digest in {DIGESTS}: \
                 edited after they were written",
                file_name(&scan.path),
            );
            if !edits.contains(&e) {
                edits.push(e);
            }
        }
    }
    Ok(())
}

/// A file's name, for the sentences of an edit (the refusal names the folder).
fn file_name(p: &Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// The refusal of an edited folder.
fn edited(dir: &Path, edits: &[String]) -> RunError {
    RunError::BadRunFolder {
        path: dir.to_owned(),
        reason: format!(
            "was changed since modevo wrote it: {}. Nothing was changed: restore it, or \
             continue with `modevo resume --accept-edits` (recorded in run.json)",
            record::summary(edits)
        ),
    }
}

fn write_info(dir: &Path, info: &RunInfo) -> Result<(), RunError> {
    let p = dir.join("run.json");
    let json = serde_json::to_string_pretty(info).expect("run info serialises");
    files::write_atomic(&p, json.as_bytes()).map_err(io_err(&p))
}

/// Writes a checkpoint atomically; its bytes (for its digest).
fn write_checkpoint(path: &Path, c: &Checkpoint) -> Result<Vec<u8>, RunError> {
    let json = serde_json::to_vec(c).expect("checkpoint serialises");
    files::write_atomic(path, &json).map_err(io_err(path))?;
    Ok(json)
}

/// What a run folder continues from.
#[derive(Debug)]
pub enum Start {
    /// Generation 0 (over): nothing was checkpointed and no generation is recorded whole.
    Fresh,
    /// Both checkpoints are gone but the history is whole: generation 0 onwards is
    /// recomputed and checked against it.
    Replay,
    /// This checkpoint.
    Checkpoint(Box<Checkpoint>),
}

/// How a run folder stands, read without changing anything: what [`Run::open`] would
/// continue from, what it would repair, and what was edited since modevo wrote it
/// (docs/runs.md, "What is checked on resume"). `modevo status` and `modevo report` read
/// folders through it.
#[derive(Debug)]
pub struct Inspection {
    pub config: Config,
    pub info: RunInfo,
    pub start: Start,
    /// What resume would repair, as a warning (continue from `checkpoint.prev.json`,
    /// recompute from generation 0), if anything.
    pub repair: Option<String>,
    /// Edits found, each naming the file and what changed: refused unless accepted.
    pub edits: Vec<String>,
    pub history: History,
    /// The history's digests that `digests.json` records for the checkpoint continued
    /// from (checked against the files: a difference is among `edits`); `None` for a folder
    /// from before digests.
    pub verified: Option<HistoryDigests>,
    /// `digests.json` as read (`None`: missing or edited).
    pub digests: Option<Digests>,
}

fn inspect_folder(dir: &Path) -> Result<(), RunError> {
    let bad = |reason: &str| RunError::BadRunFolder {
        path: dir.to_owned(),
        reason: reason.into(),
    };
    if !dir.is_dir() {
        return Err(bad("is not a folder"));
    }
    if !dir.join("run.json").exists() {
        return Err(bad("is not a modevo run folder (no run.json)"));
    }
    Ok(())
}

/// Reads a run folder as [`Run::open`] would, changing nothing; an error is a folder that
/// cannot be continued (and says why).
pub fn inspect(dir: &Path) -> Result<Inspection, RunError> {
    inspect_folder(dir)?;
    let bad = |reason: String| RunError::BadRunFolder {
        path: dir.to_owned(),
        reason,
    };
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
    let p = dir.join("run.json");
    let text = std::fs::read_to_string(&p).map_err(io_err(&p))?;
    let info: RunInfo = serde_json::from_str(&text).map_err(|e| RunError::BadRunFolder {
        path: p.clone(),
        reason: format!("not a valid run.json: {e}"),
    })?;
    let sealed = info.record.is_some();
    let mut edits = match &info.record {
        Some(seal) => seal.changes(&config, "config.toml"),
        None => Vec::new(),
    };
    let digests = match Digests::read(dir) {
        Ok(d) => d,
        Err(e) => {
            edits.push(e);
            None
        }
    };
    // A sealed folder records every checkpoint it wrote; one without digests.json only
    // knows a first checkpoint that a kill kept from being recorded.
    let missing = sealed && digests.is_none() && !dir.join(DIGESTS).exists();
    let book = match (&digests, sealed) {
        (Some(d), _) => Some(d.clone()),
        (None, true) => Some(Digests::default()),
        (None, false) => None,
    };
    let h = History::scan(dir).map_err(io_err(dir))?;
    let done = |start, repair, edits, verified| {
        Ok(Inspection {
            config: config.clone(),
            info: info.clone(),
            start,
            repair,
            edits,
            history: h.clone(),
            verified,
            digests: digests.clone(),
        })
    };
    let fresh = |reason: String, edits| {
        done(
            Start::Fresh,
            Some(format!("{reason}: started generation 0 over")),
            edits,
            None,
        )
    };
    if !dir.join(CHECKPOINT).exists() && !dir.join(CHECKPOINT_PREV).exists() {
        if h.whole() == 0 {
            // Stopped during generation 0, before anything was checkpointed.
            return fresh(
                "no checkpoint yet (the run was stopped during generation 0)".into(),
                edits,
            );
        }
        if let Some(p) = h.problem() {
            return Err(bad(format!(
                "both checkpoints are missing and the history is damaged ({p}): resume \
                 could neither continue the run nor check a recomputation against its \
                 history; nothing was changed"
            )));
        }
        let n = h.whole();
        return done(
            Start::Replay,
            Some(format!(
                "both checkpoints are missing: recomputing the run from generation 0 and \
                 checking it against the {n} generations its history records, which are \
                 kept"
            )),
            edits,
            None,
        );
    }
    // A checkpoint with its verdict; Err: why it cannot be continued from.
    let verdict = |name: &str, g: usize, bytes: &[u8]| match &book {
        None => Verdict::Unsealed,
        Some(d) => match d.verdict(name, g, bytes, Path::new(name)) {
            Verdict::Edited(_) if missing => Verdict::Edited(format!(
                "{DIGESTS} is missing: it records the run's checkpoints and is written with \
                 each"
            )),
            v => v,
        },
    };
    let read = |name: &str| -> Result<(Checkpoint, Verdict), String> {
        let (c, bytes) = load_checkpoint(&dir.join(name), &config)?;
        let v = verdict(name, c.generation, &bytes);
        Ok((c, v))
    };
    // A checkpoint that cannot be continued from but is whole JSON of a generation the
    // record knows was edited, not cut (modevo writes checkpoints atomically).
    let unusable_edit = |name: &str| -> Option<String> {
        let bytes = std::fs::read(dir.join(name)).ok()?;
        let v: serde_json::Value = serde_json::from_slice(&bytes).ok()?;
        let g = usize::try_from(v.get("generation")?.as_u64()?).ok()?;
        match verdict(name, g, &bytes) {
            Verdict::Edited(e) => Some(e),
            _ => None,
        }
    };
    let mut repair = None;
    let prev_note = |first: &str, c: &Checkpoint| {
        format!(
            "{first}; continuing from {} (generation {})",
            dir.join(CHECKPOINT_PREV).display(),
            c.generation
        )
    };
    let first = match read(CHECKPOINT) {
        Ok((c, Verdict::Unrecorded)) => Err((
            format!(
                "{} (generation {}) was written, but a kill kept it from being recorded in {}",
                dir.join(CHECKPOINT).display(),
                c.generation,
                dir.join(DIGESTS).display()
            ),
            c.generation,
        )),
        Ok(cv) => Ok(cv),
        Err(e) => Err((e, usize::MAX)),
    };
    if first.is_err() {
        edits.extend(unusable_edit(CHECKPOINT));
    }
    let (mut checkpoint, mut from_prev) = match first {
        Ok(cv) => (cv, false),
        Err((first, unrecorded)) => match read(CHECKPOINT_PREV) {
            Ok(cv) => {
                repair = Some(prev_note(&first, &cv.0));
                (cv, true)
            }
            // The first checkpoint, never recorded: generation 0 is recomputed.
            Err(_) if unrecorded == 0 => return fresh(first, edits),
            Err(_) => return Err(bad(format!("no usable checkpoint: {first}"))),
        },
    };
    let g = checkpoint.0.generation;
    if let Verdict::Verified(want) = &checkpoint.1 {
        // Before the files are cut to what they hold whole: an edited row may be what
        // makes another file look short (a front_size).
        chain_edits(&h, g, want, &mut edits).map_err(io_err(dir))?;
    }
    if book.is_some() {
        // A kill leaves at most a cut last line (no newline): a whole line modevo cannot
        // read, or one out of sequence, was edited. fronts.jsonl is read with the front
        // sizes of generations.csv, so a stop of it is its own only where the CSV has the
        // rows.
        let own = |scan: &history::Scan| {
            !std::ptr::eq(scan, &h.fronts)
                || (h.generations.exists && h.generations.whole() > h.fronts.whole())
        };
        for scan in h.files().into_iter().filter(|s| own(s)) {
            if let Some(stop) = scan.stop.as_ref().filter(|s| !s.torn) {
                edits.push(format!(
                    "{}, line {}: {} (a whole line that modevo did not write)",
                    file_name(&scan.path),
                    stop.line,
                    stop.reason
                ));
            }
        }
    }
    let whole = h.whole();
    if whole <= g {
        // The history lacks generations the checkpoint has.
        let short = h.shortest().describe();
        let prev = (!from_prev && whole == g && g > 0)
            .then(|| read(CHECKPOINT_PREV).ok())
            .flatten()
            .filter(|c| c.0.generation + 1 == g);
        if let Some(prev) = prev {
            checkpoint = prev;
            from_prev = true;
            repair = Some(format!(
                "{short}: continuing from {} (generation {}), which recomputes generation \
                 {g} identically",
                dir.join(CHECKPOINT_PREV).display(),
                g - 1
            ));
        } else if g == 0 {
            return fresh(short, edits);
        } else if !edits.is_empty() {
            return Err(bad(format!(
                "was changed since modevo wrote it: {}; so its history lacks generations \
                 the checkpoint holds and it cannot be continued: restore what was edited \
                 or deleted; nothing was changed",
                record::summary(&edits)
            )));
        } else {
            return Err(bad(format!(
                "its history lacks what the checkpoint holds: {short}. Every history file \
                 is whole through generation {} only, the checkpoint is at generation {g}, \
                 and resume can rebuild only the checkpoint's own generation. Restore the \
                 file from a backup, or delete the folder and run it again (the same config \
                 and seed give the same results); nothing was changed",
                whole as isize - 1
            )));
        }
    }
    if !from_prev && dir.join(CHECKPOINT_PREV).exists() {
        // The previous checkpoint is part of the record too: what resume falls back on.
        match read(CHECKPOINT_PREV) {
            Ok((_, Verdict::Edited(e))) => edits.push(e),
            Ok(_) => {}
            Err(_) => edits.extend(unusable_edit(CHECKPOINT_PREV)),
        }
    }
    let (checkpoint, verdict) = checkpoint;
    let verified = match verdict {
        Verdict::Verified(d) => Some(d),
        Verdict::Edited(e) => {
            edits.push(e);
            None
        }
        Verdict::Unrecorded => {
            edits.push(format!(
                "{CHECKPOINT_PREV}: holds generation {}, which {DIGESTS} does not record",
                checkpoint.generation
            ));
            None
        }
        Verdict::Unsealed => None,
    };
    let g = checkpoint.generation;
    let row = &h.rows[g];
    if row.evaluations != checkpoint.evaluations {
        return Err(bad(format!(
            "{}: generation {g}'s row counts {} evaluations, the checkpoint {}: the history \
             and the checkpoint are not of the same run; nothing was changed",
            h.generations.path.display(),
            row.evaluations,
            checkpoint.evaluations
        )));
    }
    if let Some(want) = &verified {
        chain_edits(&h, g, want, &mut edits).map_err(io_err(dir))?;
    }
    if config.experiment.generations < g {
        return Err(RunError::Config(ConfigError::BadValue {
            path: dir.join("config.toml").display().to_string(),
            field: "experiment.generations".into(),
            reason: format!(
                "is {}, below the {g} generations the run has already done",
                config.experiment.generations
            ),
        }));
    }
    done(
        Start::Checkpoint(Box::new(checkpoint)),
        repair,
        edits,
        verified,
    )
}

/// The history of a run whose checkpoints were lost, recomputed generation by generation
/// and checked against what its files record.
struct Replay {
    /// Per history file (in the order of [`History::files`]), each generation's text.
    chunks: [Vec<String>; 3],
    paths: [PathBuf; 3],
}

impl Replay {
    fn read(h: &History) -> Result<Replay, RunError> {
        let n = h.whole();
        let mut chunks: [Vec<String>; 3] = Default::default();
        let mut paths: [PathBuf; 3] = Default::default();
        for (k, scan) in h.files().into_iter().enumerate() {
            chunks[k] = scan.chunks(n).map_err(io_err(&scan.path))?;
            paths[k] = scan.path.clone();
        }
        Ok(Replay { chunks, paths })
    }

    /// Generations recorded.
    fn generations(&self) -> usize {
        self.chunks[0].len()
    }

    /// Whether generation `g`'s recomputed `texts` are what the history records; the
    /// wall-time column aside (it is measured).
    fn check(&self, g: usize, texts: &[String; 3]) -> Result<(), RunError> {
        let wall = CSV_HEADER
            .split(',')
            .position(|c| c == "wall_time_s")
            .expect("the header has a wall time");
        let no_wall = |t: &str| -> Vec<String> {
            t.lines()
                .map(|l| {
                    l.split(',')
                        .enumerate()
                        .filter(|&(k, _)| k != wall)
                        .map(|(_, f)| f)
                        .collect::<Vec<_>>()
                        .join(",")
                })
                .collect()
        };
        for k in 0..3 {
            let recorded = &self.chunks[k][g];
            let same = if k == 0 {
                no_wall(recorded) == no_wall(&texts[0])
            } else {
                *recorded == texts[k]
            };
            if !same {
                return Err(RunError::BadRunFolder {
                    path: self.paths[k].clone(),
                    reason: format!(
                        "generation {g}, recomputed because both checkpoints are missing, \
                         differs from what this file records: the history is not this \
                         run's or was edited. Nothing was changed (the checkpoints stay \
                         missing)"
                    ),
                });
            }
        }
        Ok(())
    }
}

/// Reads a checkpoint, with its bytes: an error if it cannot be continued from
/// (unreadable, of another format, not this run's).
fn load_checkpoint(path: &Path, config: &Config) -> Result<(Checkpoint, Vec<u8>), String> {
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
    Ok((c, text))
}
