//! `Body`: a developed robot.

use crate::common::module_function;
use crate::errors::ModevoError;
use modevo_model::genome::Genome;
use modevo_model::phenotype::{develop, DevelopConfig, Phenotype};
use pyo3::prelude::*;

/// A developed robot: cuboid modules joined by hinges.
#[pyclass(name = "Body", module = "modevo", frozen)]
pub(crate) struct PyBody {
    pub(crate) inner: Phenotype,
    /// What it grew from (its pickled form: development is deterministic).
    genome: Genome,
    develop: DevelopConfig,
}

/// What `Body.__reduce__` gives pickle: the constructor and its arguments.
type BodyReduce<'py> = (Bound<'py, PyAny>, (String, String));

impl PyBody {
    /// The body `genome` grows into under `develop`.
    pub(crate) fn grow(genome: &Genome, develop_config: &DevelopConfig) -> Self {
        PyBody::of(develop(genome, develop_config), genome, develop_config)
    }

    /// `inner`, developed from `genome` under `develop`.
    pub(crate) fn of(inner: Phenotype, genome: &Genome, develop: &DevelopConfig) -> Self {
        PyBody {
            inner,
            genome: genome.clone(),
            develop: develop.clone(),
        }
    }
}

/// A Body from its pickled form (`Body.__reduce__`: the genome and the development
/// settings it grew from).
#[pyfunction]
pub(crate) fn _body_from_state(genome: &str, develop: &str) -> PyResult<PyBody> {
    let bad = |why: String| ModevoError::new_err(format!("a pickled Body: {why}"));
    let g = Genome::from_json_str(genome).map_err(|e| bad(e.to_string()))?;
    let d: DevelopConfig = serde_json::from_str(develop).map_err(|e| bad(e.to_string()))?;
    Ok(PyBody::grow(&g, &d))
}

#[pymethods]
impl PyBody {
    /// Pickle and copy: the genome and development settings it grew from (development is
    /// deterministic, so the copy is the same body).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<BodyReduce<'py>> {
        let develop = serde_json::to_string(&self.develop).expect("DevelopConfig serialises");
        Ok((
            module_function(py, "_body_from_state")?,
            (self.genome.to_json_pretty(), develop),
        ))
    }

    /// Equal when the bodies are: the same modules, joints and sizes.
    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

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
