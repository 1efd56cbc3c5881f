//! `run_study` and `resume_study`: a study (docs/study.md) prepared, run and continued
//! from Python through the library's study API, the same one `modevo study` and `modevo
//! resume` call, so the folders are the CLI's bit for bit.

use crate::errors::run_error;
use modevo_evolve::config::Config;
use modevo_evolve::experiment::{Edits, RunStatus};
use modevo_evolve::study::{self, Study, StudyRecord};
use pyo3::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// Drives the study's runs through the library's loop ([`study::drive`]), each on a pool
/// of `threads` (default: its config's); `(folder, "finished" | "interrupted")` for each.
fn drive(
    record: &StudyRecord,
    configs: &[Config],
    out: &Path,
    array_index: Option<usize>,
    threads: Option<usize>,
    edits: Edits,
) -> anyhow::Result<Vec<(PathBuf, String)>> {
    let stop = AtomicBool::new(false);
    let done = study::drive(
        record,
        configs,
        out,
        array_index,
        edits,
        |config, opened| {
            let mut run = opened.run;
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads.unwrap_or(config.experiment.threads))
                .build()?;
            Ok::<_, anyhow::Error>(pool.install(|| run.advance(&stop, |_| {}))?)
        },
    )?;
    Ok(done
        .into_iter()
        .map(|(dir, status)| {
            let word = match status {
                RunStatus::Finished => "finished",
                RunStatus::Interrupted(_) => "interrupted",
            };
            (dir, word.to_owned())
        })
        .collect())
}

/// Runs the study of `study` (a study file: docs/study.md) into `out` (default
/// `runs/<study name>`), as `modevo study` does: run 0 of every condition, then run 1, …;
/// a folder already holding the study is continued. `array_index` runs one run only
/// (condition-major: index k is condition k / runs, run k % runs), as one job of a job
/// array would. Returns `[(run folder, "finished" | "interrupted"), ...]`.
#[pyfunction]
#[pyo3(signature = (study, out = None, threads = None, array_index = None))]
pub(crate) fn run_study(
    py: Python<'_>,
    study: PathBuf,
    out: Option<PathBuf>,
    threads: Option<usize>,
    array_index: Option<usize>,
) -> PyResult<Vec<(PathBuf, String)>> {
    py.allow_threads(|| -> anyhow::Result<_> {
        let s = Study::load(&study)?;
        let out = out.unwrap_or_else(|| Path::new("runs").join(&s.name));
        let (record, configs) = study::prepare(&s, &out)?;
        drive(&record, &configs, &out, array_index, threads, Edits::Refuse)
    })
    .map_err(run_error)
}

/// Continues the study folder `dir` (`modevo resume DIR`): every run of every condition,
/// continued or started. An edited record is refused unless `accept_edits`, which
/// records the edits in the folder.
#[pyfunction]
#[pyo3(signature = (dir, threads = None, accept_edits = false))]
pub(crate) fn resume_study(
    py: Python<'_>,
    dir: PathBuf,
    threads: Option<usize>,
    accept_edits: bool,
) -> PyResult<Vec<(PathBuf, String)>> {
    let edits = if accept_edits {
        Edits::Accept
    } else {
        Edits::Refuse
    };
    py.allow_threads(|| -> anyhow::Result<_> {
        let (record, configs) = study::open(&dir, edits)?;
        drive(&record, &configs, &dir, None, threads, edits)
    })
    .map_err(run_error)
}
