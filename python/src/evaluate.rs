//! `evaluate`: genomes evaluated in parallel with the GIL released, in chunks that let
//! Ctrl-C and `progress` through.

use crate::common::pool;
use crate::config::{config_or_default, PyConfig};
use crate::errors::{ConfigError, ModevoError};
use crate::evaluation::{evaluation_arrays, PyEvaluation};
use crate::failures::{chosen_failures, is_all, Chosen};
use crate::genome::PyGenome;
use modevo_evolve::eval::{evaluate_with_runs, Evaluation, Robot, RunPath, TaskRef};
use modevo_model::genome::Genome;
use modevo_sim::Engine;
use pyo3::prelude::*;
use pyo3::types::PyList;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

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
///
/// `failures` chooses the damaged runs instead of the config's set (None or "all": the
/// config's `failure_modes` × joints, pairs if configured): a list whose items are a joint
/// `j` or a list of joints `[a, b]` (failed together), each under every mode of
/// `evaluation.failure_modes` in turn, or a pair `(mode, j)` / `(mode, [a, b])` under that
/// mode only; or a callable `failures(joints) -> list` called once per joint count of the
/// batch. Runs are in the list's order; rem is the worst over them (an empty list: the
/// intact run alone, rem the penalised target distance). Joints a robot does not have raise
/// ValueError naming the genome. With `arrays=True` the result is `(evaluations,
/// evaluation_arrays(evaluations))`.
#[pyfunction]
#[pyo3(signature = (genomes, config = None, threads = None, trajectory = false, engine = None, progress = None, failures = None, arrays = false))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn evaluate<'py>(
    py: Python<'py>,
    genomes: &Bound<'py, PyAny>,
    config: Option<&PyConfig>,
    threads: Option<usize>,
    trajectory: bool,
    engine: Option<&str>,
    progress: Option<Bound<'py, PyAny>>,
    failures: Option<&Bound<'py, PyAny>>,
    arrays: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let config = config_or_default(config);
    let genomes = genome_list(genomes)?;
    let pool = pool(threads)?;
    let mut protocol = config.protocol();
    let dev = config.develop();
    let engine: Engine = match engine {
        None => config.engine(),
        Some(e) => e
            .parse()
            .map_err(|e: modevo_sim::UnknownEngine| ConfigError::new_err(e.to_string()))?,
    };
    protocol.engine = engine;
    let backend = engine.backend();
    if let Some(why) = protocol.unsupported_by(&backend) {
        return Err(ConfigError::new_err(why));
    }
    if let Some(spec) = failures.filter(|f| !is_all(f)) {
        let table = chosen_failures(spec, &genomes, &dev, &protocol, &backend)?;
        protocol.task = TaskRef::new(Chosen {
            inner: protocol.task.clone(),
            table,
            label: spec.repr()?.to_string(),
        });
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
                    let results = evaluate_with_runs(&backend, &robots, &protocol, trajectory);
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
                    PyEvaluation::new(
                        e,
                        &protocol.eval,
                        engine.name(),
                        &robot,
                        trajectory.then_some(t),
                    )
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
    let list = PyList::new(py, out)?;
    if arrays {
        let a = evaluation_arrays(py, &list)?;
        Ok((list, a).into_pyobject(py)?.into_any())
    } else {
        Ok(list.into_any())
    }
}
