//! `export` and `render`: a robot's files and a PNG still of it.

use crate::body::PyBody;
use crate::config::{config_or_default, PyConfig};
use crate::errors::{message, ModevoError};
use crate::genome::PyGenome;
use pyo3::prelude::*;
use std::path::PathBuf;

/// Writes `robot.xml`, `controller.json` and `genome.json` into `dir` as `modevo export`
/// does; returns the body.
#[pyfunction]
#[pyo3(signature = (genome, dir, config = None, name = "robot"))]
pub(crate) fn export(
    genome: &PyGenome,
    dir: PathBuf,
    config: Option<&PyConfig>,
    name: &str,
) -> PyResult<PyBody> {
    let config = config_or_default(config);
    let develop = config.develop();
    modevo_evolve::export::export_robot_with_protocol(
        &genome.inner,
        &develop,
        &config.protocol(),
        &dir,
        name,
    )
    .map(|inner| PyBody::of(inner, &genome.inner, &develop))
    .map_err(|e| ModevoError::new_err(format!("cannot write into {}: {e}", dir.display())))
}

/// Renders the robot to a PNG still (headless OSMesa): settled, then `time` seconds of its
/// intact run.
#[pyfunction]
#[pyo3(signature = (genome, path, config = None, time = 0.0, width = 640, height = 480))]
pub(crate) fn render(
    py: Python<'_>,
    genome: &PyGenome,
    path: PathBuf,
    config: Option<&PyConfig>,
    time: f64,
    width: u32,
    height: u32,
) -> PyResult<()> {
    let config = config_or_default(config);
    let opts = modevo_report::render::RenderOptions {
        width,
        height,
        time,
        ..Default::default()
    };
    let genome = genome.inner.clone();
    py.allow_threads(|| modevo_report::render::render_genome_png(&genome, &config, &path, &opts))
        .map(|_| ())
        .map_err(|e| ModevoError::new_err(message(e)))
}
