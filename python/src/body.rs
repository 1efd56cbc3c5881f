//! `Body`: a developed robot.

use modevo_model::phenotype::Phenotype;
use pyo3::prelude::*;

/// A developed robot: cuboid modules joined by hinges.
#[pyclass(name = "Body", module = "modevo", frozen)]
pub(crate) struct PyBody {
    pub(crate) inner: Phenotype,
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
