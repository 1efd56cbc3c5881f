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
mod evaluate;
mod evaluation;
mod export;
mod failures;
mod genome;

use common::{f64_array, pool};
use config::{config_or_default, PyConfig};
use errors::{message, run_error, ConfigError, GenomeError, ModevoError, RunError};
use evaluation::PyEvaluation;
use failures::{failure_mode, joint_list};
use genome::PyGenome;
use modevo::config::Config;
use modevo::control::ModuleReading;
use modevo::eval::episode::{reading_from, GLOBAL_OBSERVATION, MODULE_OBSERVATION, RAW_READINGS};
use modevo::eval::{
    Actuation, ControllerPolicy, Episode, EpisodeError, EvalConfig, Failure, Robot, UNSTABLE_REM,
};
use modevo::experiment::{ExternalObjectives, GenerationSummary, Individual, Run, Simulated};
use modevo::genome::SENSOR_SLOTS;
use modevo::sim::mujoco::MujocoBackend;
use modevo::sim::World;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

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
    m.add_class::<evaluation::PyFailure>()?;
    m.add_class::<evaluation::PyEvaluation>()?;
    m.add_class::<PyIndividual>()?;
    m.add_class::<PyRun>()?;
    m.add_class::<PyEnvCore>()?;
    m.add_class::<PyControllerPolicy>()?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(evaluation::evaluation_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(export::export, m)?)?;
    m.add_function(wrap_pyfunction!(export::render, m)?)?;
    m.add_function(wrap_pyfunction!(read_run, m)?)?;
    m.add_function(wrap_pyfunction!(run_folders, m)?)?;
    m.add_function(wrap_pyfunction!(genome::_genome_from_json, m)?)?;
    m.add_function(wrap_pyfunction!(config::_config_from_json, m)?)?;
    m.add_function(wrap_pyfunction!(evaluation::_evaluation_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(common::_json_default, m)?)?;
    m.add_function(wrap_pyfunction!(stats_mannwhitneyu, m)?)?;
    m.add_function(wrap_pyfunction!(stats_a12, m)?)?;
    m.add_function(wrap_pyfunction!(stats_a12_magnitude, m)?)?;
    m.add_function(wrap_pyfunction!(stats_holm, m)?)?;
    m.add_function(wrap_pyfunction!(stats_median, m)?)?;
    m.add_function(wrap_pyfunction!(stats_bootstrap_median_ci, m)?)?;
    Ok(())
}
