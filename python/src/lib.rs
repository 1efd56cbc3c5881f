//! `modevo._modevo`: the compiled core of the Python package (docs/python.md).
//!
//! A thin layer: every class wraps a type of the `modevo` crate, every function calls the
//! code the CLI calls, so results are the CLI's bit for bit. Errors become Python
//! exceptions carrying the CLI's one-line message (`error: …` without the prefix).
//! Long work (evaluation, generations) runs with the GIL released, on a rayon pool.

use modevo::config::Config;
use modevo::eval::{
    damage::{joints_label, median},
    evaluate_with_runs, Aggregate, EvalConfig, Evaluation, Failure, FailureMode, FailureOutcome,
    Replicate, Robot, RunKind, RunPath, Trajectory, UNSTABLE_REM,
};
use modevo::experiment::{GenerationSummary, Individual, Run};
use modevo::genome::{crossover, graft, Genome};
use modevo::phenotype::{develop, Phenotype};
use modevo::sim::mujoco::MujocoBackend;
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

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

/// Python objects (dicts, lists, numbers, strings; numpy scalars and arrays too) as JSON
/// text; NaN and infinities are refused (ValueError), as JSON has none.
fn py_to_json(py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<String> {
    let kwargs = PyDict::new(py);
    kwargs.set_item("default", wrap_pyfunction!(_json_default, py)?)?;
    kwargs.set_item("allow_nan", false)?;
    py.import("json")?
        .call_method("dumps", (value,), Some(&kwargs))?
        .extract::<String>()
}

/// `json.dumps`'s fallback: a numpy scalar as its Python value (`np.int64(3)` → 3,
/// `np.float32(0.5)` → 0.5, `np.bool_(True)` → True), a numpy array as a list.
#[pyfunction]
fn _json_default<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let py = obj.py();
    if let Ok(np) = py.import("numpy") {
        if obj.is_instance(&np.getattr("generic")?)? {
            return obj.call_method0("item");
        }
        if obj.is_instance(&np.getattr("ndarray")?)? {
            return obj.call_method0("tolist");
        }
    }
    Err(PyTypeError::new_err(format!(
        "{} is not a number, string, bool, list or dict",
        obj.get_type().name()?
    )))
}

/// `config` with `overrides` applied: each key a dotted path into the config's sections
/// (`"evaluation.duration"`; `evaluation__duration` as a keyword), each value what that
/// key takes in the file (numbers, numpy scalars, strings, lists). The result is checked
/// as a file is: unknown keys and bad values raise ConfigError naming `label`, the
/// overrides and the key.
fn with_overrides(
    py: Python<'_>,
    config: Config,
    overrides: Option<&Bound<'_, PyDict>>,
    label: &str,
) -> PyResult<Config> {
    let Some(overrides) = overrides.filter(|o| !o.is_empty()) else {
        return Ok(config);
    };
    let mut tree = serde_json::to_value(&config).expect("a Config always serialises");
    let mut names = Vec::new();
    for (key, value) in overrides.iter() {
        let key: String = key.extract()?;
        let path: Vec<&str> = if key.contains('.') {
            key.split('.').collect()
        } else {
            key.split("__").collect()
        };
        if path.len() < 2 || path.iter().any(|p| p.is_empty()) {
            return Err(ConfigError::new_err(format!(
                "{label}: override {key:?}: name a key by its section, as \"evaluation.duration\" (or evaluation__duration)"
            )));
        }
        let value: Value = serde_json::from_str(&py_to_json(py, &value)?)
            .map_err(|e| ConfigError::new_err(format!("{label}: override {key:?}: {e}")))?;
        let (last, sections) = path.split_last().expect("two parts at least");
        let mut node = &mut tree;
        for (depth, part) in sections.iter().enumerate() {
            node = match node.get_mut(*part) {
                Some(n) if n.is_object() => n,
                _ => {
                    return Err(ConfigError::new_err(format!(
                        "{label}: override {key:?}: there is no section [{}]",
                        path[..=depth].join(".")
                    )))
                }
            };
        }
        node.as_object_mut()
            .expect("checked above")
            .insert((*last).to_string(), value);
        names.push(key);
    }
    let label = format!("{label} with overrides {}", names.join(", "));
    let config: Config =
        serde_json::from_value(tree).map_err(|e| ConfigError::new_err(format!("{label}: {e}")))?;
    config.validate(&label).map_err(config_error)?;
    Ok(config)
}

/// A function of this module (the constructors `__reduce__` hands to pickle).
fn module_function<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("modevo._modevo")?.getattr(name)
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
    /// The paper's settings (every key's default; docs/config.md), with keyword overrides
    /// (`Config(**{"evaluation.duration": 2.0})`, `Config(evaluation__duration=2.0)`).
    #[new]
    #[pyo3(signature = (**overrides))]
    fn new(py: Python<'_>, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let inner = with_overrides(py, Config::default(), overrides, "the default config")?;
        Ok(PyConfig { inner })
    }

    /// The paper's settings (every key's default; docs/config.md).
    #[staticmethod]
    fn default() -> Self {
        PyConfig {
            inner: Config::default(),
        }
    }

    /// Reads and validates a config file, then applies keyword overrides
    /// (`Config.load(path, **{"evaluation.duration": 2.0})`, see `replace`); raises
    /// ConfigError naming the file, key and reason.
    #[staticmethod]
    #[pyo3(signature = (path, **overrides))]
    fn load(
        py: Python<'_>,
        path: PathBuf,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let inner = Config::load(&path).map_err(config_error)?;
        let inner = with_overrides(py, inner, overrides, &path.display().to_string())?;
        Ok(PyConfig { inner })
    }

    /// A copy with some keys changed, each named by its section: `c.replace(**{
    /// "evaluation.duration": 2.0, "experiment.seed": np.int64(3)})` or
    /// `c.replace(evaluation__duration=2.0)`. Values are what the key takes in the file
    /// (numpy scalars accepted); the result is validated as a file is (ConfigError).
    #[pyo3(signature = (**overrides))]
    fn replace(&self, py: Python<'_>, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let inner = with_overrides(py, self.inner.clone(), overrides, "the config")?;
        Ok(PyConfig { inner })
    }

    /// Pickle and copy: the exact JSON form (every key, floats bit for bit).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let text = serde_json::to_string(&self.inner).expect("a Config always serialises");
        Ok((module_function(py, "_config_from_json")?, (text,)))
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

    /// Pickle and copy: the exact `genome.json` form (floats bit for bit).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        Ok((module_function(py, "_genome_from_json")?, (self.to_json(),)))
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

/// JSON null for NaN (JSON has no NaN).
fn num(x: f64) -> Value {
    if x.is_nan() {
        Value::Null
    } else {
        json!(x)
    }
}

/// True when the robot was settled, so that `start` is where it came to rest: always for
/// a valid robot; for an invalid one, when a run (not the drop and settle) blew up or the
/// toppling guard caught it (its note names the run or says "toppled", possibly after
/// "replicate k: "), as `modevo::eval::runs_of` tells them apart.
fn settled(e: &Evaluation) -> bool {
    let Some(note) = e.note.as_deref().filter(|_| !e.stable) else {
        return true;
    };
    let note = match note.strip_prefix("replicate ") {
        Some(rest) => rest.split_once(": ").map_or(note, |(_, why)| why),
        None => note,
    };
    ["Intact", "Damaged", "toppled"]
        .iter()
        .any(|k| note.starts_with(k))
}

/// (max − min) / |median| of a sample: the relative spread of `eval --json`.
fn spread(v: &[f64]) -> f64 {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (hi - lo) / median(v.to_vec()).abs()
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

    /// `modevo eval --json`'s object (format 2, src/cli/robot.rs), `replicates` and
    /// `spread` included when there are replicates, with null for every placeholder of an
    /// invalid robot (docs/python.md, "Invalid robots").
    fn cli_json(&self) -> Value {
        let e = &self.inner;
        let valid = e.stable;
        let pos = |ok: bool, p: [f64; 2]| if ok { json!(p) } else { Value::Null };
        let reps = self.eval.replicates.max(1);
        let invalid = e.replicates.iter().position(|r| !r.stable);
        let aggregate = (reps > 1).then(|| {
            json!({
                "how": match self.eval.aggregate {
                    Aggregate::Median => "median",
                    Aggregate::Worst => "worst",
                },
                "replicates": reps,
                "fields": ["dis", "rem", "stable", "note"],
                "invalid_replicate": invalid,
            })
        });
        let (dis, rem, worst_progress, stable) = match e.replicates.first() {
            Some(r) => (r.dis, r.rem, r.worst_progress, r.stable),
            None => (e.dis, e.rem, e.worst_failure_progress(), e.stable),
        };
        let failures: Vec<Value> = e
            .failures
            .iter()
            .map(|f| {
                let joints = if f.joints.is_empty() {
                    vec![f.joint]
                } else {
                    f.joints.clone()
                };
                let joint = match joints.as_slice() {
                    [j] => json!(j),
                    js => json!(joints_label(js)),
                };
                json!({
                    "mode": f.mode.name(), "joints": joints, "joint": joint,
                    "final": f.final_xy, "rem": f.rem, "progress": f.progress,
                })
            })
            .collect();
        let mut v = json!({
            "format": 2,
            "engine": self.engine,
            "dis": num(or_nan(valid, e.dis)),
            "rem": num(or_nan(valid, e.rem)),
            "stable": e.stable,
            "note": e.note,
            "start": pos(settled(e), e.start),
            "intact_final": pos(valid, e.intact_final),
            "direction": pos(valid, e.direction),
            "target": pos(valid, e.target),
            "modules": self.modules,
            "joints": self.joints,
            "failures": failures,
            "aggregate": aggregate,
            "nominal": {
                "dis": num(or_nan(stable, dis)),
                "rem": num(or_nan(stable, rem)),
                "worst_progress": num(or_nan(stable, worst_progress)),
                "stable": stable,
                "fields": ["start", "intact_final", "direction", "target", "failures"],
            },
            "wall_time_s": e.wall_time_s,
        });
        if !e.replicates.is_empty() {
            v["replicates"] = e
                .replicates
                .iter()
                .map(|r| {
                    json!({
                        "dis": num(or_nan(r.stable, r.dis)),
                        "rem": num(or_nan(r.stable, r.rem)),
                        "worst_progress": num(or_nan(r.stable, r.worst_progress)),
                        "stable": r.stable,
                    })
                })
                .collect();
            let col = |f: fn(&Replicate) -> f64| -> Value {
                let v: Vec<f64> = e.replicates.iter().map(f).collect();
                num(or_nan(invalid.is_none(), spread(&v)))
            };
            v["spread"] = json!({
                "dis": col(|r| r.dis),
                "rem": col(|r| r.rem),
                "worst_progress": col(|r| r.worst_progress),
            });
        }
        v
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

/// A Genome from its pickled form (`Genome.__reduce__`: its JSON).
#[pyfunction]
fn _genome_from_json(text: &str) -> PyResult<PyGenome> {
    PyGenome::from_json(text)
}

/// A Config from its pickled form (`Config.__reduce__`: its JSON).
#[pyfunction]
fn _config_from_json(text: &str) -> PyResult<PyConfig> {
    let config: Config = serde_json::from_str(text)
        .map_err(|e| ConfigError::new_err(format!("a pickled Config: {e}")))?;
    config.validate("a pickled Config").map_err(config_error)?;
    Ok(PyConfig { inner: config })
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
        settled(&self.inner).then_some(self.inner.start)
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
#[pyfunction]
#[pyo3(signature = (genomes, config = None, threads = None, trajectory = false, engine = "mujoco", progress = None))]
fn evaluate(
    py: Python<'_>,
    genomes: &Bound<'_, PyAny>,
    config: Option<&PyConfig>,
    threads: Option<usize>,
    trajectory: bool,
    engine: &str,
    progress: Option<Bound<'_, PyAny>>,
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
    Ok(out)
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
    m.add_function(wrap_pyfunction!(_genome_from_json, m)?)?;
    m.add_function(wrap_pyfunction!(_config_from_json, m)?)?;
    m.add_function(wrap_pyfunction!(_evaluation_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(_json_default, m)?)?;
    Ok(())
}
