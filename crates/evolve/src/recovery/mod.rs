//! Beyond the paper: online recovery after damage by Intelligent Trial and Error (Cully et
//! al., Nature 2015), on modevo's robots (docs/recovery.md).
//!
//! 1. A **behaviour repertoire** of one robot ([`build_repertoire`]): MAP-Elites
//!    ([`modevo_moo::map_elites`]) over its controller parameters — every weight and bias
//!    of the MLPs its body expresses, the body fixed — with the behaviour descriptor the
//!    final displacement (Δx, Δy) of the centre of mass over the intact run (as in
//!    Chatzilygeroudis et al. 2018's repertoires of walking directions), and the fitness
//!    the run's straightness |Δ| / path length: among controllers that end in the same
//!    cell, the one that walks there most directly.
//! 2. **Recovery** ([`recover`]): the damaged robot's progress along the original
//!    direction d, as a function of the descriptor, is modelled by a Gaussian process
//!    ([`gp`]) whose prior mean is what the repertoire promises (Δ·d); each iteration runs the
//!    elite of largest upper confidence bound on the damaged robot and conditions the GP on
//!    the result, until a trial reaches α × the best posterior mean (IT&E's stopping rule)
//!    or the trial budget is spent.

pub mod gp;

use crate::config::Config;
use crate::eval::{objectives, Failure, FailureMode, Robot, RunKind, SettledBody};
use crate::experiment::lock::FolderLock;
use crate::experiment::record::{self, Amendment, SelfDigest};
use crate::experiment::{files, Edits, RunError};
use modevo_model::genome::{Genome, Mlp};
use modevo_moo::map_elites::{Assessment, Grid, MapElites, MapElitesParams, QdProblem};
use modevo_plot::{self as plot, Axes, Heatmap, Mark};
use modevo_sim::EngineBackend;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// A repertoire or recovery problem: which file, why.
#[derive(Debug, thiserror::Error)]
pub enum RecoveryError {
    #[error("{path}: {reason}")]
    Folder { path: PathBuf, reason: String },
    #[error("cannot write {path}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    Plot(#[from] plot::PlotError),
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), RecoveryError> {
    files::write_atomic(path, bytes).map_err(|source| RecoveryError::Write {
        path: path.to_owned(),
        source,
    })
}

/// Where a robot's controller parameters live in its genome: the MLPs of the nodes its
/// body expresses (in node order), then the global MLP. Their weights and biases, in
/// storage order, are the vector MAP-Elites searches.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerLayout {
    nodes: Vec<usize>,
}

fn mlp_values(m: &Mlp) -> impl Iterator<Item = f64> + '_ {
    m.layers
        .iter()
        .flat_map(|l| l.weights.iter().chain(&l.biases).copied())
}

fn set_mlp(m: &mut Mlp, x: &mut impl Iterator<Item = f64>) {
    for l in &mut m.layers {
        for w in l.weights.iter_mut().chain(l.biases.iter_mut()) {
            *w = x.next().expect("vector as long as the layout");
        }
    }
}

impl ControllerLayout {
    pub fn of(robot: &Robot) -> ControllerLayout {
        let mut nodes: Vec<usize> = robot.body.modules.iter().map(|m| m.node).collect();
        nodes.sort_unstable();
        nodes.dedup();
        ControllerLayout { nodes }
    }

    /// The genome's controller parameters as one vector.
    pub fn get(&self, g: &Genome) -> Vec<f64> {
        self.nodes
            .iter()
            .flat_map(|&n| mlp_values(&g.nodes[n].controller))
            .chain(mlp_values(&g.global))
            .collect()
    }

    /// A copy of `g` with the controller parameters `x` (body genes untouched).
    pub fn set(&self, g: &Genome, x: &[f64]) -> Genome {
        let mut out = g.clone();
        let mut it = x.iter().copied();
        for &n in &self.nodes {
            set_mlp(&mut out.nodes[n].controller, &mut it);
        }
        set_mlp(&mut out.global, &mut it);
        debug_assert!(it.next().is_none(), "vector longer than the layout");
        out
    }
}

/// Settings of a repertoire (`modevo repertoire`'s options; recorded in its checkpoint).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RepertoireSettings {
    /// Total evaluations (trials of the intact robot).
    pub evaluations: u64,
    /// Cells per side of the (Δx, Δy) grid.
    pub bins: usize,
    /// The grid spans [−range, range]² metres.
    pub range: f64,
    pub seed: u64,
    pub map_elites: MapElitesParams,
}

impl Default for RepertoireSettings {
    fn default() -> Self {
        RepertoireSettings {
            evaluations: 10_000,
            bins: 20,
            range: 1.0,
            seed: 1,
            map_elites: MapElitesParams::default(),
        }
    }
}

/// What the archive keeps of an elite's trial besides descriptor and fitness.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialInfo {
    /// |Δ| (m).
    pub distance: f64,
    pub path_length: f64,
}

/// One robot's repertoire problem: controllers tried on its settled body.
struct RobotQd<'a> {
    bench: SettledBody<'a, EngineBackend>,
    genome: Genome,
    layout: ControllerLayout,
    own: Vec<f64>,
    init_sigma: f64,
}

impl QdProblem for RobotQd<'_> {
    type Extra = TrialInfo;

    /// The robot's own controller first, then random controllers drawn as random genomes
    /// draw theirs (𝒩(0, mlp_init_sigma²) per weight).
    fn sample(&self, k: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
        if k == 0 {
            return self.own.clone();
        }
        (0..self.own.len())
            .map(|_| {
                let z: f64 = StandardNormal.sample(rng);
                self.init_sigma * z
            })
            .collect()
    }

    fn assess(&self, x: &[f64]) -> Assessment<TrialInfo> {
        let g = self.layout.set(&self.genome, x);
        let o = self.bench.run(&g, &RunKind::Intact);
        let d = o.displacement();
        let distance = d[0].hypot(d[1]);
        let fitness = if !o.stable {
            f64::NAN
        } else if o.path_length > 0.0 {
            (distance / o.path_length).min(1.0)
        } else {
            0.0
        };
        Assessment {
            fitness,
            descriptor: d.to_vec(),
            extra: TrialInfo {
                distance,
                path_length: o.path_length,
            },
        }
    }
}

/// The checkpoint of a repertoire folder: the robot, the protocol, the settings and the
/// search state.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RepertoireState {
    pub format_version: u32,
    pub genome: Genome,
    /// The resolved config (TOML) whose physics, controller and evaluation duration the
    /// trials use.
    pub config: String,
    pub settings: RepertoireSettings,
    pub search: MapElites<TrialInfo>,
    /// Chained digests (crates/evolve/src/experiment/record.rs) of `progress.csv`'s rows, less their
    /// wall times: through the row before the checkpoint's, and through the checkpoint's
    /// own. `None` in format 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub progress: Option<[String; 2]>,
    /// Edits accepted with `modevo repertoire --accept-edits`, and the sealing of a
    /// folder of format 1.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub amendments: Vec<Amendment>,
}

/// Format of `repertoire.json`: 2 carries its own digest and progress.csv's (1, without
/// them, still opens and is sealed as it stands).
const STATE_VERSION: u32 = 2;
const STATE: &str = "repertoire.json";
const PROGRESS: &str = "progress.csv";
const PROGRESS_HEADER: &str =
    "batch,evaluations,filled,coverage,qd_score,best_distance,wall_time_s";

impl RepertoireState {
    /// Reads `dir/repertoire.json`, refusing one edited since modevo wrote it, or whose
    /// `progress.csv` was (a row changed or missing).
    pub fn load(dir: &Path) -> Result<RepertoireState, RecoveryError> {
        let (s, edit) = RepertoireState::load_checked(dir)?;
        let edit = match edit {
            Some(e) => Some(e),
            None => reconcile_progress(dir, &s)?.edit,
        };
        match edit {
            Some(e) => Err(RecoveryError::Folder {
                path: dir.to_owned(),
                reason: format!(
                    "{e}: restore it, or accept the edit with `modevo repertoire GENOME --out \
                     {} --accept-edits` (it is then recorded in the file)",
                    dir.display()
                ),
            }),
            None => Ok(s),
        }
    }

    /// Reads `dir/repertoire.json`, with the edit found if its digest differs.
    pub fn load_checked(dir: &Path) -> Result<(RepertoireState, Option<String>), RecoveryError> {
        let path = dir.join(STATE);
        let bad = |reason: String| RecoveryError::Folder {
            path: path.clone(),
            reason,
        };
        let text = std::fs::read(&path).map_err(|e| {
            bad(format!(
                "cannot read ({e}); is this a `modevo repertoire` folder?"
            ))
        })?;
        let s: RepertoireState =
            serde_json::from_slice(&text).map_err(|e| bad(format!("not a repertoire: {e}")))?;
        let edit = match (s.format_version, record::check_digest(&text)) {
            (1, _) | (STATE_VERSION, SelfDigest::Matches) => None,
            (STATE_VERSION, _) => Some(format!(
                "{}: its contents do not match its digest: the file was edited after modevo \
                 wrote it",
                path.display()
            )),
            (v, _) => {
                return Err(bad(format!(
                    "format_version {v} is not {STATE_VERSION} (or 1)"
                )))
            }
        };
        Ok((s, edit))
    }

    pub fn config(&self) -> Result<Config, RecoveryError> {
        Config::from_toml(&self.config, STATE).map_err(|e| RecoveryError::Folder {
            path: PathBuf::from(STATE),
            reason: e.to_string(),
        })
    }
}

/// The robot dropped and settled for trials; an error names the repertoire folder.
fn settled<'a>(
    backend: &'a EngineBackend,
    dir: &Path,
    robot: &Robot,
    protocol: &crate::eval::Protocol,
) -> Result<SettledBody<'a, EngineBackend>, RecoveryError> {
    SettledBody::new(backend, &robot.body, protocol).map_err(|e| RecoveryError::Folder {
        path: dir.to_owned(),
        reason: format!("the robot cannot be simulated: {e}"),
    })
}

/// How a call to [`build_repertoire`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RepertoireStatus {
    Finished,
    Interrupted,
}

/// Builds (or continues) the repertoire of `genome` in `dir`: batches of MAP-Elites,
/// checkpointed after each (`repertoire.json`, `archive.csv`, a row of `progress.csv`),
/// until `settings.evaluations` or until `stop` is set; then the map `archive.png`/`.svg`.
/// A folder that already holds a repertoire is continued if it is of the same robot,
/// config and settings (but the evaluation budget, which may grow), else refused.
/// `on_batch(evaluations, filled)` sees every batch.
pub fn build_repertoire(
    dir: &Path,
    genome: &Genome,
    config: &Config,
    settings: &RepertoireSettings,
    stop: &AtomicBool,
    on_batch: impl FnMut(u64, usize),
) -> Result<RepertoireStatus, RecoveryError> {
    build_repertoire_with(dir, genome, config, settings, Edits::Refuse, stop, on_batch)
}

/// [`build_repertoire`] that, with [`Edits::Accept`], continues a folder whose
/// `repertoire.json` or `progress.csv` was edited since modevo wrote it, recording the edit
/// in `repertoire.json`'s `amendments`; refused otherwise, changing nothing.
pub fn build_repertoire_with(
    dir: &Path,
    genome: &Genome,
    config: &Config,
    settings: &RepertoireSettings,
    edits: Edits,
    stop: &AtomicBool,
    mut on_batch: impl FnMut(u64, usize),
) -> Result<RepertoireStatus, RecoveryError> {
    std::fs::create_dir_all(dir).map_err(|source| RecoveryError::Write {
        path: dir.to_owned(),
        source,
    })?;
    // One writer per folder, as for run folders (two would both append progress rows).
    let lock = FolderLock::acquire(dir).map_err(|e| match e {
        RunError::Io { path, source } => RecoveryError::Write { path, source },
        RunError::BadRunFolder { path, reason } => RecoveryError::Folder { path, reason },
        e => RecoveryError::Folder {
            path: dir.to_owned(),
            reason: e.to_string(),
        },
    })?;
    let config_toml = config.to_toml();
    let mut found = Vec::new();
    let mut state = if dir.join(STATE).exists() {
        let (s, edit) = RepertoireState::load_checked(dir)?;
        found.extend(edit);
        let same = s.genome == *genome
            && s.config == config_toml
            && RepertoireSettings {
                evaluations: settings.evaluations,
                ..s.settings.clone()
            } == *settings;
        if !same {
            return Err(RecoveryError::Folder {
                path: dir.join(STATE),
                reason:
                    "holds a repertoire of another robot, config or settings: choose another --out"
                        .into(),
            });
        }
        RepertoireState {
            settings: settings.clone(),
            ..s
        }
    } else {
        let grid = Grid::square(2, -settings.range, settings.range, settings.bins);
        let rng = ChaCha8Rng::seed_from_u64(settings.seed);
        write(
            &dir.join(PROGRESS),
            format!("{PROGRESS_HEADER}\n").as_bytes(),
        )?;
        RepertoireState {
            format_version: STATE_VERSION,
            genome: genome.clone(),
            config: config_toml,
            settings: settings.clone(),
            search: MapElites::new(grid, settings.map_elites.clone(), rng),
            progress: Some(Default::default()),
            amendments: Vec::new(),
        }
    };
    let robot = Robot::develop(genome, &config.develop());
    let protocol = config.protocol();
    let backend = protocol.engine.backend();
    let bench = settled(&backend, dir, &robot, &protocol)?;
    let layout = ControllerLayout::of(&robot);
    let problem = RobotQd {
        own: layout.get(genome),
        bench,
        genome: genome.clone(),
        layout,
        init_sigma: config.genome.mlp_init_sigma,
    };
    let progress = reconcile_progress(dir, &state)?;
    found.extend(progress.edit.clone());
    if !found.is_empty() && edits == Edits::Refuse {
        return Err(RecoveryError::Folder {
            path: dir.to_owned(),
            reason: format!(
                "was changed since modevo wrote it: {}. Nothing was changed. Restore what was \
                 edited, or continue with the edits with `--accept-edits` (they are then \
                 recorded in {STATE})",
                crate::experiment::record::summary(&found)
            ),
        });
    }
    if let Some(text) = &progress.text {
        write(&dir.join(PROGRESS), text.as_bytes())?;
    }
    if state.format_version == 1 {
        found.push(
            "sealed as it stood: the folder was made before modevo recorded digests, so \
             edits made before this cannot be detected"
                .into(),
        );
        state.format_version = STATE_VERSION;
    }
    if !found.is_empty() {
        state.amendments.push(Amendment::now(found));
    }
    state.progress = Some(progress.digests);
    while state.search.evaluations < settings.evaluations {
        let t = Instant::now();
        state.search.step(&problem);
        // The row first, then the checkpoint: a kill in between leaves a row past the
        // checkpoint, which the next start drops and recomputes identically.
        let row = progress_row(&state.search, Some(t.elapsed().as_secs_f64()));
        files::append(&dir.join(PROGRESS), &row).map_err(|source| RecoveryError::Write {
            path: dir.join(PROGRESS),
            source,
        })?;
        let [_, through] = state.progress.take().unwrap_or_default();
        let next = record::chain(&through, without_wall_time(&row).as_bytes());
        state.progress = Some([through, next]);
        lock_check(&lock)?;
        checkpoint(dir, &state)?;
        on_batch(state.search.evaluations, state.search.archive.len());
        if stop.load(Ordering::SeqCst) && state.search.evaluations < settings.evaluations {
            return Ok(RepertoireStatus::Interrupted);
        }
    }
    // Also when no batch ran (the budget already reached): the settings are recorded.
    checkpoint(dir, &state)?;
    write(&dir.join("genome.json"), genome.to_json_pretty().as_bytes())?;
    draw_archive(dir, &state, None)?;
    Ok(RepertoireStatus::Finished)
}

fn lock_check(lock: &FolderLock) -> Result<(), RecoveryError> {
    lock.check().map_err(|e| RecoveryError::Folder {
        path: PathBuf::from(STATE),
        reason: e.to_string(),
    })
}

/// The `progress.csv` row of the search as it stands; `wall` unknown (empty) for a row
/// rebuilt from the checkpoint.
fn progress_row(s: &MapElites<TrialInfo>, wall: Option<f64>) -> String {
    let best = s
        .archive
        .values()
        .map(|e| e.extra.distance)
        .fold(0.0, f64::max);
    format!(
        "{},{},{},{},{},{},{}\n",
        s.evaluations / s.params.batch.max(1) as u64,
        s.evaluations,
        s.archive.len(),
        s.coverage(),
        s.qd_score(),
        best,
        wall.map(|w| format!("{w:.3}")).unwrap_or_default()
    )
}

/// What `progress.csv` must become to hold exactly the batches of the checkpoint.
struct Progress {
    /// The new text, when it differs from the file's.
    text: Option<String>,
    /// The digests of its rows ([`RepertoireState::progress`]).
    digests: [String; 2],
    /// The rows are not the ones the checkpoint's digest records.
    edit: Option<String>,
}

/// Makes `progress.csv` hold exactly the batches of the checkpoint, each row whole (the
/// rule of run folders' history, docs/recovery.md): rows past the checkpoint and a torn
/// last row go; the checkpoint's own row, if missing, is rebuilt from it (its wall time
/// left empty); any other gap (a batch missing) or broken row is refused, changing
/// nothing. The rows kept are checked against the checkpoint's digests; nothing is
/// written here.
fn reconcile_progress(dir: &Path, state: &RepertoireState) -> Result<Progress, RecoveryError> {
    let path = dir.join(PROGRESS);
    let text = match std::fs::read(&path) {
        Ok(b) => String::from_utf8_lossy(&b).into_owned(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => {
            return Err(RecoveryError::Write {
                path: path.clone(),
                source: e,
            })
        }
    };
    let done = state.search.evaluations;
    let batch = state.search.params.batch.max(1) as u64;
    let bad = |line: usize, reason: String| RecoveryError::Folder {
        path: path.clone(),
        reason: format!(
            "line {line}: {reason}; the checkpoint has {done} evaluations. Restore the file \
             from a backup or start the repertoire over in a new folder; nothing was changed"
        ),
    };
    let total = text.split_inclusive('\n').count();
    let mut rows: Vec<String> = Vec::new();
    let mut last = 0u64; // evaluations of the last kept row
    for (k, raw) in text.split_inclusive('\n').enumerate() {
        let (n, whole) = (k + 1, raw.ends_with('\n'));
        let line = raw.trim_end_matches(['\n', '\r']);
        if n == 1 {
            if !(whole && line == PROGRESS_HEADER) && done > 0 {
                return Err(bad(1, "is not the header modevo writes".into()));
            }
            continue;
        }
        let evaluations = parse_progress_row(line);
        match evaluations {
            // Each batch adds `batch` evaluations: the next row, and no gap.
            Ok(e) if whole && e == last + batch && e <= done => {
                rows.push(raw.to_owned());
                last = e;
            }
            // Past the checkpoint: written before a kill, recomputed identically.
            Ok(e) if e > done && last == done => break,
            Err(_) | Ok(_) if n == total && !whole => break, // torn last row
            Ok(e) if e > last + batch => {
                return Err(bad(
                    n,
                    format!(
                        "{e} evaluations after a row with {last}: the rows of batches {} to \
                         {} are missing",
                        last / batch + 1,
                        e / batch - 1
                    ),
                ))
            }
            Ok(e) => return Err(bad(n, format!("{e} evaluations after a row with {last}"))),
            Err(reason) => return Err(bad(n, reason)),
        }
    }
    let chain = |rows: &[String]| {
        rows.iter().fold(String::new(), |d, r| {
            record::chain(&d, without_wall_time(r).as_bytes())
        })
    };
    let mut rebuilt = false;
    if last != done {
        if done > 0 && last + batch < done {
            return Err(bad(
                total.max(1),
                format!("the rows end at {last} evaluations"),
            ));
        }
        if done > 0 {
            rows.push(progress_row(&state.search, None));
            rebuilt = true;
        }
    }
    let n = rows.len();
    let before = chain(&rows[..n.saturating_sub(1)]);
    let through = chain(&rows);
    let edit = state.progress.as_ref().and_then(|[b, t]| {
        let same = if rebuilt { *b == before } else { *t == through };
        (!same).then(|| {
            format!(
                "{}: its rows are not the ones {STATE} records (their digest differs): the \
                 file was edited after they were written",
                path.display()
            )
        })
    });
    let kept = format!("{PROGRESS_HEADER}\n{}", rows.concat());
    Ok(Progress {
        text: (kept != text).then_some(kept),
        digests: [before, through],
        edit,
    })
}

/// A `progress.csv` row without its last field, the wall time: the digests cover what the
/// search found, so that the same search gives the same `repertoire.json` however long
/// its batches took.
fn without_wall_time(row: &str) -> &str {
    row.trim_end_matches(['\n', '\r'])
        .rsplit_once(',')
        .map_or(row, |(a, _)| a)
}

/// The evaluations count of a whole, well-formed `progress.csv` row.
fn parse_progress_row(line: &str) -> Result<u64, String> {
    let f: Vec<&str> = line.split(',').collect();
    if f.len() != 7 {
        return Err(format!("{} fields, the header has 7", f.len()));
    }
    let names: Vec<&str> = PROGRESS_HEADER.split(',').collect();
    for (k, x) in f.iter().enumerate() {
        let ok = match k {
            0..=2 => x.parse::<u64>().is_ok(),
            6 => x.is_empty() || x.parse::<f64>().is_ok(),
            _ => x.parse::<f64>().is_ok(),
        };
        if !ok {
            return Err(format!("`{}` is not a number: {x:?}", names[k]));
        }
    }
    Ok(f[1].parse().expect("checked above"))
}

/// Writes the checkpoint (`repertoire.json`) and `archive.csv`.
fn checkpoint(dir: &Path, state: &RepertoireState) -> Result<(), RecoveryError> {
    let json = record::with_digest(serde_json::to_vec(state).expect("state serialises"));
    write(&dir.join(STATE), &json)?;
    write_archive_csv(dir, state)
}

const ARCHIVE_HEADER: &str = "cell,bin_x,bin_y,dx,dy,fitness,distance,path_length,found_at";

fn write_archive_csv(dir: &Path, s: &RepertoireState) -> Result<(), RecoveryError> {
    let mut csv = format!("{ARCHIVE_HEADER}\n");
    for (&cell, e) in &s.search.archive {
        let b = s.search.grid.coordinates(cell);
        csv.push_str(&format!(
            "{cell},{},{},{},{},{},{},{},{}\n",
            b[0],
            b[1],
            e.descriptor[0],
            e.descriptor[1],
            e.fitness,
            e.extra.distance,
            e.extra.path_length,
            e.found_at
        ));
    }
    write(&dir.join("archive.csv"), csv.as_bytes())
}

/// The map: one square per filled cell at its (Δx, Δy), coloured by fitness; `marks`
/// adds points (a recovery's trials).
fn draw_archive(
    dir: &Path,
    s: &RepertoireState,
    marks: Option<(&str, Vec<Mark>)>,
) -> Result<Vec<PathBuf>, RecoveryError> {
    let g = &s.search.grid;
    let (w, h) = (
        (g.hi[0] - g.lo[0]) / g.bins[0] as f64,
        (g.hi[1] - g.lo[1]) / g.bins[1] as f64,
    );
    let cells = s
        .search
        .archive
        .keys()
        .map(|&c| {
            let m = g.centre(c);
            let f = s.search.archive[&c].fitness;
            (
                m[0] - w / 2.0,
                m[1] - h / 2.0,
                m[0] + w / 2.0,
                m[1] + h / 2.0,
                f,
            )
        })
        .collect();
    let (stem, title, marks) = match marks {
        Some((stem, m)) => (
            stem.to_owned(),
            format!("Repertoire and recovery trials ({stem})"),
            m,
        ),
        None => (
            "archive".to_owned(),
            format!(
                "Repertoire: {} of {} cells, {} evaluations",
                s.search.archive.len(),
                g.cells(),
                s.search.evaluations
            ),
            vec![],
        ),
    };
    let fig = Heatmap {
        axes: Axes::new(title, "final Δx of the centre of mass (m)", "final Δy (m)"),
        cells,
        x_range: (g.lo[0], g.hi[0]),
        y_range: (g.lo[1], g.hi[1]),
        value_label: "straightness".into(),
        marks,
    };
    Ok(plot::save(&fig, &dir.join(stem))?)
}

/// Settings of IT&E's recovery loop (Cully et al. 2015's values where they apply).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecoverSettings {
    /// UCB exploration weight κ (0.05).
    pub kappa: f64,
    /// Matérn length scale in descriptor units scaled by the grid range (0.4: a fifth of
    /// the grid's side).
    pub rho: f64,
    /// Observation noise variance, performance normalised by the best prior (0.001).
    pub noise: f64,
    /// Stop once a trial reaches alpha × the best posterior mean (0.9).
    pub alpha: f64,
    /// Trial budget.
    pub max_trials: usize,
    /// The damage: which mode (passive = the paper's stopped motor).
    pub mode: FailureMode,
}

impl Default for RecoverSettings {
    fn default() -> Self {
        RecoverSettings {
            kappa: 0.05,
            rho: 0.4,
            noise: 1e-3,
            alpha: 0.9,
            max_trials: 20,
            mode: FailureMode::Passive,
        }
    }
}

/// One trial of a recovery.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecoveryTrial {
    /// The elite's cell.
    pub cell: usize,
    /// Its repertoire descriptor (Δx, Δy of the intact robot).
    pub descriptor: [f64; 2],
    /// Progress along d the repertoire promised (m): Δ·d.
    pub prior: f64,
    /// Progress along d the damaged robot made (m).
    pub progress: f64,
}

/// The outcome of recovering from one failure.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Recovery {
    pub joint: usize,
    pub mode: FailureMode,
    /// Direction of the robot's own intact run (the mission: keep walking along it).
    pub direction: [f64; 2],
    /// dis of the robot's own controller, intact (m).
    pub intact_dis: f64,
    /// Progress along d of the robot's own controller with the joint failed: no adaptation
    /// (m; what `modevo damage` reports).
    pub no_adaptation: f64,
    pub trials: Vec<RecoveryTrial>,
    /// Best progress over the own controller's damaged run and the trials (m): what the
    /// robot walks with after recovery.
    pub recovered: f64,
    /// Trials run until the stopping rule held (or the budget); 0 when the own controller's
    /// damaged run already met it.
    pub trials_needed: usize,
    /// True if the stopping rule held; false if the budget ran out.
    pub converged: bool,
}

/// IT&E on the repertoire in `dir` after `joint` fails (`settings.mode`).
pub fn recover(
    dir: &Path,
    joint: usize,
    settings: &RecoverSettings,
) -> Result<Recovery, RecoveryError> {
    let state = RepertoireState::load(dir)?;
    let config = state.config()?;
    let robot = Robot::develop(&state.genome, &config.develop());
    let joints = robot.body.joints.len();
    if joint >= joints {
        return Err(RecoveryError::Folder {
            path: dir.join(STATE),
            reason: format!("--fail {joint}: the robot has {joints} joints (0..{joints})"),
        });
    }
    let protocol = config.protocol();
    let backend = protocol.engine.backend();
    let bench = settled(&backend, dir, &robot, &protocol)?;
    // The mission: keep walking along the robot's own intact direction (the evaluation's
    // d, from the same intact run).
    let intact = bench.run(&state.genome, &RunKind::Intact);
    let own = objectives(
        intact.start,
        intact.end,
        &[],
        &protocol.eval.objective_params(),
    );
    let d = own.direction;
    let damage = RunKind::Damaged(Failure {
        mode: settings.mode,
        joints: vec![joint],
    });
    let layout = ControllerLayout::of(&robot);
    let no_adaptation = bench.run(&state.genome, &damage).progress(d);
    let elites: Vec<(usize, &modevo_moo::map_elites::Elite<TrialInfo>)> =
        state.search.archive.iter().map(|(&c, e)| (c, e)).collect();
    let range = state.settings.range;
    let xs: Vec<Vec<f64>> = elites
        .iter()
        .map(|(_, e)| e.descriptor.iter().map(|v| v / range).collect())
        .collect();
    let priors: Vec<f64> = elites
        .iter()
        .map(|(_, e)| e.descriptor[0] * d[0] + e.descriptor[1] * d[1])
        .collect();
    // Performances are normalised by the best promise, so the kernel's variance is 1.
    let scale = priors.iter().copied().fold(own.dis, f64::max);
    let scale = if scale > 0.0 { scale } else { 1.0 };
    let mut gp = gp::Gp::new(settings.rho, 1.0, settings.noise);
    // Observation 0 is the run that revealed the damage: the robot's own controller on the
    // damaged body, at its own intact behaviour (Δ, promising dis along d). It is not an
    // adaptation trial; if it already meets the stopping rule, no trial is needed.
    let own_x = layout.get(&state.genome);
    let own_b = intact.displacement();
    let (mut tx, mut ty, mut tm) = (
        vec![own_b.iter().map(|v| v / range).collect::<Vec<f64>>()],
        vec![no_adaptation / scale],
        vec![own.dis / scale],
    );
    gp.fit(&tx, &ty, &tm);
    let mut trials = vec![];
    let mut tried: Vec<bool> = elites.iter().map(|(_, e)| e.x == own_x).collect();
    let stop_rule = |gp: &gp::Gp, ty: &[f64]| {
        let best_mean = xs
            .iter()
            .zip(&priors)
            .map(|(x, &m)| gp.predict(x, m / scale).0)
            .fold(f64::NEG_INFINITY, f64::max);
        let best_seen = ty.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        best_seen >= settings.alpha * best_mean
    };
    let mut converged = stop_rule(&gp, &ty);
    while !converged && trials.len() < settings.max_trials && tried.iter().any(|t| !t) {
        let posterior: Vec<(f64, f64)> = xs
            .iter()
            .zip(&priors)
            .zip(&tried)
            .map(|((x, &m), &t)| {
                if t {
                    // A deterministic trial need not be repeated.
                    (f64::NEG_INFINITY, 0.0)
                } else {
                    gp.predict(x, m / scale)
                }
            })
            .collect();
        let Some(i) = gp::ucb_argmax(&posterior, settings.kappa) else {
            break;
        };
        let (cell, e) = elites[i];
        let g = layout.set(&state.genome, &e.x);
        let progress = bench.run(&g, &damage).progress(d);
        let progress = if progress.is_finite() { progress } else { -1.0 };
        tried[i] = true;
        trials.push(RecoveryTrial {
            cell,
            descriptor: [e.descriptor[0], e.descriptor[1]],
            prior: priors[i],
            progress,
        });
        tx.push(xs[i].clone());
        ty.push(progress / scale);
        tm.push(priors[i] / scale);
        gp.fit(&tx, &ty, &tm);
        converged = stop_rule(&gp, &ty);
    }
    let recovered = trials
        .iter()
        .map(|t| t.progress)
        .fold(no_adaptation, f64::max);
    Ok(Recovery {
        joint,
        mode: settings.mode,
        direction: d,
        intact_dis: own.dis,
        no_adaptation,
        trials_needed: trials.len(),
        trials,
        recovered,
        converged,
    })
}

/// Draws the repertoire with a recovery's trials marked, as `dir/recovery_jJ.png`/`.svg`.
pub fn draw_recovery(dir: &Path, r: &Recovery) -> Result<Vec<PathBuf>, RecoveryError> {
    let state = RepertoireState::load(dir)?;
    let n = r.trials.len();
    let mut marks: Vec<Mark> = r
        .trials
        .iter()
        .enumerate()
        .map(|(k, t)| Mark {
            name: format!("{}", k + 1),
            label: if k + 1 == n {
                format!("trial {} (last): progress {:.3} m", k + 1, t.progress)
            } else {
                format!("trial {}: {:.3} m", k + 1, t.progress)
            },
            color: plot::palette(k, n.max(10)),
            at: (t.descriptor[0], t.descriptor[1]),
        })
        .collect();
    marks.truncate(10);
    let r0 = state.settings.range / 2.0;
    marks.push(Mark {
        name: "d".into(),
        label: "mission: the intact direction d".into(),
        color: plot::RGBColor(0, 0, 0),
        at: (r.direction[0] * r0, r.direction[1] * r0),
    });
    draw_archive(
        dir,
        &state,
        Some((&format!("recovery_j{}", r.joint), marks)),
    )
}
