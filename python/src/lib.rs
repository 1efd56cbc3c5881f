//! `modevo._modevo`: the compiled core of the Python package (docs/python.md).
//!
//! A thin layer: every class wraps a type of the `modevo` crate, every function calls the
//! code the CLI calls, so results are the CLI's bit for bit. Errors become Python
//! exceptions carrying the CLI's one-line message (`error: …` without the prefix).
//! Long work (evaluation, generations) runs with the GIL released, on a rayon pool.
//!
//! One module per class or concern, this file only registers them: `errors` (the exception
//! hierarchy), `common` (the pool, JSON and numpy conversions), `config`, `genome`, `body`,
//! `evaluation` (Evaluation, Failure, evaluation_arrays), `evaluate`, `failures` (the damaged
//! runs a caller chooses), `export` (export, render), `env` (the cores of Env and
//! ModevoPolicy), `run` (Run, Individual), `run_data` (read_run, run_folders), `stats`.

mod body;
mod common;
mod config;
mod env;
mod errors;
mod evaluate;
mod evaluation;
mod export;
mod failures;
mod genome;
mod run;
mod run_data;
mod stats;
mod study;

use errors::{
    ConfigError, ConfigFileNotFoundError, GenomeError, GenomeFileNotFoundError, ModevoError,
    RunError, RunFolderNotFoundError,
};
use modevo_evolve::eval::UNSTABLE_REM;
use pyo3::prelude::*;

#[pymodule]
fn _modevo(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ModevoError", py.get_type::<ModevoError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("GenomeError", py.get_type::<GenomeError>())?;
    m.add("RunError", py.get_type::<RunError>())?;
    m.add(
        "ConfigFileNotFoundError",
        py.get_type::<ConfigFileNotFoundError>(),
    )?;
    m.add(
        "GenomeFileNotFoundError",
        py.get_type::<GenomeFileNotFoundError>(),
    )?;
    m.add(
        "RunFolderNotFoundError",
        py.get_type::<RunFolderNotFoundError>(),
    )?;
    errors::add_builtin_bases(py)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("MUJOCO_VERSION", modevo_mujoco22::version_string())?;
    m.add("UNSTABLE_REM", UNSTABLE_REM)?;
    m.add_class::<config::PyConfig>()?;
    m.add_class::<genome::PyGenome>()?;
    m.add_class::<body::PyBody>()?;
    m.add_class::<evaluation::PyFailure>()?;
    m.add_class::<evaluation::PyEvaluation>()?;
    m.add_class::<run::PyIndividual>()?;
    m.add_class::<run::PyRun>()?;
    m.add_class::<env::PyEnvCore>()?;
    m.add_class::<env::PyControllerPolicy>()?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(evaluation::evaluation_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(export::export, m)?)?;
    m.add_function(wrap_pyfunction!(export::render, m)?)?;
    m.add_function(wrap_pyfunction!(run_data::read_run, m)?)?;
    m.add_function(wrap_pyfunction!(run_data::run_folders, m)?)?;
    m.add_function(wrap_pyfunction!(study::run_study, m)?)?;
    m.add_function(wrap_pyfunction!(study::resume_study, m)?)?;
    m.add_function(wrap_pyfunction!(genome::_genome_from_json, m)?)?;
    m.add_function(wrap_pyfunction!(config::_config_from_json, m)?)?;
    m.add_function(wrap_pyfunction!(evaluation::_evaluation_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(evaluation::_failure_from_json, m)?)?;
    m.add_function(wrap_pyfunction!(body::_body_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(run::_individual_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(common::_json_default, m)?)?;
    m.add_function(wrap_pyfunction!(stats::stats_mannwhitneyu, m)?)?;
    m.add_function(wrap_pyfunction!(stats::stats_a12, m)?)?;
    m.add_function(wrap_pyfunction!(stats::stats_a12_magnitude, m)?)?;
    m.add_function(wrap_pyfunction!(stats::stats_holm, m)?)?;
    m.add_function(wrap_pyfunction!(stats::stats_median, m)?)?;
    m.add_function(wrap_pyfunction!(stats::stats_bootstrap_median_ci, m)?)?;
    Ok(())
}
