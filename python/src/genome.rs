//! `Genome`: random genomes, the variation operators, development, and its pickled form.

use crate::body::PyBody;
use crate::common::module_function;
use crate::config::{config_or_default, PyConfig};
use crate::errors::genome_error;
use modevo_model::genome::{crossover, graft, Genome};
use modevo_model::phenotype::develop;
use pyo3::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;

/// A Sims-style directed-graph genome: the body and the controllers of one robot.
#[pyclass(name = "Genome", module = "modevo", frozen)]
#[derive(Clone)]
pub(crate) struct PyGenome {
    pub(crate) inner: Genome,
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
        PyBody::grow(&self.inner, &config_or_default(config).develop())
    }

    /// The robot as MJCF text, the `robot.xml` of `modevo export`.
    #[pyo3(signature = (config = None, name = "robot"))]
    fn to_mjcf(&self, config: Option<&PyConfig>, name: &str) -> PyResult<String> {
        let config = config_or_default(config);
        let body = develop(&self.inner, &config.develop());
        modevo_model::mjcf::to_mjcf(&body, &config.physics, name).map_err(genome_error)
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

/// A Genome from its pickled form (`Genome.__reduce__`: its JSON).
#[pyfunction]
pub(crate) fn _genome_from_json(text: &str) -> PyResult<PyGenome> {
    PyGenome::from_json(text)
}
