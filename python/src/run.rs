//! `Run` and `Individual`: an evolutionary run driven generation by generation, its
//! population, and objectives computed by a Python callable.

use crate::common::{float_repr, module_function, pool};
use crate::config::PyConfig;
use crate::errors::{
    config_error, message, run_error, run_error_at, ConfigError, ModevoError, RunError,
};
use crate::evaluation::PyEvaluation;
use crate::genome::PyGenome;
use modevo_evolve::config::Config;
use modevo_evolve::eval::{Cancel, EvalConfig, Robot};
use modevo_evolve::experiment::{
    Edits, ExternalObjectives, GenerationSummary, Individual, Run, Simulated,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Duration;

/// One member of a run's population.
#[pyclass(name = "Individual", module = "modevo", frozen)]
pub(crate) struct PyIndividual {
    inner: Individual,
    /// The run's configuration (the evaluation's protocol and body).
    config: Arc<Config>,
}

#[pymethods]
impl PyIndividual {
    /// The individual's genome.
    #[getter]
    fn genome(&self) -> PyGenome {
        PyGenome {
            inner: self.inner.genome.clone(),
        }
    }

    /// Its evaluation (the one selection used).
    #[getter]
    fn evaluation(&self) -> PyEvaluation {
        let robot = Robot::develop(&self.inner.genome, &self.config.develop());
        PyEvaluation::new(
            self.inner.evaluation.clone(),
            &self.config.evaluation,
            self.config.engine().name(),
            &robot,
            None,
        )
    }

    /// Pickle and copy: the exact JSON of the individual and of the run's configuration
    /// (floats bit for bit).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<IndividualReduce<'py>> {
        let ind = serde_json::to_string(&self.inner).expect("an individual serialises");
        let config = serde_json::to_string(&*self.config).expect("a Config serialises");
        Ok((
            module_function(py, "_individual_from_state")?,
            (ind, config),
        ))
    }

    /// Equal when the genomes and the evaluations are (`Evaluation`'s `==`: the timing
    /// aside).
    fn __eq__(&self, other: &Self) -> bool {
        self.inner.genome == other.inner.genome
            && self.evaluation().compared() == other.evaluation().compared()
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let e = self.evaluation();
        Ok(format!(
            "Individual(dis={}, rem={}, stable={})",
            float_repr(py, e.dis())?,
            float_repr(py, e.rem())?,
            if e.stable() { "True" } else { "False" }
        ))
    }
}

/// What `Individual.__reduce__` gives pickle: the constructor and its arguments.
type IndividualReduce<'py> = (Bound<'py, PyAny>, (String, String));

/// An Individual from its pickled form (`Individual.__reduce__`).
#[pyfunction]
pub(crate) fn _individual_from_state(individual: &str, config: &str) -> PyResult<PyIndividual> {
    let bad = |why: String| ModevoError::new_err(format!("a pickled Individual: {why}"));
    let inner: Individual = serde_json::from_str(individual).map_err(|e| bad(e.to_string()))?;
    let config: Config = serde_json::from_str(config).map_err(|e| bad(e.to_string()))?;
    Ok(PyIndividual {
        inner,
        config: Arc::new(config),
    })
}

pub(crate) fn summary_dict<'py>(
    py: Python<'py>,
    s: &GenerationSummary,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("generation", s.generation)?;
    d.set_item("evaluations", s.evaluations)?;
    d.set_item("hypervolume", s.hypervolume)?;
    d.set_item("front_size", s.front_size)?;
    d.set_item("best_dis", s.best_dis)?;
    d.set_item("best_dis_worst_progress", s.best_dis_worst_progress)?;
    d.set_item("best_dis_rem", s.best_dis_rem)?;
    d.set_item("best_rem", s.best_rem)?;
    d.set_item("best_rem_dis", s.best_rem_dis)?;
    d.set_item("best_rem_worst_progress", s.best_rem_worst_progress)?;
    d.set_item("median_dis", s.median_dis)?;
    d.set_item("median_rem", s.median_rem)?;
    d.set_item("wall_time_s", s.wall_time_s)?;
    d.set_item("runs_simulated", s.runs_simulated)?;
    d.set_item("runs_skipped", s.runs_skipped)?;
    Ok(d)
}

/// An evolutionary run bound to its folder, driven generation by generation. Its files
/// are those of `modevo run` / `modevo resume`: checkpointed after every generation,
/// bit-identical to a CLI run with the same config and seed.
#[pyclass(name = "Run", module = "modevo")]
pub(crate) struct PyRun {
    /// None once closed, or once the handle could not reopen its folder after a failed
    /// generation (`closed` says which).
    run: Option<Run>,
    closed: bool,
    /// The run folder (kept when `run` is gone, for the messages).
    dir: PathBuf,
    threads: Option<usize>,
    /// The Python exception the objectives callable raised, if it did (re-raised as is).
    raised: Arc<std::sync::Mutex<Option<PyErr>>>,
    /// The objectives callable of an external-objectives run, to rebuild the run's
    /// objectives when it rewinds to its last checkpoint.
    objectives: Option<Py<PyAny>>,
    /// Set on Ctrl-C: abandons the generation in flight (`Run::set_cancel`).
    cancel: Arc<AtomicBool>,
}

/// What a `Run.create` that fails removes again: the folders it made (the run folder
/// and any missing parent), or, in a folder that existed, the entries it added.
enum Made {
    /// The topmost folder that did not exist.
    Folder(PathBuf),
    /// The names the existing folder held.
    Entries(std::collections::HashSet<std::ffi::OsString>),
    /// The folder could not be read: touch nothing.
    Unknown,
}

impl Made {
    fn before(dir: &std::path::Path) -> Made {
        if dir.exists() {
            return match std::fs::read_dir(dir) {
                Ok(entries) => Made::Entries(entries.flatten().map(|e| e.file_name()).collect()),
                Err(_) => Made::Unknown,
            };
        }
        let mut top = dir;
        while let Some(parent) = top.parent() {
            if parent.as_os_str().is_empty() || parent.exists() {
                break;
            }
            top = parent;
        }
        Made::Folder(top.to_owned())
    }

    /// Removes what the failed create made (best effort: the error that made it fail is
    /// the one the caller sees).
    fn undo(&self, dir: &std::path::Path) {
        match self {
            Made::Folder(top) => {
                let _ = std::fs::remove_dir_all(top);
            }
            Made::Entries(before) => {
                for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
                    if !before.contains(&e.file_name()) {
                        let p = e.path();
                        let _ = if p.is_dir() && !p.is_symlink() {
                            std::fs::remove_dir_all(&p)
                        } else {
                            std::fs::remove_file(&p)
                        };
                    }
                }
            }
            Made::Unknown => {}
        }
    }
}

/// How often a call that runs generations looks for Ctrl-C (as `evaluate` does).
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Runs `work` on a thread of its own with the GIL released, looking for Ctrl-C every
/// 50 ms; on a signal's exception (KeyboardInterrupt) sets every flag of `on_signal`, so
/// that the work winds down as soon as its runs in flight end (a fraction of a second),
/// and returns that exception beside the work's result.
fn interruptible<T: Send>(
    py: Python<'_>,
    on_signal: &[&AtomicBool],
    work: impl FnOnce() -> T + Send,
) -> (T, Option<PyErr>) {
    std::thread::scope(|s| {
        let (tx, rx) = mpsc::channel::<()>();
        let worker = s.spawn(move || {
            let out = work();
            let _ = tx.send(());
            out
        });
        // Receiver is Send but not Sync: a Mutex lets the GIL-free waits borrow it.
        let rx = std::sync::Mutex::new(rx);
        let mut signal = None;
        loop {
            let got = py.allow_threads(|| {
                rx.lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .recv_timeout(SIGNAL_POLL)
            });
            if !matches!(got, Err(mpsc::RecvTimeoutError::Timeout)) {
                break;
            }
            if signal.is_none() {
                if let Err(e) = py.check_signals() {
                    for flag in on_signal {
                        flag.store(true, Ordering::SeqCst);
                    }
                    signal = Some(e);
                }
            }
        }
        match worker.join() {
            Ok(out) => (out, signal),
            Err(panic) => std::panic::resume_unwind(panic),
        }
    })
}

/// The `[task]` section of objectives computed by a Python callable.
fn external_task(
    senses: Option<(String, String)>,
    names: Option<(String, String)>,
    invalid: Option<(f64, f64)>,
) -> modevo_evolve::task::TaskConfig {
    let mut params = toml::Table::new();
    if let Some((a, b)) = senses {
        params.insert(
            "senses".into(),
            toml::Value::Array(vec![a.into(), b.into()]),
        );
    }
    if let Some((a, b)) = names {
        params.insert("names".into(), toml::Value::Array(vec![a.into(), b.into()]));
    }
    if let Some((a, b)) = invalid {
        params.insert(
            "invalid".into(),
            toml::Value::Array(vec![a.into(), b.into()]),
        );
    }
    modevo_evolve::task::TaskConfig {
        kind: "external".into(),
        heading: None,
        params,
    }
}

/// A Python callable as a run's objectives: called with the generation's list of
/// Evaluations (trajectories included), returning one pair per robot (a list of pairs or
/// an (n, 2) array). Its exception is kept in `raised`.
fn external_objectives(
    f: Py<PyAny>,
    eval: EvalConfig,
    engine: &'static str,
    raised: Arc<std::sync::Mutex<Option<PyErr>>>,
) -> ExternalObjectives {
    Box::new(move |batch: &[Simulated]| {
        Python::with_gil(|py| -> PyResult<Vec<[f64; 2]>> {
            let evals: Vec<PyEvaluation> = batch
                .iter()
                .map(|s| {
                    PyEvaluation::new(
                        s.evaluation.clone(),
                        &eval,
                        engine,
                        s.robot,
                        Some(s.runs.to_vec()),
                    )
                })
                .collect();
            let list = PyList::new(py, evals)?;
            let mut out = f.call1(py, (list,))?.into_bound(py);
            if out.hasattr("tolist")? {
                out = out.call_method0("tolist")?;
            }
            let rows: Vec<Vec<f64>> = out.extract().map_err(|_| {
                PyTypeError::new_err(
                    "objectives must return one pair of numbers per evaluation (a list of pairs or an (n, 2) array)",
                )
            })?;
            rows.into_iter()
                .enumerate()
                .map(|(k, r)| match r.as_slice() {
                    [a, b] => Ok([*a, *b]),
                    _ => Err(PyValueError::new_err(format!(
                        "objectives returned {} values for evaluation {k}; expected 2",
                        r.len()
                    ))),
                })
                .collect()
        })
        .map_err(|e| {
            let msg = Python::with_gil(|py| e.value(py).to_string());
            *raised.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
            msg
        })
    })
}

impl PyRun {
    /// The callable's own exception if it raised one, else the run's error.
    fn error(&self, e: modevo_evolve::experiment::RunError) -> PyErr {
        self.raised
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .take()
            .unwrap_or_else(|| run_error(e))
    }

    /// How to open the folder again, for the messages.
    fn reopen_hint(&self) -> String {
        let f = if self.objectives.is_some() {
            ", objectives=f"
        } else {
            ""
        };
        format!("modevo.Run.open({:?}{f})", self.dir.display().to_string())
    }

    /// The run, or the error of a handle that no longer has one.
    fn run(&self) -> PyResult<&Run> {
        self.run.as_ref().ok_or_else(|| self.gone())
    }

    fn run_mut(&mut self) -> PyResult<&mut Run> {
        if self.run.is_none() {
            return Err(self.gone());
        }
        Ok(self.run.as_mut().expect("checked above"))
    }

    fn gone(&self) -> PyErr {
        if self.closed {
            return RunError::new_err(format!(
                "{}: this Run handle is closed: open the folder again with {}",
                self.dir.display(),
                self.reopen_hint()
            ));
        }
        RunError::new_err(format!(
            "{}: this handle could not go back to the run's last checkpoint after a failed \
             generation, and no longer drives the run: open the folder again with {}",
            self.dir.display(),
            self.reopen_hint()
        ))
    }

    /// After a generation failed (the objectives raised, a write failed, Ctrl-C): back to
    /// the last checkpoint, by opening the folder again as `Run.open` does, so that a
    /// retried `advance` continues exactly the run a fresh `Run.open` would (the state in
    /// memory, the random generator's above all, had moved past the checkpoint). A
    /// handle that another `Run.open` superseded is left as it is: it refuses to write
    /// anyway. When the folder cannot be opened again, the handle no longer has a run and
    /// says so on every later call.
    fn rewind(&mut self, py: Python<'_>) {
        let Some(run) = self.run.take() else {
            return;
        };
        if !run.holds_folder() {
            self.run = Some(run);
            return;
        }
        let external = self.objectives.as_ref().map(|f| {
            external_objectives(
                f.clone_ref(py),
                run.config.evaluation.clone(),
                run.config.engine().name(),
                Arc::clone(&self.raised),
            )
        });
        // Releases the folder, to claim it again.
        drop(run);
        self.run = Run::open_with(&self.dir, external).ok().map(|(mut r, _)| {
            r.set_cancel(Arc::clone(&self.cancel));
            r
        });
        self.raised.lock().unwrap_or_else(|p| p.into_inner()).take();
    }
}

#[pymethods]
impl PyRun {
    /// Creates run `index` of `config` in `dir` (which must not hold a run) and evaluates
    /// its random initial population (generation 0). `threads` overrides
    /// `experiment.threads`. With `objectives`, a callable, the run optimises what it
    /// returns instead of the config's task: once per generation it gets the list of
    /// Evaluations of the robots simulated (trajectories included) and returns one pair
    /// per robot; `senses` ("max"/"min" each; default ("max", "min")), `names` and
    /// `invalid` (the pair an invalid robot gets; default 0 for "max", 1e9 for "min")
    /// declare them. The run folder records `[task] kind = "external"`: `Run.open` needs
    /// the callable again.
    #[staticmethod]
    #[pyo3(signature = (config, dir, index = 0, threads = None, objectives = None, senses = None, names = None, invalid = None))]
    #[allow(clippy::too_many_arguments)]
    fn create(
        py: Python<'_>,
        config: &PyConfig,
        dir: PathBuf,
        index: usize,
        threads: Option<usize>,
        objectives: Option<Py<PyAny>>,
        senses: Option<(String, String)>,
        names: Option<(String, String)>,
        invalid: Option<(f64, f64)>,
    ) -> PyResult<Self> {
        let mut config = config.inner.clone();
        if let Some(f) = &objectives {
            if !f.bind(py).is_callable() {
                return Err(PyTypeError::new_err(format!(
                    "objectives must be a callable (evaluations -> one pair per robot), not {}",
                    f.bind(py).get_type().name()?
                )));
            }
        }
        if dir.join("checkpoint.json").exists() || dir.join("run.json").exists() {
            let f = if objectives.is_some() {
                ", objectives=f"
            } else {
                ""
            };
            return Err(RunError::new_err(format!(
                "{}: already holds a run: continue it with modevo.Run.open(dir{f}), or choose \
                 another folder",
                dir.display()
            )));
        }
        let raised = Arc::new(std::sync::Mutex::new(None));
        let callable = objectives.as_ref().map(|f| f.clone_ref(py));
        let external = match objectives {
            None => {
                if senses.is_some() || names.is_some() || invalid.is_some() {
                    return Err(PyValueError::new_err(
                        "senses, names and invalid describe objectives=: give the callable too",
                    ));
                }
                None
            }
            Some(f) => {
                if !config.task.is_paper() {
                    return Err(ConfigError::new_err(format!(
                        "objectives= replaces the config's task, but it names kind = {:?}: \
                         remove its [task] section",
                        config.task.kind
                    )));
                }
                if let Some((a, b)) = &senses {
                    for x in [a, b] {
                        if x != "max" && x != "min" {
                            return Err(ConfigError::new_err(format!(
                                "senses = ({a:?}, {b:?}): each must be \"max\" or \"min\", got {x:?}"
                            )));
                        }
                    }
                }
                config.task = external_task(senses, names, invalid);
                config
                    .validate("objectives=")
                    .map_err(|e| ConfigError::new_err(message(e)))?;
                Some(external_objectives(
                    f,
                    config.evaluation.clone(),
                    config.engine().name(),
                    Arc::clone(&raised),
                ))
            }
        };
        let threads = threads.or(Some(config.experiment.threads));
        let pool = pool(threads)?;
        let made = Made::before(&dir);
        let cancel = Arc::new(AtomicBool::new(false));
        let (result, signal) = interruptible(py, &[cancel.as_ref()], || {
            pool.install(|| {
                Run::create_cancellable(&config, index, &dir, external, Cancel::on(cancel.clone()))
            })
        });
        if let Some(signal) = signal {
            // An interrupted create is a failed one, even if generation 0 just finished.
            drop(result);
            made.undo(&dir);
            raised.lock().unwrap_or_else(|p| p.into_inner()).take();
            return Err(signal);
        }
        if result.is_err() {
            made.undo(&dir);
        }
        match result {
            Ok(run) => Ok(PyRun {
                dir: run.dir.clone(),
                run: Some(run),
                closed: false,
                threads,
                raised,
                objectives: callable,
                cancel,
            }),
            Err(e) => Err(raised
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .take()
                .unwrap_or_else(|| run_error(e))),
        }
    }

    /// Opens a run folder to continue it from its last checkpoint (`modevo resume`).
    /// `objectives`: the callable of a run created with one. A folder edited since modevo
    /// wrote it is refused unless `accept_edits` (the edits are then recorded in
    /// run.json, as `modevo resume --accept-edits` does).
    #[staticmethod]
    #[pyo3(signature = (dir, threads = None, objectives = None, accept_edits = false))]
    fn open(
        py: Python<'_>,
        dir: PathBuf,
        threads: Option<usize>,
        objectives: Option<Py<PyAny>>,
        accept_edits: bool,
    ) -> PyResult<Self> {
        if let Some(f) = &objectives {
            if !f.bind(py).is_callable() {
                return Err(PyTypeError::new_err(format!(
                    "objectives must be a callable (evaluations -> one pair per robot), not {}",
                    f.bind(py).get_type().name()?
                )));
            }
        }
        let raised = Arc::new(std::sync::Mutex::new(None));
        let callable = objectives.as_ref().map(|f| f.clone_ref(py));
        let p = dir.join("config.toml");
        let external = match objectives {
            // Without its config.toml the folder is no run: opening says why.
            Some(_) if !p.exists() => None,
            None => None,
            Some(f) => {
                let c = Config::load(&p).map_err(config_error)?;
                let engine = c.engine().name();
                Some(external_objectives(
                    f,
                    c.evaluation,
                    engine,
                    Arc::clone(&raised),
                ))
            }
        };
        let edits = if accept_edits {
            Edits::Accept
        } else {
            Edits::Refuse
        };
        let external_run = external.is_some();
        let (run, warning) = Run::open_checked(&dir, external, edits).map_err(|e| {
            raised
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .take()
                .unwrap_or_else(|| {
                    // The CLI's way on is not Python's (nor possible for external objectives).
                    let cli = "`modevo resume --accept-edits`";
                    let e = anyhow::Error::from(e);
                    let msg = modevo_base::error_message(&e);
                    if msg.contains(cli) {
                        let f = if external_run { ", objectives=f" } else { "" };
                        let python = format!("modevo.Run.open(dir{f}, accept_edits=True)");
                        RunError::new_err(msg.replace(cli, &python))
                    } else {
                        run_error_at(e, &dir)
                    }
                })
        })?;
        if let Some(w) = warning {
            Python::with_gil(|py| {
                let msg = std::ffi::CString::new(w).unwrap_or_default();
                PyErr::warn(
                    py,
                    &py.get_type::<pyo3::exceptions::PyUserWarning>(),
                    &msg,
                    1,
                )
            })?;
        }
        let threads = threads.or(Some(run.config.experiment.threads));
        let cancel = Arc::new(AtomicBool::new(false));
        let mut run = run;
        run.set_cancel(Arc::clone(&cancel));
        Ok(PyRun {
            dir: run.dir.clone(),
            run: Some(run),
            closed: false,
            threads,
            raised,
            objectives: callable,
            cancel,
        })
    }

    /// Runs `generations` more generations (fewer if the run ends first; None = to the
    /// end), checkpointing after each, with the GIL released. Returns the new rows of
    /// `generations.csv` as dicts. The final files are written when the run ends. When a
    /// generation fails (the objectives raise, a write fails), its exception propagates
    /// and the handle goes back to the last checkpoint, so calling `advance` again gives
    /// exactly the run an uninterrupted call would have.
    #[pyo3(signature = (generations = Some(1)))]
    fn advance<'py>(
        &mut self,
        py: Python<'py>,
        generations: Option<usize>,
    ) -> PyResult<Vec<Bound<'py, PyDict>>> {
        if generations == Some(0) {
            return Ok(vec![]);
        }
        let pool = pool(self.threads)?;
        let stop = AtomicBool::new(false);
        let done = AtomicUsize::new(0);
        let mut rows = Vec::new();
        let cancel = Arc::clone(&self.cancel);
        cancel.store(false, Ordering::SeqCst);
        let run = self.run_mut()?;
        let (status, signal) = interruptible(py, &[cancel.as_ref(), &stop], || {
            pool.install(|| {
                run.advance(&stop, |s| {
                    rows.push(s.clone());
                    let n = done.fetch_add(1, Ordering::SeqCst) + 1;
                    if generations.is_some_and(|g| n >= g) {
                        stop.store(true, Ordering::SeqCst);
                    }
                })
            })
        });
        match (status, signal) {
            (Ok(_), None) => rows.iter().map(|s| summary_dict(py, s)).collect(),
            // Ctrl-C once the generation in flight was recorded: nothing to undo.
            (Ok(_), Some(signal)) => Err(signal),
            (Err(e), signal) => {
                let err = self.error(e);
                self.rewind(py);
                Err(signal.unwrap_or(err))
            }
        }
    }

    /// Runs to the last generation (`modevo resume`); returns the new rows.
    fn resume<'py>(&mut self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.advance(py, None)
    }

    /// Releases the run folder (its lock), so that another process — `modevo resume`,
    /// `modevo status` — or another handle can use it; the handle's other methods then
    /// raise RunError (`dir` still answers). Closing twice does nothing. `with
    /// Run.open(dir) as run:` closes at the end of the block.
    fn close(&mut self) {
        self.run = None;
        self.closed = true;
    }

    /// True once `close()` was called.
    #[getter]
    fn closed(&self) -> bool {
        self.closed
    }

    fn __enter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    /// Closes the run (whether or not the block raised; the exception propagates).
    #[pyo3(signature = (*_args))]
    fn __exit__(&mut self, _args: &Bound<'_, pyo3::types::PyTuple>) -> bool {
        self.close();
        false
    }

    /// Sets the run's last generation (extends a finished run), as `resume --generations`.
    fn set_generations(&mut self, generations: usize) -> PyResult<()> {
        self.run_mut()?
            .set_generations(generations)
            .map_err(run_error)
    }

    /// The run folder.
    #[getter]
    fn dir(&self) -> PathBuf {
        self.dir.clone()
    }

    /// The run's configuration.
    #[getter]
    fn config(&self) -> PyResult<PyConfig> {
        Ok(PyConfig {
            inner: self.run()?.config.clone(),
        })
    }

    /// The run's seed (derived from the master seed and the run index).
    #[getter]
    fn seed(&self) -> PyResult<u64> {
        Ok(self.run()?.info.seed)
    }

    /// Last completed generation (0 = the random initial population).
    #[getter]
    fn generation(&self) -> PyResult<usize> {
        Ok(self.run()?.checkpoint.generation)
    }

    /// The generation the run stops after.
    #[getter]
    fn generations(&self) -> PyResult<usize> {
        Ok(self.run()?.config.experiment.generations)
    }

    /// True once every generation is done.
    #[getter]
    fn finished(&self) -> PyResult<bool> {
        Ok(self.run()?.is_finished())
    }

    /// The current population (μ individuals), in the checkpoint's order.
    #[getter]
    fn population(&self) -> PyResult<Vec<PyIndividual>> {
        let run = self.run()?;
        let config = Arc::new(run.config.clone());
        Ok(run
            .checkpoint
            .population
            .iter()
            .map(|i| PyIndividual {
                inner: i.clone(),
                config: Arc::clone(&config),
            })
            .collect())
    }

    /// A Run is not pickled or copied: it is bound to its folder and holds the folder's
    /// lock, and a second handle would supersede this one (or be refused in another
    /// process while this one lives). Raises TypeError saying what to pass instead.
    fn __reduce__(&self) -> PyResult<()> {
        Err(PyTypeError::new_err(format!(
            "a modevo.Run cannot be pickled or copied: it is bound to its folder and holds \
             its lock. Pass the folder instead (run.dir = {:?}) and call modevo.Run.open(dir) \
             there once this handle is closed (run.close()), or modevo.load_run(dir) to read it; \
             run.population's Individuals pickle",
            self.dir.display().to_string()
        )))
    }

    fn __repr__(&self) -> String {
        let dir = self.dir.display().to_string();
        match &self.run {
            Some(run) => format!(
                "Run(dir={dir:?}, generation={}/{})",
                run.checkpoint.generation, run.config.experiment.generations
            ),
            None if self.closed => format!("Run(dir={dir:?}, closed)"),
            None => format!("Run(dir={dir:?}, no longer driving the run)"),
        }
    }
}
