//! `modevo._modevo`: the compiled core of the Python package (docs/python.md).
//!
//! A thin layer: every class wraps a type of the `modevo` crate, every function calls the
//! code the CLI calls, so results are the CLI's bit for bit. Errors become Python
//! exceptions carrying the CLI's one-line message (`error: …` without the prefix).
//! Long work (evaluation, generations) runs with the GIL released, on a rayon pool.

use modevo::config::Config;
use modevo::eval::{evaluate_with, Evaluation, FailureOutcome, Replicate, Robot, Trajectory};
use modevo::experiment::{GenerationSummary, Individual, Run};
use modevo::genome::{crossover, graft, Genome};
use modevo::phenotype::{develop, Phenotype};
use modevo::sim::mujoco::MujocoBackend;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

create_exception!(
    modevo,
    ModevoError,
    PyException,
    "Base class of modevo's errors; the message is the CLI's, without its `error: ` prefix."
);
create_exception!(
    modevo,
    ConfigError,
    ModevoError,
    "A config file or dict that cannot be read or is invalid (names the file, key and reason)."
);
create_exception!(
    modevo,
    GenomeError,
    ModevoError,
    "A genome that cannot be read or is invalid."
);
create_exception!(
    modevo,
    RunError,
    ModevoError,
    "A run or experiment folder that cannot be created, read or continued."
);

/// The CLI's message for an error: the whole cause chain on one line, each cause once,
/// long echoes of the input cut.
fn message(e: impl Into<anyhow::Error>) -> String {
    modevo::cli::error_message(&e.into())
}

fn config_error(e: impl Into<anyhow::Error>) -> PyErr {
    ConfigError::new_err(message(e))
}

fn genome_error(e: impl Into<anyhow::Error>) -> PyErr {
    GenomeError::new_err(message(e))
}

fn run_error(e: impl Into<anyhow::Error>) -> PyErr {
    RunError::new_err(message(e))
}

/// A rayon pool of `threads` workers (0 or None = one per core).
fn pool(threads: Option<usize>) -> PyResult<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| ModevoError::new_err(format!("cannot start worker threads: {e}")))
}

/// A JSON text as Python objects (dicts, lists, floats: floats round-trip exactly).
fn json_to_py<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

fn py_to_json(py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<String> {
    py.import("json")?
        .call_method1("dumps", (value,))?
        .extract::<String>()
}

// ----------------------------------------------------------------------------- Config

/// An experiment configuration: the TOML file of `configs/`, validated as the CLI does.
#[pyclass(name = "Config", module = "modevo", frozen)]
#[derive(Clone)]
struct PyConfig {
    inner: Config,
}

#[pymethods]
impl PyConfig {
    /// The paper's settings (every key's default; docs/config.md).
    #[new]
    fn new() -> Self {
        PyConfig {
            inner: Config::default(),
        }
    }

    /// The paper's settings (every key's default; docs/config.md).
    #[staticmethod]
    fn default() -> Self {
        Self::new()
    }

    /// Reads and validates a config file; raises ConfigError naming the file, key and reason.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Config::load(&path)
            .map(|inner| PyConfig { inner })
            .map_err(config_error)
    }

    /// Parses and validates TOML text; `label` names it in errors.
    #[staticmethod]
    #[pyo3(signature = (text, label = "<string>"))]
    fn from_toml(text: &str, label: &str) -> PyResult<Self> {
        Config::from_toml(text, label)
            .map(|inner| PyConfig { inner })
            .map_err(config_error)
    }

    /// The resolved configuration as TOML (every key, defaults included).
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// The configuration as nested dicts, one per section.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.inner).expect("a Config always serialises");
        json_to_py(py, &text)
    }

    /// A configuration from nested dicts (sections → keys; missing keys take defaults),
    /// validated like a file; `label` names it in errors.
    #[staticmethod]
    #[pyo3(signature = (sections, label = "<dict>"))]
    fn from_dict(py: Python<'_>, sections: &Bound<'_, PyAny>, label: &str) -> PyResult<Self> {
        // Config's serde rules (unknown keys refused, defaults filled) and its validation.
        let text = py_to_json(py, sections)?;
        let config: Config = serde_json::from_str(&text)
            .map_err(|e| ConfigError::new_err(format!("{label}: {e}")))?;
        config.validate(label).map_err(config_error)?;
        Ok(PyConfig { inner: config })
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        let e = &self.inner.experiment;
        format!(
            "Config(name={:?}, population={}, generations={}, runs={}, seed={})",
            e.name, e.population, e.generations, e.runs, e.seed
        )
    }
}

/// The given config, or the paper's.
fn config_or_default(config: Option<&PyConfig>) -> Config {
    config.map(|c| c.inner.clone()).unwrap_or_default()
}

// ----------------------------------------------------------------------------- Genome

/// A Sims-style directed-graph genome: the body and the controllers of one robot.
#[pyclass(name = "Genome", module = "modevo", frozen)]
#[derive(Clone)]
struct PyGenome {
    inner: Genome,
}

#[pymethods]
impl PyGenome {
    /// A random genome (the config's `[genome]` bounds; default: the paper's). The same
    /// seed gives `modevo random --seed SEED`'s first genome.
    #[staticmethod]
    #[pyo3(signature = (seed, config = None))]
    fn random(seed: u64, config: Option<&PyConfig>) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        PyGenome {
            inner: Genome::random(&mut rng, &config_or_default(config).genome),
        }
    }

    /// `count` random genomes: the same as `modevo random --seed SEED --count COUNT`.
    #[staticmethod]
    #[pyo3(signature = (count, seed, config = None))]
    fn random_many(count: usize, seed: u64, config: Option<&PyConfig>) -> Vec<Self> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let params = config_or_default(config).genome;
        (0..count)
            .map(|_| PyGenome {
                inner: Genome::random(&mut rng, &params),
            })
            .collect()
    }

    /// Parses and validates a genome from JSON text (the format of `genome.json`).
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Genome::from_json_str(text)
            .map(|inner| PyGenome { inner })
            .map_err(genome_error)
    }

    /// Reads and validates a genome file.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Genome::load(&path)
            .map(|inner| PyGenome { inner })
            .map_err(genome_error)
    }

    /// The genome as JSON text (the format of `genome.json`; floats round-trip exactly).
    fn to_json(&self) -> String {
        self.inner.to_json_pretty()
    }

    /// Writes the genome to a file.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.inner.save(&path).map_err(genome_error)
    }

    /// A mutated copy (the config's `[genome]` mutation settings), seeded.
    #[pyo3(signature = (seed, config = None))]
    fn mutate(&self, seed: u64, config: Option<&PyConfig>) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        PyGenome {
            inner: self
                .inner
                .mutated(&mut rng, &config_or_default(config).genome),
        }
    }

    /// Sims crossover with `other`, seeded: two children.
    fn crossover(&self, other: &PyGenome, seed: u64) -> (Self, Self) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (a, b) = crossover(&self.inner, &other.inner, &mut rng);
        (PyGenome { inner: a }, PyGenome { inner: b })
    }

    /// Grafting: a copy of this genome with a part of `other` grafted on, seeded.
    #[pyo3(signature = (other, seed, config = None))]
    fn graft(&self, other: &PyGenome, seed: u64, config: Option<&PyConfig>) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        PyGenome {
            inner: graft(
                &self.inner,
                &other.inner,
                &mut rng,
                &config_or_default(config).genome,
            ),
        }
    }

    /// The developed robot's body (the config's `[development]`; default: the paper's).
    #[pyo3(signature = (config = None))]
    fn develop(&self, config: Option<&PyConfig>) -> PyBody {
        PyBody {
            inner: develop(&self.inner, &config_or_default(config).develop()),
        }
    }

    /// The robot as MJCF text, the `robot.xml` of `modevo export`.
    #[pyo3(signature = (config = None, name = "robot"))]
    fn to_mjcf(&self, config: Option<&PyConfig>, name: &str) -> PyResult<String> {
        let config = config_or_default(config);
        let body = develop(&self.inner, &config.develop());
        modevo::mjcf::to_mjcf(&body, &config.physics, name).map_err(genome_error)
    }

    /// Number of nodes of the graph.
    #[getter]
    fn nodes(&self) -> usize {
        self.inner.nodes.len()
    }

    /// Number of edges of the graph.
    #[getter]
    fn edges(&self) -> usize {
        self.inner.edges.len()
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        format!(
            "Genome(nodes={}, edges={})",
            self.inner.nodes.len(),
            self.inner.edges.len()
        )
    }
}

/// A developed robot: cuboid modules joined by hinges.
#[pyclass(name = "Body", module = "modevo", frozen)]
struct PyBody {
    inner: Phenotype,
}

#[pymethods]
impl PyBody {
    /// Number of modules (cuboids).
    #[getter]
    fn modules(&self) -> usize {
        self.inner.modules.len()
    }

    /// Number of hinge joints (modules − 1).
    #[getter]
    fn joints(&self) -> usize {
        self.inner.joints.len()
    }

    /// Total mass (kg).
    #[getter]
    fn mass(&self) -> f64 {
        self.inner.total_mass()
    }

    /// Children not grown because they would have overlapped a module.
    #[getter]
    fn pruned_overlap(&self) -> usize {
        self.inner.pruned_overlap
    }

    /// Children not grown because `development.max_modules` was reached.
    #[getter]
    fn pruned_max_modules(&self) -> usize {
        self.inner.pruned_max_modules
    }

    /// Half sizes (m) of the modules, root first.
    #[getter]
    fn half_sizes(&self) -> Vec<[f64; 3]> {
        self.inner
            .modules
            .iter()
            .map(|m| [m.half_size.x, m.half_size.y, m.half_size.z])
            .collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "Body(modules={}, joints={}, mass={:.4})",
            self.inner.modules.len(),
            self.inner.joints.len(),
            self.inner.total_mass()
        )
    }
}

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
    trajectories: Option<Vec<Trajectory>>,
}

fn trajectory_array<'py>(py: Python<'py>, t: &Trajectory) -> PyResult<Bound<'py, PyAny>> {
    let bytes: Vec<u8> = t
        .iter()
        .flat_map(|s| s.iter().flat_map(|x| x.to_ne_bytes()))
        .collect();
    py.import("numpy")?
        .call_method1("frombuffer", (PyBytes::new(py, &bytes), "float64"))?
        .call_method1("reshape", ((t.len(), 4),))
}

#[pymethods]
impl PyEvaluation {
    /// Distance travelled by the intact robot (m): the first objective (maximised).
    #[getter]
    fn dis(&self) -> f64 {
        self.inner.dis
    }

    /// Worst remaining distance to the target 1 m ahead over the failures (m): the second
    /// objective (minimised; ×1.5 when dis < 0.20 m).
    #[getter]
    fn rem(&self) -> f64 {
        self.inner.rem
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

    /// Centre of mass (x, y) after the settle: the start.
    #[getter]
    fn start(&self) -> [f64; 2] {
        self.inner.start
    }

    /// Centre of mass (x, y) at the end of the intact run.
    #[getter]
    fn intact_final(&self) -> [f64; 2] {
        self.inner.intact_final
    }

    /// Unit direction of the intact run.
    #[getter]
    fn direction(&self) -> [f64; 2] {
        self.inner.direction
    }

    /// The target, 1 m ahead of the start along `direction`.
    #[getter]
    fn target(&self) -> [f64; 2] {
        self.inner.target
    }

    /// Smallest forward progress over the failures (dis if there are none).
    #[getter]
    fn worst_progress(&self) -> f64 {
        self.inner.worst_progress()
    }

    /// One outcome per failure run, in joint order.
    #[getter]
    fn failures(&self) -> Vec<PyFailure> {
        self.inner
            .failures
            .iter()
            .map(|f| PyFailure { inner: f.clone() })
            .collect()
    }

    /// With `evaluation.replicates` > 1: each replicate's dis, rem, worst progress and
    /// stability (0 = nominal), as dicts; empty otherwise.
    #[getter]
    fn replicates<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .replicates
            .iter()
            .map(|r: &Replicate| {
                let d = PyDict::new(py);
                d.set_item("dis", r.dis)?;
                d.set_item("rem", r.rem)?;
                d.set_item("worst_progress", r.worst_progress)?;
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

    /// With `evaluate(..., trajectory=True)`: the centre-of-mass path of every run as
    /// numpy arrays of shape (samples, 4) — columns t, x, y, z — intact first, then one per
    /// failure in the order of `failures`. None otherwise.
    #[getter]
    fn trajectories<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyList>>> {
        let Some(ts) = &self.trajectories else {
            return Ok(None);
        };
        let arrays = ts
            .iter()
            .map(|t| trajectory_array(py, t))
            .collect::<PyResult<Vec<_>>>()?;
        Ok(Some(PyList::new(py, arrays)?))
    }

    /// Everything above (but the trajectories) as a dict, the fields of `evaluation` in
    /// `final_population.json`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.inner).expect("an Evaluation serialises");
        json_to_py(py, &text)
    }

    fn __repr__(&self) -> String {
        format!(
            "Evaluation(dis={}, rem={}, stable={}, failures={})",
            self.inner.dis,
            self.inner.rem,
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

/// Evaluates genomes as `modevo eval` does: settle, intact run, every single-joint
/// failure (the config's `[evaluation]`; default: the paper's protocol), in parallel on
/// `threads` workers (None or 0 = one per core) with the GIL released. Results are the
/// same for any thread count. Returns one Evaluation per genome, in order.
#[pyfunction]
#[pyo3(signature = (genomes, config = None, threads = None, trajectory = false, engine = "mujoco"))]
fn evaluate(
    py: Python<'_>,
    genomes: &Bound<'_, PyAny>,
    config: Option<&PyConfig>,
    threads: Option<usize>,
    trajectory: bool,
    engine: &str,
) -> PyResult<Vec<PyEvaluation>> {
    let config = config_or_default(config);
    let genomes = genome_list(genomes)?;
    let pool = pool(threads)?;
    let protocol = config.protocol();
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
    let results = py.allow_threads(|| {
        pool.install(|| {
            let robots: Vec<Robot> = genomes.iter().map(|g| Robot::develop(g, &dev)).collect();
            if rapier {
                evaluate_with(
                    &modevo::sim::rapier::RapierBackend::default(),
                    &robots,
                    &protocol,
                    trajectory,
                )
            } else {
                evaluate_with(&MujocoBackend, &robots, &protocol, trajectory)
            }
        })
    });
    Ok(results
        .into_iter()
        .map(|(inner, t)| PyEvaluation {
            inner,
            trajectories: trajectory.then_some(t),
        })
        .collect())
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

// ---------------------------------------------------------------------------- Runs

/// One member of a run's population.
#[pyclass(name = "Individual", module = "modevo", frozen)]
struct PyIndividual {
    inner: Individual,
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
        PyEvaluation {
            inner: self.inner.evaluation.clone(),
            trajectories: None,
        }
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
}

#[pymethods]
impl PyRun {
    /// Creates run `index` of `config` in `dir` (which must not hold a run) and evaluates
    /// its random initial population (generation 0). `threads` overrides
    /// `experiment.threads`.
    #[staticmethod]
    #[pyo3(signature = (config, dir, index = 0, threads = None))]
    fn create(
        py: Python<'_>,
        config: &PyConfig,
        dir: PathBuf,
        index: usize,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        let config = config.inner.clone();
        let threads = threads.or(Some(config.experiment.threads));
        let pool = pool(threads)?;
        let run = py
            .allow_threads(|| pool.install(|| Run::create(&config, index, &dir)))
            .map_err(run_error)?;
        Ok(PyRun { run, threads })
    }

    /// Opens a run folder to continue it from its last checkpoint (`modevo resume`).
    #[staticmethod]
    #[pyo3(signature = (dir, threads = None))]
    fn open(dir: PathBuf, threads: Option<usize>) -> PyResult<Self> {
        let (run, warning) = Run::open(&dir).map_err(run_error)?;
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
        Ok(PyRun { run, threads })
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
        status.map_err(run_error)?;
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
        self.run
            .checkpoint
            .population
            .iter()
            .map(|i| PyIndividual { inner: i.clone() })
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

#[pymodule]
fn _modevo(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ModevoError", py.get_type::<ModevoError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("GenomeError", py.get_type::<GenomeError>())?;
    m.add("RunError", py.get_type::<RunError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("MUJOCO_VERSION", modevo::mujoco::version_string())?;
    m.add_class::<PyConfig>()?;
    m.add_class::<PyGenome>()?;
    m.add_class::<PyBody>()?;
    m.add_class::<PyFailure>()?;
    m.add_class::<PyEvaluation>()?;
    m.add_class::<PyIndividual>()?;
    m.add_class::<PyRun>()?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(export, m)?)?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(read_run, m)?)?;
    m.add_function(wrap_pyfunction!(run_folders, m)?)?;
    Ok(())
}
