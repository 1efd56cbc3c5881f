//! The damaged runs chosen by `evaluate`'s `failures` (and `Env`'s `failure`): joints and
//! modes from Python, checked against each robot, as a task.

use modevo_evolve::eval::episode::failure_problem;
use modevo_evolve::eval::{
    Failure, FailureMode, FailureSet, Measured, ObjectiveParams, Objectives, Protocol, TaskRef,
};
use modevo_evolve::task::Task;
use modevo_model::genome::Genome;
use modevo_model::phenotype::develop;
use modevo_moo::Sense;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use std::collections::HashMap;

/// Whether `evaluate`'s `failures` is the string "all" (the config's set).
pub(crate) fn is_all(spec: &Bound<'_, PyAny>) -> bool {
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
pub(crate) fn joint_list(x: &Bound<'_, PyAny>) -> PyResult<Vec<usize>> {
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
pub(crate) fn failure_mode(name: &str) -> PyResult<FailureMode> {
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
pub(crate) fn chosen_failures(
    spec: &Bound<'_, PyAny>,
    genomes: &[Genome],
    dev: &modevo_model::phenotype::DevelopConfig,
    protocol: &Protocol,
    backend: &modevo_sim::EngineBackend,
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
            let why = failure_problem(backend, f, joints);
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
pub(crate) struct Chosen {
    pub(crate) inner: TaskRef,
    /// The damaged runs of each joint count of the batch.
    pub(crate) table: HashMap<usize, Vec<Failure>>,
    /// The choice as the caller wrote it (`describe`).
    pub(crate) label: String,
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
