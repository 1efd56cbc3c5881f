//! `modevo._modevo`: the compiled core of the Python package (docs/python.md).
//!
//! A thin layer: every class wraps a type of the `modevo` crate, every function calls the
//! code the CLI calls, so results are the CLI's bit for bit. Errors become Python
//! exceptions carrying the CLI's one-line message (`error: …` without the prefix).
//! Long work (evaluation, generations) runs with the GIL released, on a rayon pool.

mod body;
mod common;
mod config;
mod errors;
mod genome;

use body::PyBody;
use common::{f64_array, json_to_py, module_function, np_array, pool};
use config::{config_or_default, PyConfig};
use errors::{message, run_error, ConfigError, GenomeError, ModevoError, RunError};
use genome::PyGenome;
use modevo::config::Config;
use modevo::control::ModuleReading;
use modevo::eval::episode::{
    failure_problem, reading_from, GLOBAL_OBSERVATION, MODULE_OBSERVATION, RAW_READINGS,
};
use modevo::eval::json::{evaluation_json, Placeholders, Size};
use modevo::eval::{
    evaluate_with_runs, Actuation, ControllerPolicy, Episode, EpisodeError, EvalConfig, Evaluation,
    Failure, FailureMode, FailureOutcome, FailureSet, Measured, ObjectiveParams, Objectives,
    Protocol, Replicate, Robot, RunKind, RunPath, TaskRef, Trajectory, UNSTABLE_REM,
};
use modevo::experiment::{ExternalObjectives, GenerationSummary, Individual, Run, Simulated};
use modevo::genome::Genome;
use modevo::genome::SENSOR_SLOTS;
use modevo::moo::Sense;
use modevo::phenotype::develop;
use modevo::sim::mujoco::MujocoBackend;
use modevo::sim::World;
use modevo::task::Task;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use serde_json::{json, Value};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

// ------------------------------------------------------------------------- Evaluation

/// The outcome of one single-joint failure run.
#[pyclass(name = "Failure", module = "modevo", frozen)]
struct PyFailure {
    inner: FailureOutcome,
}

#[pymethods]
impl PyFailure {
    /// Index of the failed joint.
    #[getter]
    fn joint(&self) -> usize {
        self.inner.joint
    }

    /// Every damaged joint.
    #[getter]
    fn joints(&self) -> Vec<usize> {
        self.inner.joints.clone()
    }

    /// The kind of damage (`passive`, `locked`, ...).
    #[getter]
    fn mode(&self) -> &'static str {
        self.inner.mode.name()
    }

    /// Final centre of mass (x, y) of the damaged robot.
    #[getter]
    fn final_xy(&self) -> [f64; 2] {
        self.inner.final_xy
    }

    /// Distance (m) left to the target, before any penalty.
    #[getter]
    fn rem(&self) -> f64 {
        self.inner.rem
    }

    /// Forward progress (m) along the intact direction; negative = the wrong way.
    #[getter]
    fn progress(&self) -> f64 {
        self.inner.progress
    }

    fn __repr__(&self) -> String {
        format!(
            "Failure(joint={}, mode={:?}, rem={}, progress={})",
            self.inner.joint,
            self.inner.mode.name(),
            self.inner.rem,
            self.inner.progress
        )
    }
}

/// The evaluation of one robot: intact run and every single-joint failure.
#[pyclass(name = "Evaluation", module = "modevo", frozen)]
struct PyEvaluation {
    inner: Evaluation,
    /// The `[evaluation]` section it was evaluated under (`to_dict`'s `aggregate`).
    eval: EvalConfig,
    /// The engine that simulated it (`mujoco`, `rapier`).
    engine: String,
    /// Modules and joints of the developed robot.
    modules: usize,
    joints: usize,
    /// With `trajectory=True`: every run's path with the run it belongs to.
    trajectories: Option<Vec<RunPath>>,
}

/// Everything a pickled Evaluation is, but its trajectories (raw bytes beside it).
#[derive(serde::Serialize, serde::Deserialize)]
struct EvaluationState {
    evaluation: Evaluation,
    eval: EvalConfig,
    engine: String,
    modules: usize,
    joints: usize,
}

/// A pickled trajectory: its run's mode (None: intact) and joints, its samples' bytes.
type PathState = (Option<String>, Vec<usize>, Vec<u8>);

/// What `Evaluation.__reduce__` gives pickle: the constructor and its arguments.
type EvaluationReduce<'py> = (Bound<'py, PyAny>, (String, Option<Vec<PathState>>));

fn trajectory_array<'py>(py: Python<'py>, t: &Trajectory) -> PyResult<Bound<'py, PyAny>> {
    py.import("numpy")?
        .call_method1(
            "frombuffer",
            (PyBytes::new(py, &trajectory_bytes(t)), "float64"),
        )?
        .call_method1("reshape", ((t.len(), 4),))
}

fn trajectory_bytes(t: &Trajectory) -> Vec<u8> {
    t.iter()
        .flat_map(|s| s.iter().flat_map(|x| x.to_ne_bytes()))
        .collect()
}

/// A number where the robot is valid, NaN where it is a placeholder (an invalid robot's
/// dis 0 and rem 1e9, which only make NSGA-II rank it last).
fn or_nan(valid: bool, x: f64) -> f64 {
    if valid {
        x
    } else {
        f64::NAN
    }
}

impl PyEvaluation {
    fn new(
        inner: Evaluation,
        eval: &EvalConfig,
        engine: &str,
        robot: &Robot,
        trajectories: Option<Vec<RunPath>>,
    ) -> Self {
        PyEvaluation {
            inner,
            eval: eval.clone(),
            engine: engine.to_string(),
            modules: robot.body.modules.len(),
            joints: robot.body.joints.len(),
            trajectories,
        }
    }

    /// `modevo eval --json`'s object (format 2, src/eval/json.rs), `replicates` and
    /// `spread` included when there are replicates, with null for every placeholder of an
    /// invalid robot (docs/python.md, "Invalid robots").
    fn cli_json(&self) -> Value {
        let size = Size {
            modules: self.modules,
            joints: self.joints,
        };
        evaluation_json(
            &self.inner,
            &self.eval,
            &self.engine,
            size,
            self.inner.wall_time_s,
            Placeholders::Null,
        )
    }

    /// The pickled form: the exact JSON of everything but the trajectories, and the
    /// trajectories' raw bytes (NaN and all, bit for bit).
    fn state(&self) -> (String, Option<Vec<PathState>>) {
        let state = EvaluationState {
            evaluation: self.inner.clone(),
            eval: self.eval.clone(),
            engine: self.engine.clone(),
            modules: self.modules,
            joints: self.joints,
        };
        let text = serde_json::to_string(&state).expect("an Evaluation serialises");
        let paths = self.trajectories.as_ref().map(|ts| {
            ts.iter()
                .map(|(kind, t)| match kind {
                    RunKind::Intact => (None, vec![], trajectory_bytes(t)),
                    RunKind::Damaged(f) => (
                        Some(f.mode.name().to_string()),
                        f.joints.clone(),
                        trajectory_bytes(t),
                    ),
                })
                .collect()
        });
        (text, paths)
    }
}

/// An Evaluation from its pickled form (`Evaluation.__reduce__`).
#[pyfunction]
#[pyo3(signature = (state, trajectories = None))]
fn _evaluation_from_state(
    state: &str,
    trajectories: Option<Vec<PathState>>,
) -> PyResult<PyEvaluation> {
    let bad = |why: String| ModevoError::new_err(format!("a pickled Evaluation: {why}"));
    let s: EvaluationState = serde_json::from_str(state).map_err(|e| bad(e.to_string()))?;
    let trajectories = trajectories
        .map(|ts| {
            ts.into_iter()
                .map(|(mode, joints, bytes)| {
                    if bytes.len() % 32 != 0 {
                        return Err(bad(format!(
                            "{} bytes are not (t, x, y, z) samples",
                            bytes.len()
                        )));
                    }
                    let path: Trajectory = bytes
                        .chunks_exact(32)
                        .map(|c| {
                            std::array::from_fn(|k| {
                                f64::from_ne_bytes(c[8 * k..8 * k + 8].try_into().expect("8 bytes"))
                            })
                        })
                        .collect();
                    let kind = match mode {
                        None => RunKind::Intact,
                        Some(m) => RunKind::Damaged(Failure {
                            mode: serde_json::from_value::<FailureMode>(json!(m))
                                .map_err(|e| bad(e.to_string()))?,
                            joints,
                        }),
                    };
                    Ok((kind, path))
                })
                .collect::<PyResult<Vec<_>>>()
        })
        .transpose()?;
    Ok(PyEvaluation {
        inner: s.evaluation,
        eval: s.eval,
        engine: s.engine,
        modules: s.modules,
        joints: s.joints,
        trajectories,
    })
}

#[pymethods]
impl PyEvaluation {
    /// Distance travelled by the intact robot (m): the first objective (maximised). NaN
    /// for an invalid robot (`stable` False).
    #[getter]
    fn dis(&self) -> f64 {
        or_nan(self.inner.stable, self.inner.dis)
    }

    /// Worst remaining distance to the target 1 m ahead over the failures (m): the second
    /// objective (minimised; ×1.5 when dis < 0.20 m). NaN for an invalid robot.
    #[getter]
    fn rem(&self) -> f64 {
        or_nan(self.inner.stable, self.inner.rem)
    }

    /// (dis, rem) as modevo's NSGA-II ranks them: an invalid robot's are (0.0, 1e9)
    /// (`UNSTABLE_REM`), worse than any valid robot's; otherwise `dis` and `rem`.
    #[getter]
    fn objectives(&self) -> (f64, f64) {
        (self.inner.dis, self.inner.rem)
    }

    /// False when a run blew up or the `max_com_drop` guard caught a fall (see `note`).
    #[getter]
    fn stable(&self) -> bool {
        self.inner.stable
    }

    /// Why the robot is unstable, if so.
    #[getter]
    fn note(&self) -> Option<String> {
        self.inner.note.clone()
    }

    /// Centre of mass (x, y) after the settle: the start. None when the robot could not
    /// be dropped and settled.
    #[getter]
    fn start(&self) -> Option<[f64; 2]> {
        self.inner.settled().then_some(self.inner.start)
    }

    /// Centre of mass (x, y) at the end of the intact run. None for an invalid robot.
    #[getter]
    fn intact_final(&self) -> Option<[f64; 2]> {
        self.inner.stable.then_some(self.inner.intact_final)
    }

    /// Unit direction of the intact run. None for an invalid robot.
    #[getter]
    fn direction(&self) -> Option<[f64; 2]> {
        self.inner.stable.then_some(self.inner.direction)
    }

    /// The target, 1 m ahead of the start along `direction`. None for an invalid robot.
    #[getter]
    fn target(&self) -> Option<[f64; 2]> {
        self.inner.stable.then_some(self.inner.target)
    }

    /// Smallest forward progress over the failures (dis if there are none). NaN for an
    /// invalid robot.
    #[getter]
    fn worst_progress(&self) -> f64 {
        or_nan(self.inner.stable, self.inner.worst_progress())
    }

    /// Modules of the developed robot.
    #[getter]
    fn modules(&self) -> usize {
        self.modules
    }

    /// Hinge joints of the developed robot.
    #[getter]
    fn joints(&self) -> usize {
        self.joints
    }

    /// The engine that simulated it: "mujoco" or "rapier".
    #[getter]
    fn engine(&self) -> &str {
        &self.engine
    }

    /// One outcome per failure run, in the failure set's order (empty for an invalid
    /// robot).
    #[getter]
    fn failures(&self) -> Vec<PyFailure> {
        self.inner
            .failures
            .iter()
            .map(|f| PyFailure { inner: f.clone() })
            .collect()
    }

    /// With `evaluation.replicates` > 1: each replicate's dis, rem, worst progress and
    /// stability (0 = nominal), as dicts (NaN for an invalid replicate's numbers); empty
    /// otherwise.
    #[getter]
    fn replicates<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .replicates
            .iter()
            .map(|r: &Replicate| {
                let d = PyDict::new(py);
                d.set_item("dis", or_nan(r.stable, r.dis))?;
                d.set_item("rem", or_nan(r.stable, r.rem))?;
                d.set_item("worst_progress", or_nan(r.stable, r.worst_progress))?;
                d.set_item("stable", r.stable)?;
                Ok(d)
            })
            .collect()
    }

    /// Summed wall time of the robot's runs (s).
    #[getter]
    fn wall_time_s(&self) -> f64 {
        self.inner.wall_time_s
    }

    /// With `evaluate(..., trajectory=True)`: the centre-of-mass path of every run that
    /// was simulated, each a dict naming its run — `run` ("intact" or "damaged"), `mode`
    /// (None, or the damage: "passive", ...), `joints` (the damaged joints: [] or [2] or
    /// [2, 5]), `label` (the `run,joint` columns of `eval --trajectory`: ("intact", ""),
    /// ("passive", "2+5")) — and `path`, a numpy array of shape (samples, 4): columns t, x,
    /// y, z. Intact first, then the failure set's order. A run that could not be simulated
    /// has no entry; an invalid robot's runs have theirs (its `failures` is empty); a
    /// jointless robot has no run, so []. None without `trajectory=True`.
    #[getter]
    fn trajectories<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyList>>> {
        let Some(ts) = &self.trajectories else {
            return Ok(None);
        };
        let items = ts
            .iter()
            .map(|(kind, t)| {
                let d = PyDict::new(py);
                let (run, mode, joints) = match kind {
                    RunKind::Intact => ("intact", None, vec![]),
                    RunKind::Damaged(f) => ("damaged", Some(f.mode.name()), f.joints.clone()),
                };
                d.set_item("run", run)?;
                d.set_item("mode", mode)?;
                d.set_item("joints", joints)?;
                d.set_item("label", kind.label())?;
                d.set_item("path", trajectory_array(py, t)?)?;
                Ok(d)
            })
            .collect::<PyResult<Vec<_>>>()?;
        Ok(Some(PyList::new(py, items)?))
    }

    /// `modevo eval --json`'s object (format 2) as a dict, field for field, floats exact —
    /// but for an invalid robot's placeholders, which are None here (docs/python.md says
    /// which), and `wall_time_s`, the summed run time here and the command's time there.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.cli_json().to_string())
    }

    /// Pickle and copy: the exact JSON form, trajectories as raw bytes.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<EvaluationReduce<'py>> {
        Ok((module_function(py, "_evaluation_from_state")?, self.state()))
    }

    /// Equal when everything is, floats bit for bit (trajectories included).
    fn __eq__(&self, other: &Self) -> bool {
        self.state() == other.state()
    }

    fn __repr__(&self) -> String {
        format!(
            "Evaluation(dis={}, rem={}, stable={}, failures={})",
            self.dis(),
            self.rem(),
            self.inner.stable,
            self.inner.failures.len()
        )
    }
}

/// Genomes from one Genome or an iterable of them.
fn genome_list(genomes: &Bound<'_, PyAny>) -> PyResult<Vec<Genome>> {
    if let Ok(g) = genomes.downcast::<PyGenome>() {
        return Ok(vec![g.get().inner.clone()]);
    }
    genomes
        .try_iter()?
        .map(|g| Ok(g?.downcast::<PyGenome>()?.get().inner.clone()))
        .collect()
}

/// About how long (s) one chunk of `evaluate` runs: the time Ctrl-C may wait.
const CHUNK_SECONDS: f64 = 0.4;

/// How often (s) `evaluate` looks for Ctrl-C while a chunk runs.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Evaluates genomes as `modevo eval` does: settle, intact run, every single-joint
/// failure (the config's `[evaluation]`; default: the paper's protocol), in parallel on
/// `threads` workers (None or 0 = one per core) with the GIL released. Results are the
/// same for any thread count. Returns one Evaluation per genome, in order.
///
/// The genomes are evaluated in chunks of about 0.4 s (each robot's evaluation is
/// independent of the others', so the results do not depend on the chunks): after each,
/// `progress(done, total)` is called, if given, on the calling thread; Ctrl-C raises
/// KeyboardInterrupt within a fraction of a second (the chunk in flight finishes in the
/// background and is discarded), as does an exception raised by `progress`.
///
/// `failures` chooses the damaged runs instead of the config's set (None or "all": the
/// config's `failure_modes` × joints, pairs if configured): a list whose items are a joint
/// `j` or a list of joints `[a, b]` (failed together), each under every mode of
/// `evaluation.failure_modes` in turn, or a pair `(mode, j)` / `(mode, [a, b])` under that
/// mode only; or a callable `failures(joints) -> list` called once per joint count of the
/// batch. Runs are in the list's order; rem is the worst over them (an empty list: the
/// intact run alone, rem the penalised target distance). Joints a robot does not have raise
/// ValueError naming the genome. With `arrays=True` the result is `(evaluations,
/// evaluation_arrays(evaluations))`.
#[pyfunction]
#[pyo3(signature = (genomes, config = None, threads = None, trajectory = false, engine = "mujoco", progress = None, failures = None, arrays = false))]
#[allow(clippy::too_many_arguments)]
fn evaluate<'py>(
    py: Python<'py>,
    genomes: &Bound<'py, PyAny>,
    config: Option<&PyConfig>,
    threads: Option<usize>,
    trajectory: bool,
    engine: &str,
    progress: Option<Bound<'py, PyAny>>,
    failures: Option<&Bound<'py, PyAny>>,
    arrays: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let config = config_or_default(config);
    let genomes = genome_list(genomes)?;
    let pool = pool(threads)?;
    let mut protocol = config.protocol();
    let dev = config.develop();
    let rapier = match engine {
        "mujoco" => false,
        "rapier" => true,
        other => {
            return Err(ModevoError::new_err(format!(
                "unknown engine {other:?}: choose \"mujoco\" or \"rapier\""
            )))
        }
    };
    if rapier {
        if let Some(why) = protocol.unsupported_by(&modevo::sim::rapier::RapierBackend::default()) {
            return Err(ConfigError::new_err(why));
        }
    }
    if let Some(spec) = failures.filter(|f| !is_all(f)) {
        let table = chosen_failures(spec, &genomes, &dev, &protocol, rapier)?;
        protocol.task = TaskRef::new(Chosen {
            inner: protocol.task.clone(),
            table,
            label: spec.repr()?.to_string(),
        });
    }
    let total = genomes.len();
    let stop = Arc::new(AtomicBool::new(false));
    let (tx, rx) = mpsc::channel::<Vec<(Robot, Evaluation, Vec<RunPath>)>>();
    // The worker owns what it needs, so that an interrupted call can return at once.
    let worker = {
        let (stop, protocol) = (Arc::clone(&stop), protocol.clone());
        std::thread::spawn(move || {
            let workers = pool.current_num_threads().max(1);
            let (mut next, mut size) = (0, workers);
            while next < genomes.len() && !stop.load(Ordering::SeqCst) {
                let end = (next + size).min(genomes.len());
                let t = Instant::now();
                let chunk = pool.install(|| {
                    let robots: Vec<Robot> = genomes[next..end]
                        .iter()
                        .map(|g| Robot::develop(g, &dev))
                        .collect();
                    let results = if rapier {
                        evaluate_with_runs(
                            &modevo::sim::rapier::RapierBackend::default(),
                            &robots,
                            &protocol,
                            trajectory,
                        )
                    } else {
                        evaluate_with_runs(&MujocoBackend, &robots, &protocol, trajectory)
                    };
                    robots
                        .into_iter()
                        .zip(results)
                        .map(|(r, (e, t))| (r, e, t))
                        .collect::<Vec<_>>()
                });
                if tx.send(chunk).is_err() {
                    break;
                }
                let per_robot = t.elapsed().as_secs_f64() / (end - next) as f64;
                size = ((CHUNK_SECONDS / per_robot.max(1e-6)) as usize).clamp(1, 4 * workers);
                next = end;
            }
        })
    };
    // Receiver is Send but not Sync: a Mutex lets the GIL-free waits borrow it.
    let rx = std::sync::Mutex::new(rx);
    let interrupted = |e: PyErr| {
        stop.store(true, Ordering::SeqCst);
        Err(e)
    };
    let mut out = Vec::with_capacity(total);
    while out.len() < total {
        let received = py.allow_threads(|| {
            let rx = rx.lock().unwrap_or_else(|e| e.into_inner());
            rx.recv_timeout(SIGNAL_POLL)
        });
        match received {
            Ok(chunk) => {
                out.extend(chunk.into_iter().map(|(robot, e, t)| {
                    PyEvaluation::new(e, &protocol.eval, engine, &robot, trajectory.then_some(t))
                }));
                if let Some(f) = &progress {
                    if let Err(e) = f.call1((out.len(), total)) {
                        return interrupted(e);
                    }
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(ModevoError::new_err(
                    "the evaluation stopped: a worker thread panicked",
                ))
            }
        }
        if let Err(e) = py.check_signals() {
            return interrupted(e);
        }
    }
    let _ = py.allow_threads(|| worker.join());
    let list = PyList::new(py, out)?;
    if arrays {
        let a = evaluation_arrays(py, &list)?;
        Ok((list, a).into_pyobject(py)?.into_any())
    } else {
        Ok(list.into_any())
    }
}

/// Writes `robot.xml`, `controller.json` and `genome.json` into `dir` as `modevo export`
/// does; returns the body.
#[pyfunction]
#[pyo3(signature = (genome, dir, config = None, name = "robot"))]
fn export(
    genome: &PyGenome,
    dir: PathBuf,
    config: Option<&PyConfig>,
    name: &str,
) -> PyResult<PyBody> {
    let config = config_or_default(config);
    modevo::export::export_robot_with_protocol(
        &genome.inner,
        &config.develop(),
        &config.protocol(),
        &dir,
        name,
    )
    .map(|inner| PyBody { inner })
    .map_err(|e| ModevoError::new_err(format!("cannot write into {}: {e}", dir.display())))
}

/// Renders the robot to a PNG still (headless OSMesa): settled, then `time` seconds of its
/// intact run.
#[pyfunction]
#[pyo3(signature = (genome, path, config = None, time = 0.0, width = 640, height = 480))]
fn render(
    py: Python<'_>,
    genome: &PyGenome,
    path: PathBuf,
    config: Option<&PyConfig>,
    time: f64,
    width: u32,
    height: u32,
) -> PyResult<()> {
    let config = config_or_default(config);
    let opts = modevo::render::RenderOptions {
        width,
        height,
        time,
        ..Default::default()
    };
    let genome = genome.inner.clone();
    py.allow_threads(|| modevo::render::render_genome_png(&genome, &config, &path, &opts))
        .map(|_| ())
        .map_err(|e| ModevoError::new_err(message(e)))
}

// ------------------------------------------------------------------ Chosen failures

/// Whether `evaluate`'s `failures` is the string "all" (the config's set).
fn is_all(spec: &Bound<'_, PyAny>) -> bool {
    spec.extract::<String>().is_ok_and(|s| s == "all")
}

/// A joint index from Python (a non-negative int, numpy ints too; not a bool).
fn joint_index(x: &Bound<'_, PyAny>) -> PyResult<usize> {
    if x.is_instance_of::<pyo3::types::PyBool>() || x.is_instance_of::<pyo3::types::PyString>() {
        return Err(PyTypeError::new_err(format!(
            "a joint is an int, got {}",
            x.repr()?
        )));
    }
    let j: i64 = x
        .call_method0("__index__")
        .and_then(|i| i.extract())
        .map_err(|_| {
            let r = x.repr().map(|r| r.to_string()).unwrap_or_default();
            PyTypeError::new_err(format!("a joint is an int, got {r}"))
        })?;
    usize::try_from(j).map_err(|_| PyValueError::new_err(format!("joint {j} is negative")))
}

/// One joint or a list of joints.
fn joint_list(x: &Bound<'_, PyAny>) -> PyResult<Vec<usize>> {
    if x.hasattr("__index__")? {
        return Ok(vec![joint_index(x)?]);
    }
    if x.is_instance_of::<pyo3::types::PyString>() {
        return Err(PyTypeError::new_err(format!(
            "joints are an int or a list of ints, got {}",
            x.repr()?
        )));
    }
    let joints = x
        .try_iter()
        .map_err(|_| {
            PyTypeError::new_err(format!(
                "joints are an int or a list of ints, got {}",
                x.repr().map(|r| r.to_string()).unwrap_or_default()
            ))
        })?
        .map(|j| joint_index(&j?))
        .collect::<PyResult<Vec<usize>>>()?;
    if joints.is_empty() {
        return Err(PyValueError::new_err("a failure names at least one joint"));
    }
    Ok(joints)
}

/// A failure mode by name.
fn failure_mode(name: &str) -> PyResult<FailureMode> {
    FailureMode::parse(name).ok_or_else(|| {
        let all: Vec<&str> = FailureMode::ALL.iter().map(|m| m.name()).collect();
        PyValueError::new_err(format!(
            "unknown failure mode {name:?}: choose one of {}",
            all.join(", ")
        ))
    })
}

/// The failures of `evaluate`'s list `spec` (see its docstring), modes from `modes`.
fn failure_items(spec: &Bound<'_, PyAny>, modes: &[FailureMode]) -> PyResult<Vec<Failure>> {
    if spec.is_instance_of::<pyo3::types::PyString>() {
        return Err(PyValueError::new_err(format!(
            "failures={}: give None or \"all\" (the config's set), a list, or a callable",
            spec.repr()?
        )));
    }
    let items = spec.try_iter().map_err(|_| {
        PyTypeError::new_err("failures must be None, \"all\", a list or a callable")
    })?;
    let mut out = Vec::new();
    for item in items {
        let item = item?;
        let moded = item.downcast::<pyo3::types::PyTuple>().ok().filter(|t| {
            t.len() == 2
                && t.get_item(0)
                    .is_ok_and(|m| m.is_instance_of::<pyo3::types::PyString>())
        });
        match moded {
            Some(t) => {
                let mode = failure_mode(&t.get_item(0)?.extract::<String>()?)?;
                out.push(Failure {
                    mode,
                    joints: joint_list(&t.get_item(1)?)?,
                });
            }
            None => {
                let joints = joint_list(&item)?;
                out.extend(modes.iter().map(|&mode| Failure {
                    mode,
                    joints: joints.clone(),
                }));
            }
        }
    }
    Ok(out)
}

/// The chosen failures of every joint count in the batch, each checked against it.
fn chosen_failures(
    spec: &Bound<'_, PyAny>,
    genomes: &[Genome],
    dev: &modevo::phenotype::DevelopConfig,
    protocol: &Protocol,
    rapier: bool,
) -> PyResult<HashMap<usize, Vec<Failure>>> {
    let modes = &protocol.eval.failure_modes;
    let fixed = if spec.is_callable() {
        None
    } else {
        Some(failure_items(spec, modes)?)
    };
    let mut table: HashMap<usize, Vec<Failure>> = HashMap::new();
    for (i, g) in genomes.iter().enumerate() {
        let joints = develop(g, dev).joints.len();
        if joints == 0 || table.contains_key(&joints) {
            continue; // a jointless robot runs nothing
        }
        let list = match &fixed {
            Some(l) => l.clone(),
            None => failure_items(&spec.call1((joints,))?, modes)?,
        };
        for f in &list {
            let why = if rapier {
                failure_problem(&modevo::sim::rapier::RapierBackend::default(), f, joints)
            } else {
                failure_problem(&MujocoBackend, f, joints)
            };
            if let Some(why) = why {
                return Err(PyValueError::new_err(format!(
                    "failures: {} of joints {:?} cannot run on genome {i}: {why}",
                    f.mode.name(),
                    f.joints
                )));
            }
        }
        table.insert(joints, list);
    }
    Ok(table)
}

/// The configured task with the damaged runs chosen by `evaluate`'s caller.
struct Chosen {
    inner: TaskRef,
    /// The damaged runs of each joint count of the batch.
    table: HashMap<usize, Vec<Failure>>,
    /// The choice as the caller wrote it (`describe`).
    label: String,
}

impl Task for Chosen {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn describe(&self) -> String {
        format!("{}; failures={}", self.inner.describe(), self.label)
    }
    fn objective_names(&self) -> [&str; 2] {
        self.inner.objective_names()
    }
    fn senses(&self) -> [Sense; 2] {
        self.inner.senses()
    }
    fn invalid(&self) -> [f64; 2] {
        self.inner.invalid()
    }
    fn failures(&self, joints: usize, _configured: &FailureSet) -> Vec<Failure> {
        self.table.get(&joints).cloned().unwrap_or_default()
    }
    fn score(&self, m: &Measured, p: &ObjectiveParams) -> Objectives {
        self.inner.score(m, p)
    }
    fn bound(&self, m: &Measured, p: &ObjectiveParams) -> Option<[f64; 2]> {
        self.inner.bound(m, p)
    }
}

/// Numbers of many evaluations as numpy arrays, one row per evaluation (a dict): `dis`,
/// `rem`, `worst_progress` (float64, NaN for an invalid robot, as the attributes),
/// `objectives` (n × 2, what NSGA-II ranks: never NaN), `stable` (bool), `modules`,
/// `joints`, `failures` (int64: failure runs of each), and `progress`, `failure_rem` (n × F
/// with F the most failure runs of any: each failure's forward progress and remaining
/// distance in the order of `Evaluation.failures`, NaN-padded).
#[pyfunction]
fn evaluation_arrays<'py>(
    py: Python<'py>,
    evaluations: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let evs: Vec<Bound<'py, PyEvaluation>> = evaluations
        .try_iter()?
        .map(|e| Ok(e?.downcast_into::<PyEvaluation>()?))
        .collect::<PyResult<_>>()?;
    let evs: Vec<&PyEvaluation> = evs.iter().map(|e| e.get()).collect();
    let width = evs
        .iter()
        .map(|e| e.inner.failures.len())
        .max()
        .unwrap_or(0);
    let d = PyDict::new(py);
    let col = |f: &dyn Fn(&PyEvaluation) -> f64| evs.iter().map(|e| f(e)).collect::<Vec<f64>>();
    d.set_item("dis", f64_array(py, &col(&|e| e.dis()), &[evs.len()])?)?;
    d.set_item("rem", f64_array(py, &col(&|e| e.rem()), &[evs.len()])?)?;
    d.set_item(
        "worst_progress",
        f64_array(py, &col(&|e| e.worst_progress()), &[evs.len()])?,
    )?;
    let objectives: Vec<f64> = evs
        .iter()
        .flat_map(|e| [e.inner.dis, e.inner.rem])
        .collect();
    d.set_item("objectives", f64_array(py, &objectives, &[evs.len(), 2])?)?;
    let stable: Vec<bool> = evs.iter().map(|e| e.inner.stable).collect();
    d.set_item("stable", np_array(py, stable, "bool")?)?;
    let ints =
        |f: &dyn Fn(&PyEvaluation) -> usize| evs.iter().map(|e| f(e) as i64).collect::<Vec<i64>>();
    d.set_item("modules", np_array(py, ints(&|e| e.modules), "int64")?)?;
    d.set_item("joints", np_array(py, ints(&|e| e.joints), "int64")?)?;
    d.set_item(
        "failures",
        np_array(py, ints(&|e| e.inner.failures.len()), "int64")?,
    )?;
    let padded = |f: &dyn Fn(&FailureOutcome) -> f64| {
        evs.iter()
            .flat_map(|e| {
                let row: Vec<f64> = e.inner.failures.iter().map(f).collect();
                (0..width).map(move |k| match (e.inner.stable, row.get(k)) {
                    (true, Some(&x)) => x,
                    _ => f64::NAN,
                })
            })
            .collect::<Vec<f64>>()
    };
    d.set_item(
        "progress",
        f64_array(py, &padded(&|f| f.progress), &[evs.len(), width])?,
    )?;
    d.set_item(
        "failure_rem",
        f64_array(py, &padded(&|f| f.rem), &[evs.len(), width])?,
    )?;
    Ok(d)
}

// ------------------------------------------------------------------------------ Env

/// The compiled core of `modevo.Env` (python/modevo/env.py): one run of a robot, intact or
/// under one failure, stepped one control period at a time (src/eval/episode.rs). Bound
/// to the thread that made it (its renderer's OpenGL context is).
#[pyclass(name = "_EnvCore", module = "modevo._modevo", unsendable)]
struct PyEnvCore {
    ep: Episode<MujocoBackend>,
    actuation: Actuation,
    renderer: Option<(u32, u32, modevo::mujoco::Renderer)>,
    camera_distance: f64,
    obs: Vec<f64>,
}

fn episode_error(e: EpisodeError) -> PyErr {
    PyValueError::new_err(e.0)
}

#[pymethods]
impl PyEnvCore {
    /// Develops, drops and settles the robot, runs modevo's controller's intact run once
    /// (the reference of `progress` and the default heading); see modevo.Env.
    #[new]
    #[pyo3(signature = (genome, config = None, failure = None, mode = None, action = "command", heading = None))]
    fn new(
        py: Python<'_>,
        genome: &PyGenome,
        config: Option<&PyConfig>,
        failure: Option<&Bound<'_, PyAny>>,
        mode: Option<&str>,
        action: &str,
        heading: Option<[f64; 2]>,
    ) -> PyResult<Self> {
        let config = config_or_default(config);
        let actuation = match action {
            "command" => Actuation::Command,
            "torque" => Actuation::Torque,
            other => {
                return Err(PyValueError::new_err(format!(
                    "action={other:?}: choose \"command\" (motor commands before the speed–torque law) or \"torque\" (torques after it)"
                )))
            }
        };
        let failure = match (failure.filter(|f| !f.is_none()), mode) {
            (None, None) => None,
            (None, Some(m)) => {
                return Err(PyValueError::new_err(format!(
                    "mode={m:?} needs a failure: the joint (or joints) it damages"
                )))
            }
            (Some(f), m) => Some(Failure {
                mode: match m {
                    Some(m) => failure_mode(m)?,
                    None => config
                        .evaluation
                        .failure_modes
                        .first()
                        .copied()
                        .unwrap_or_default(),
                },
                joints: joint_list(f)?,
            }),
        };
        let robot = Robot::develop(&genome.inner, &config.develop());
        let protocol = config.protocol();
        let ep = py
            .allow_threads(|| Episode::new(MujocoBackend, robot, &protocol, failure, heading))
            .map_err(episode_error)?;
        let body = ep.body();
        let n = body.modules.len().max(1) as f64;
        let centre = body
            .modules
            .iter()
            .fold(body.modules[0].position * 0.0, |a, m| a + m.position)
            / n;
        let radius = body
            .modules
            .iter()
            .map(|m| (m.position - centre).norm() + m.half_size.norm())
            .fold(0.0, f64::max);
        Ok(PyEnvCore {
            ep,
            actuation,
            renderer: None,
            camera_distance: (4.0 * radius).clamp(0.3, 100.0),
            obs: Vec::new(),
        })
    }

    /// Starts the run anew; the first observation (float64 bytes) and the info dict.
    fn reset<'py>(&mut self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>)> {
        self.ep.reset().map_err(episode_error)?;
        Ok((self.observation(py)?, self.info(py)?))
    }

    /// One control period under `action` (float64 bytes: substeps × joints, or joints):
    /// (observation, reward, terminated, truncated, info).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &[u8],
    ) -> PyResult<(Bound<'py, PyAny>, f64, bool, bool, Bound<'py, PyDict>)> {
        let values: Vec<f64> = action
            .chunks_exact(8)
            .map(|b| f64::from_ne_bytes(b.try_into().expect("8 bytes")))
            .collect();
        let o = self
            .ep
            .step(&values, self.actuation)
            .map_err(episode_error)?;
        Ok((
            self.observation(py)?,
            o.reward,
            o.terminated,
            o.truncated,
            self.info(py)?,
        ))
    }

    /// The observation of the last tick (float64 numpy array).
    fn observation<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.ep.observation(&mut self.obs);
        f64_array(py, &self.obs, &[self.obs.len()])
    }

    /// The info dict: time, position, stable, the torques of the last period; once the run
    /// is over also where it ended as `evaluate` measures it.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let o = self.ep.outcome();
        d.set_item("time", self.ep.time())?;
        d.set_item("position", o.com)?;
        d.set_item("stable", o.stable)?;
        let applied = self.ep.applied_torques();
        let j = self.ep.body().joints.len();
        d.set_item(
            "torques",
            f64_array(py, applied, &[applied.len() / j.max(1), j])?,
        )?;
        if self.ep.done() {
            d.set_item("final_xy", [o.com[0], o.com[1]])?;
            d.set_item("start", o.start)?;
            d.set_item("dis", o.dis)?;
            d.set_item("progress", o.progress)?;
            d.set_item("rem", o.rem)?;
            d.set_item("direction", o.direction)?;
            d.set_item("note", o.note)?;
        }
        Ok(d)
    }

    /// An RGB image (bytes, height × width × 3, rows top first) of the current state.
    fn render<'py>(
        &mut self,
        py: Python<'py>,
        width: u32,
        height: u32,
    ) -> PyResult<Bound<'py, PyBytes>> {
        let Some(world) = self.ep.world() else {
            return Err(PyValueError::new_err("render() before reset()"));
        };
        let data = world.data();
        if !matches!(&self.renderer, Some((w, h, _)) if *w == width && *h == height) {
            let r = modevo::mujoco::Renderer::new(data.model(), width, height)
                .map_err(|e| ModevoError::new_err(message(e)))?;
            self.renderer = Some((width, height, r));
        }
        let (_, _, renderer) = self.renderer.as_mut().expect("made above");
        let camera = modevo::mujoco::CameraSpec {
            lookat: world.com(),
            distance: self.camera_distance,
            azimuth: 120.0,
            elevation: -25.0,
        };
        let image = renderer
            .render(data, &camera)
            .map_err(|e| ModevoError::new_err(message(e)))?;
        Ok(PyBytes::new(py, &image.rgb))
    }

    /// modevo's own controller for this run's body, as a policy.
    fn policy(&self) -> PyControllerPolicy {
        PyControllerPolicy {
            policy: self.ep.controller_policy(),
            modules: self.ep.body().modules.len(),
            readings: vec![ModuleReading::default(); self.ep.body().modules.len()],
            out: Vec::new(),
        }
    }

    #[getter]
    fn modules(&self) -> usize {
        self.ep.body().modules.len()
    }
    #[getter]
    fn joints(&self) -> usize {
        self.ep.body().joints.len()
    }
    #[getter]
    fn substeps(&self) -> usize {
        self.ep.substeps()
    }
    #[getter]
    fn periods(&self) -> usize {
        self.ep.periods()
    }
    #[getter]
    fn timestep(&self) -> f64 {
        self.ep.timestep()
    }
    #[getter]
    fn torque_limit(&self) -> f64 {
        self.ep.limits().torque_limit
    }
    #[getter]
    fn observation_size(&self) -> usize {
        self.ep.body().modules.len() * MODULE_OBSERVATION + GLOBAL_OBSERVATION
    }
    #[getter]
    fn heading(&self) -> [f64; 2] {
        self.ep.heading()
    }
    #[getter]
    fn reference(&self) -> Option<[f64; 2]> {
        self.ep.reference()
    }
    #[getter]
    fn start(&self) -> [f64; 2] {
        self.ep.outcome().start
    }
    #[getter]
    fn failure(&self) -> Option<(&'static str, Vec<usize>)> {
        self.ep.failure().map(|f| (f.mode.name(), f.joints.clone()))
    }
    #[getter]
    fn action(&self) -> &'static str {
        match self.actuation {
            Actuation::Command => "command",
            Actuation::Torque => "torque",
        }
    }
    #[getter]
    fn done(&self) -> bool {
        self.ep.done()
    }
}

/// The compiled core of `modevo.ModevoPolicy`: modevo's controller, fed observations.
#[pyclass(name = "_ControllerPolicy", module = "modevo._modevo")]
struct PyControllerPolicy {
    policy: ControllerPolicy,
    modules: usize,
    readings: Vec<ModuleReading>,
    out: Vec<f64>,
}

#[pymethods]
impl PyControllerPolicy {
    /// The commands (float64 numpy array, substeps × joints) for the period that starts
    /// with `observation` (float64 bytes of an Env observation).
    fn act<'py>(&mut self, py: Python<'py>, observation: &[u8]) -> PyResult<Bound<'py, PyAny>> {
        let obs: Vec<f64> = observation
            .chunks_exact(8)
            .map(|b| f64::from_ne_bytes(b.try_into().expect("8 bytes")))
            .collect();
        let want = self.modules * MODULE_OBSERVATION + GLOBAL_OBSERVATION;
        if obs.len() != want {
            return Err(PyValueError::new_err(format!(
                "the observation has {} values; this robot's have {want}",
                obs.len()
            )));
        }
        for (m, r) in self.readings.iter_mut().enumerate() {
            let at = m * MODULE_OBSERVATION + SENSOR_SLOTS;
            *r = reading_from(&obs[at..at + RAW_READINGS]);
        }
        self.policy.act(&self.readings, &mut self.out);
        let j = self.out.len() / self.policy_rows();
        f64_array(py, &self.out, &[self.policy_rows(), j])
    }

    /// Back to the controller's initial state, for a new episode.
    fn reset(&mut self) {
        self.policy.reset();
    }
}

impl PyControllerPolicy {
    fn policy_rows(&self) -> usize {
        self.policy.substeps()
    }
}

// ---------------------------------------------------------------------------- Runs

/// One member of a run's population.
#[pyclass(name = "Individual", module = "modevo", frozen)]
struct PyIndividual {
    inner: Individual,
    /// The run's configuration (the evaluation's protocol and body).
    config: Arc<Config>,
}

#[pymethods]
impl PyIndividual {
    /// The individual's genome.
    #[getter]
    fn genome(&self) -> PyGenome {
        PyGenome {
            inner: self.inner.genome.clone(),
        }
    }

    /// Its evaluation (the one selection used).
    #[getter]
    fn evaluation(&self) -> PyEvaluation {
        let robot = Robot::develop(&self.inner.genome, &self.config.develop());
        PyEvaluation::new(
            self.inner.evaluation.clone(),
            &self.config.evaluation,
            "mujoco",
            &robot,
            None,
        )
    }

    fn __repr__(&self) -> String {
        format!(
            "Individual(dis={}, rem={})",
            self.inner.evaluation.dis, self.inner.evaluation.rem
        )
    }
}

fn summary_dict<'py>(py: Python<'py>, s: &GenerationSummary) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("generation", s.generation)?;
    d.set_item("evaluations", s.evaluations)?;
    d.set_item("hypervolume", s.hypervolume)?;
    d.set_item("front_size", s.front_size)?;
    d.set_item("best_dis", s.best_dis)?;
    d.set_item("best_dis_worst_progress", s.best_dis_worst_progress)?;
    d.set_item("best_dis_rem", s.best_dis_rem)?;
    d.set_item("best_rem", s.best_rem)?;
    d.set_item("best_rem_dis", s.best_rem_dis)?;
    d.set_item("best_rem_worst_progress", s.best_rem_worst_progress)?;
    d.set_item("median_dis", s.median_dis)?;
    d.set_item("median_rem", s.median_rem)?;
    d.set_item("wall_time_s", s.wall_time_s)?;
    d.set_item("runs_simulated", s.runs_simulated)?;
    d.set_item("runs_skipped", s.runs_skipped)?;
    Ok(d)
}

/// An evolutionary run bound to its folder, driven generation by generation. Its files
/// are those of `modevo run` / `modevo resume`: checkpointed after every generation,
/// bit-identical to a CLI run with the same config and seed.
#[pyclass(name = "Run", module = "modevo")]
struct PyRun {
    run: Run,
    threads: Option<usize>,
    /// The Python exception the objectives callable raised, if it did (re-raised as is).
    raised: Arc<std::sync::Mutex<Option<PyErr>>>,
}

/// The `[task]` section of objectives computed by a Python callable.
fn external_task(
    senses: Option<(String, String)>,
    names: Option<(String, String)>,
    invalid: Option<(f64, f64)>,
) -> modevo::task::TaskConfig {
    let mut params = toml::Table::new();
    if let Some((a, b)) = senses {
        params.insert(
            "senses".into(),
            toml::Value::Array(vec![a.into(), b.into()]),
        );
    }
    if let Some((a, b)) = names {
        params.insert("names".into(), toml::Value::Array(vec![a.into(), b.into()]));
    }
    if let Some((a, b)) = invalid {
        params.insert(
            "invalid".into(),
            toml::Value::Array(vec![a.into(), b.into()]),
        );
    }
    modevo::task::TaskConfig {
        kind: "external".into(),
        heading: None,
        params,
    }
}

/// A Python callable as a run's objectives: called with the generation's list of
/// Evaluations (trajectories included), returning one pair per robot (a list of pairs or
/// an (n, 2) array). Its exception is kept in `raised`.
fn external_objectives(
    f: Py<PyAny>,
    eval: EvalConfig,
    raised: Arc<std::sync::Mutex<Option<PyErr>>>,
) -> ExternalObjectives {
    Box::new(move |batch: &[Simulated]| {
        Python::with_gil(|py| -> PyResult<Vec<[f64; 2]>> {
            let evals: Vec<PyEvaluation> = batch
                .iter()
                .map(|s| {
                    PyEvaluation::new(
                        s.evaluation.clone(),
                        &eval,
                        "mujoco",
                        s.robot,
                        Some(s.runs.to_vec()),
                    )
                })
                .collect();
            let list = PyList::new(py, evals)?;
            let mut out = f.call1(py, (list,))?.into_bound(py);
            if out.hasattr("tolist")? {
                out = out.call_method0("tolist")?;
            }
            let rows: Vec<Vec<f64>> = out.extract().map_err(|_| {
                PyTypeError::new_err(
                    "objectives must return one pair of numbers per evaluation (a list of pairs or an (n, 2) array)",
                )
            })?;
            rows.into_iter()
                .enumerate()
                .map(|(k, r)| match r.as_slice() {
                    [a, b] => Ok([*a, *b]),
                    _ => Err(PyValueError::new_err(format!(
                        "objectives returned {} values for evaluation {k}; expected 2",
                        r.len()
                    ))),
                })
                .collect()
        })
        .map_err(|e| {
            let msg = Python::with_gil(|py| e.value(py).to_string());
            *raised.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
            msg
        })
    })
}

impl PyRun {
    /// The callable's own exception if it raised one, else the run's error.
    fn error(&self, e: modevo::experiment::RunError) -> PyErr {
        self.raised
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .take()
            .unwrap_or_else(|| run_error(e))
    }
}

#[pymethods]
impl PyRun {
    /// Creates run `index` of `config` in `dir` (which must not hold a run) and evaluates
    /// its random initial population (generation 0). `threads` overrides
    /// `experiment.threads`. With `objectives`, a callable, the run optimises what it
    /// returns instead of the config's task: once per generation it gets the list of
    /// Evaluations of the robots simulated (trajectories included) and returns one pair
    /// per robot; `senses` ("max"/"min" each; default ("max", "min")), `names` and
    /// `invalid` (the pair an invalid robot gets; default 0 for "max", 1e9 for "min")
    /// declare them. The run folder records `[task] kind = "external"`: `Run.open` needs
    /// the callable again.
    #[staticmethod]
    #[pyo3(signature = (config, dir, index = 0, threads = None, objectives = None, senses = None, names = None, invalid = None))]
    #[allow(clippy::too_many_arguments)]
    fn create(
        py: Python<'_>,
        config: &PyConfig,
        dir: PathBuf,
        index: usize,
        threads: Option<usize>,
        objectives: Option<Py<PyAny>>,
        senses: Option<(String, String)>,
        names: Option<(String, String)>,
        invalid: Option<(f64, f64)>,
    ) -> PyResult<Self> {
        let mut config = config.inner.clone();
        let raised = Arc::new(std::sync::Mutex::new(None));
        let external = match objectives {
            None => {
                if senses.is_some() || names.is_some() || invalid.is_some() {
                    return Err(PyValueError::new_err(
                        "senses, names and invalid describe objectives=: give the callable too",
                    ));
                }
                None
            }
            Some(f) => {
                if !config.task.is_paper() {
                    return Err(ConfigError::new_err(format!(
                        "objectives= replaces the config's task, but it names kind = {:?}: \
                         remove its [task] section",
                        config.task.kind
                    )));
                }
                config.task = external_task(senses, names, invalid);
                config
                    .validate("objectives=")
                    .map_err(|e| ConfigError::new_err(message(e)))?;
                Some(external_objectives(
                    f,
                    config.evaluation.clone(),
                    Arc::clone(&raised),
                ))
            }
        };
        let threads = threads.or(Some(config.experiment.threads));
        let pool = pool(threads)?;
        let result =
            py.allow_threads(|| pool.install(|| Run::create_with(&config, index, &dir, external)));
        match result {
            Ok(run) => Ok(PyRun {
                run,
                threads,
                raised,
            }),
            Err(e) => Err(raised
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .take()
                .unwrap_or_else(|| run_error(e))),
        }
    }

    /// Opens a run folder to continue it from its last checkpoint (`modevo resume`).
    #[staticmethod]
    #[pyo3(signature = (dir, threads = None, objectives = None))]
    fn open(dir: PathBuf, threads: Option<usize>, objectives: Option<Py<PyAny>>) -> PyResult<Self> {
        let raised = Arc::new(std::sync::Mutex::new(None));
        let external = match objectives {
            None => None,
            Some(f) => {
                let p = dir.join("config.toml");
                let c = Config::load(&p).map_err(|e| ConfigError::new_err(message(e)))?;
                Some(external_objectives(f, c.evaluation, Arc::clone(&raised)))
            }
        };
        let (run, warning) = Run::open_with(&dir, external).map_err(|e| {
            raised
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .take()
                .unwrap_or_else(|| run_error(e))
        })?;
        if let Some(w) = warning {
            Python::with_gil(|py| {
                let msg = std::ffi::CString::new(w).unwrap_or_default();
                PyErr::warn(
                    py,
                    &py.get_type::<pyo3::exceptions::PyUserWarning>(),
                    &msg,
                    1,
                )
            })?;
        }
        let threads = threads.or(Some(run.config.experiment.threads));
        Ok(PyRun {
            run,
            threads,
            raised,
        })
    }

    /// Runs `generations` more generations (fewer if the run ends first; None = to the
    /// end), checkpointing after each, with the GIL released. Returns the new rows of
    /// `generations.csv` as dicts. The final files are written when the run ends.
    #[pyo3(signature = (generations = Some(1)))]
    fn advance<'py>(
        &mut self,
        py: Python<'py>,
        generations: Option<usize>,
    ) -> PyResult<Vec<Bound<'py, PyDict>>> {
        if generations == Some(0) {
            return Ok(vec![]);
        }
        let pool = pool(self.threads)?;
        let stop = AtomicBool::new(false);
        let done = AtomicUsize::new(0);
        let mut rows = Vec::new();
        let run = &mut self.run;
        let status = py.allow_threads(|| {
            pool.install(|| {
                run.advance(&stop, |s| {
                    rows.push(s.clone());
                    let n = done.fetch_add(1, Ordering::SeqCst) + 1;
                    if generations.is_some_and(|g| n >= g) {
                        stop.store(true, Ordering::SeqCst);
                    }
                })
            })
        });
        status.map_err(|e| self.error(e))?;
        rows.iter().map(|s| summary_dict(py, s)).collect()
    }

    /// Runs to the last generation (`modevo resume`); returns the new rows.
    fn resume<'py>(&mut self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.advance(py, None)
    }

    /// Sets the run's last generation (extends a finished run), as `resume --generations`.
    fn set_generations(&mut self, generations: usize) -> PyResult<()> {
        self.run.set_generations(generations).map_err(run_error)
    }

    /// The run folder.
    #[getter]
    fn dir(&self) -> PathBuf {
        self.run.dir.clone()
    }

    /// The run's configuration.
    #[getter]
    fn config(&self) -> PyConfig {
        PyConfig {
            inner: self.run.config.clone(),
        }
    }

    /// The run's seed (derived from the master seed and the run index).
    #[getter]
    fn seed(&self) -> u64 {
        self.run.info.seed
    }

    /// Last completed generation (0 = the random initial population).
    #[getter]
    fn generation(&self) -> usize {
        self.run.checkpoint.generation
    }

    /// The generation the run stops after.
    #[getter]
    fn generations(&self) -> usize {
        self.run.config.experiment.generations
    }

    /// True once every generation is done.
    #[getter]
    fn finished(&self) -> bool {
        self.run.is_finished()
    }

    /// The current population (μ individuals), in the checkpoint's order.
    #[getter]
    fn population(&self) -> Vec<PyIndividual> {
        let config = Arc::new(self.run.config.clone());
        self.run
            .checkpoint
            .population
            .iter()
            .map(|i| PyIndividual {
                inner: i.clone(),
                config: Arc::clone(&config),
            })
            .collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "Run(dir={:?}, generation={}/{})",
            self.run.dir.display().to_string(),
            self.run.checkpoint.generation,
            self.run.config.experiment.generations
        )
    }
}

/// What `load_run` needs from a run folder, read and checked by the report's reader:
/// `info` (run.json), `config` (TOML text), `generations` (generations.csv as columns) and
/// `fronts` (every line of fronts.jsonl as columns, genomes as Genome objects).
#[pyfunction]
fn read_run<'py>(py: Python<'py>, dir: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let data = modevo::report::run_data::load_runs(std::slice::from_ref(&dir))
        .map_err(run_error)?
        .pop()
        .expect("one folder in, one run out");
    let out = PyDict::new(py);
    let info = PyDict::new(py);
    info.set_item("experiment", &data.info.experiment)?;
    info.set_item("run_index", data.info.run_index)?;
    info.set_item("seed", data.info.seed)?;
    info.set_item("modevo_version", &data.info.modevo_version)?;
    info.set_item("mujoco_version", &data.info.mujoco_version)?;
    info.set_item("started", &data.info.started)?;
    info.set_item("label", &data.label)?;
    out.set_item("info", info)?;
    out.set_item("config", data.config.to_toml())?;
    let rows: Vec<Bound<'py, PyDict>> = data
        .generations
        .iter()
        .map(|s| summary_dict(py, s))
        .collect::<PyResult<_>>()?;
    out.set_item("generations", rows)?;
    out.set_item("fronts", read_fronts(py, &dir)?)?;
    Ok(out)
}

/// The lines of `dir/fronts.jsonl` as dicts (genome as a Genome), read by the report's
/// reader.
fn read_fronts<'py>(py: Python<'py>, dir: &std::path::Path) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let lines = modevo::report::run_data::read_fronts(dir).map_err(run_error)?;
    lines
        .into_iter()
        .map(|(generation, r)| {
            let d = PyDict::new(py);
            d.set_item("generation", generation)?;
            d.set_item("index", r.index)?;
            d.set_item("dis", r.dis)?;
            d.set_item("rem", r.rem)?;
            d.set_item("worst_progress", r.worst_progress)?;
            d.set_item("stable", r.stable)?;
            d.set_item("genome", PyGenome { inner: r.genome })?;
            Ok(d)
        })
        .collect()
}

/// The run folders of an experiment folder (or the folder itself if it is a run), sorted.
#[pyfunction]
fn run_folders(dir: PathBuf) -> PyResult<Vec<PathBuf>> {
    modevo::report::run_data::run_folders(&[dir]).map_err(run_error)
}

/// Refuses what SciPy refuses: an empty sample or a NaN.
fn stats_sample(name: &str, x: &[f64]) -> PyResult<()> {
    if x.is_empty() {
        return Err(PyValueError::new_err(format!("`{name}` must not be empty")));
    }
    if x.iter().any(|v| v.is_nan()) {
        return Err(PyValueError::new_err(format!(
            "`{name}` must not contain NaNs"
        )));
    }
    Ok(())
}

/// The two-sided Mann–Whitney U test (modevo::stats, docs/statistics.md): `(u, p, method)`
/// with `u` the statistic of `x` and `method` "exact" or "asymptotic", as
/// `scipy.stats.mannwhitneyu(x, y)` with its defaults. ValueError for an empty sample or a
/// NaN.
#[pyfunction]
fn stats_mannwhitneyu(x: Vec<f64>, y: Vec<f64>) -> PyResult<(f64, f64, &'static str)> {
    stats_sample("x", &x)?;
    stats_sample("y", &y)?;
    let r = modevo::stats::mann_whitney_u(&x, &y);
    Ok((r.u, r.p, r.method.as_str()))
}

/// The Vargha–Delaney A12 effect size of `x` over `y`: P(X > Y) + ½ P(X = Y).
#[pyfunction]
fn stats_a12(x: Vec<f64>, y: Vec<f64>) -> PyResult<f64> {
    stats_sample("x", &x)?;
    stats_sample("y", &y)?;
    Ok(modevo::stats::a12(&x, &y))
}

/// "negligible", "small", "medium" or "large": Vargha & Delaney's magnitude of an A12
/// (|A − 0.5| from 0.06, 0.14, 0.21).
#[pyfunction]
fn stats_a12_magnitude(a: f64) -> &'static str {
    modevo::stats::a12_magnitude(a)
}

/// Holm–Bonferroni adjusted p-values, in the input order (NaN stays NaN, out of the
/// family).
#[pyfunction]
fn stats_holm(p: Vec<f64>) -> Vec<f64> {
    modevo::stats::holm(&p)
}

/// The median (mean of the two middle values for an even size; NaN if empty).
#[pyfunction]
fn stats_median(x: Vec<f64>) -> f64 {
    modevo::stats::median(&x)
}

/// A seeded percentile-bootstrap confidence interval `(low, high)` of the median of `x`.
#[pyfunction]
#[pyo3(signature = (x, level = 0.95, resamples = 10000, seed = 0))]
fn stats_bootstrap_median_ci(
    x: Vec<f64>,
    level: f64,
    resamples: usize,
    seed: u64,
) -> PyResult<(f64, f64)> {
    stats_sample("x", &x)?;
    if !(level > 0.0 && level < 1.0) {
        return Err(PyValueError::new_err("`level` must be in (0, 1)"));
    }
    if resamples == 0 {
        return Err(PyValueError::new_err("`resamples` must be positive"));
    }
    Ok(modevo::stats::bootstrap_median_ci(
        &x, level, resamples, seed,
    ))
}

#[pymodule]
fn _modevo(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ModevoError", py.get_type::<ModevoError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("GenomeError", py.get_type::<GenomeError>())?;
    m.add("RunError", py.get_type::<RunError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("MUJOCO_VERSION", modevo::mujoco::version_string())?;
    m.add("UNSTABLE_REM", UNSTABLE_REM)?;
    m.add_class::<config::PyConfig>()?;
    m.add_class::<genome::PyGenome>()?;
    m.add_class::<body::PyBody>()?;
    m.add_class::<PyFailure>()?;
    m.add_class::<PyEvaluation>()?;
    m.add_class::<PyIndividual>()?;
    m.add_class::<PyRun>()?;
    m.add_class::<PyEnvCore>()?;
    m.add_class::<PyControllerPolicy>()?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(evaluation_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(export, m)?)?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(read_run, m)?)?;
    m.add_function(wrap_pyfunction!(run_folders, m)?)?;
    m.add_function(wrap_pyfunction!(genome::_genome_from_json, m)?)?;
    m.add_function(wrap_pyfunction!(config::_config_from_json, m)?)?;
    m.add_function(wrap_pyfunction!(_evaluation_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(common::_json_default, m)?)?;
    m.add_function(wrap_pyfunction!(stats_mannwhitneyu, m)?)?;
    m.add_function(wrap_pyfunction!(stats_a12, m)?)?;
    m.add_function(wrap_pyfunction!(stats_a12_magnitude, m)?)?;
    m.add_function(wrap_pyfunction!(stats_holm, m)?)?;
    m.add_function(wrap_pyfunction!(stats_median, m)?)?;
    m.add_function(wrap_pyfunction!(stats_bootstrap_median_ci, m)?)?;
    Ok(())
}
