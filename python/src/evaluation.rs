//! `Evaluation` and `Failure`: one robot's evaluation and its failure runs, their pickled
//! form, and `evaluation_arrays`.

use crate::common::{f64_array, float_repr, json_to_py, module_function, np_array};
use crate::errors::ModevoError;
use modevo_evolve::eval::json::{evaluation_json, Placeholders, Size};
use modevo_evolve::eval::{
    EvalConfig, Evaluation, Failure, FailureMode, FailureOutcome, Replicate, Robot, RunKind,
    RunPath, Trajectory,
};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use serde_json::{json, Value};

/// The outcome of one single-joint failure run.
#[pyclass(name = "Failure", module = "modevo", frozen)]
pub(crate) struct PyFailure {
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

    /// Pickle and copy: its exact JSON (floats bit for bit).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        Ok((module_function(py, "_failure_from_json")?, (self.json(),)))
    }

    /// Equal when every field is, floats bit for bit.
    fn __eq__(&self, other: &Self) -> bool {
        self.json() == other.json()
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "Failure(joint={}, joints={:?}, mode='{}', rem={}, progress={})",
            self.inner.joint,
            self.inner.joints,
            self.inner.mode.name(),
            float_repr(py, self.inner.rem)?,
            float_repr(py, self.inner.progress)?
        ))
    }
}

impl PyFailure {
    fn json(&self) -> String {
        serde_json::to_string(&self.inner).expect("a failure outcome serialises")
    }
}

/// A Failure from its pickled form (`Failure.__reduce__`: its JSON).
#[pyfunction]
pub(crate) fn _failure_from_json(text: &str) -> PyResult<PyFailure> {
    serde_json::from_str(text)
        .map(|inner| PyFailure { inner })
        .map_err(|e| ModevoError::new_err(format!("a pickled Failure: {e}")))
}

/// The evaluation of one robot: intact run and every single-joint failure.
#[pyclass(name = "Evaluation", module = "modevo", frozen)]
pub(crate) struct PyEvaluation {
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
    pub(crate) fn new(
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

    /// `modevo eval --json`'s object (format 2, crates/evolve/src/eval/json.rs), `replicates` and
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
        self.state_with(self.inner.wall_time_s)
    }

    /// What `==` compares: the pickled form with the timing (`wall_time_s`) left out.
    pub(crate) fn compared(&self) -> (String, Option<Vec<PathState>>) {
        self.state_with(0.0)
    }

    /// The pickled form with `wall_time_s` as given.
    fn state_with(&self, wall_time_s: f64) -> (String, Option<Vec<PathState>>) {
        let state = EvaluationState {
            evaluation: Evaluation {
                wall_time_s,
                ..self.inner.clone()
            },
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
pub(crate) fn _evaluation_from_state(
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
    pub(crate) fn dis(&self) -> f64 {
        or_nan(self.inner.stable, self.inner.dis)
    }

    /// Worst remaining distance to the target 1 m ahead over the failures (m): the second
    /// objective (minimised; ×1.5 when dis < 0.20 m). NaN for an invalid robot.
    #[getter]
    pub(crate) fn rem(&self) -> f64 {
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
    pub(crate) fn stable(&self) -> bool {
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

    /// Equal when everything but the timing is: every number, floats bit for bit, the
    /// failures, replicates, note, engine, `[evaluation]` section, size and trajectories
    /// (an Evaluation with trajectories differs from one without); `wall_time_s` is
    /// ignored, so two evaluations of the same genomes compare equal.
    fn __eq__(&self, other: &Self) -> bool {
        self.compared() == other.compared()
    }

    /// Python's spelling: `Evaluation(dis=0.05, rem=0.98, stable=True, failures=6)`.
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "Evaluation(dis={}, rem={}, stable={}, failures={})",
            float_repr(py, self.dis())?,
            float_repr(py, self.rem())?,
            if self.inner.stable { "True" } else { "False" },
            self.inner.failures.len()
        ))
    }
}

/// Numbers of many evaluations as numpy arrays, one row per evaluation (a dict): `dis`,
/// `rem`, `worst_progress` (float64, NaN for an invalid robot, as the attributes),
/// `objectives` (n × 2, what NSGA-II ranks: never NaN), `stable` (bool), `modules`,
/// `joints`, `failures` (int64: failure runs of each), and `progress`, `failure_rem` (n × F
/// with F the most failure runs of any: each failure's forward progress and remaining
/// distance in the order of `Evaluation.failures`, NaN-padded).
#[pyfunction]
pub(crate) fn evaluation_arrays<'py>(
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
