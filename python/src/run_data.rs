//! `read_run` and `run_folders`: run and experiment folders read by the report's reader
//! (the core of `modevo.load_run`).

use crate::errors::{run_error, run_error_at};
use crate::genome::PyGenome;
use crate::run::summary_dict;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// What `load_run` needs from a run folder, read and checked by the report's reader:
/// `info` (run.json), `config` (TOML text), `generations` (generations.csv as columns) and
/// `fronts` (every line of fronts.jsonl as columns, genomes as Genome objects).
#[pyfunction]
pub(crate) fn read_run<'py>(py: Python<'py>, dir: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let data = modevo_report::run_data::load_runs(std::slice::from_ref(&dir))
        .map_err(|e| run_error_at(e, &dir))?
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
    let lines = modevo_report::run_data::read_fronts(dir).map_err(run_error)?;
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
pub(crate) fn run_folders(dir: PathBuf) -> PyResult<Vec<PathBuf>> {
    modevo_report::run_data::run_folders(std::slice::from_ref(&dir))
        .map_err(|e| run_error_at(e, &dir))
}
