//! The exception hierarchy and the conversion of the core's errors into it, with the
//! CLI's one-line message:
//!
//! ```text
//! ModevoError (Exception)
//! ├── ConfigError (ModevoError, ValueError)
//! │   └── ConfigFileNotFoundError (FileNotFoundError, ConfigError)
//! ├── GenomeError (ModevoError, ValueError)
//! │   └── GenomeFileNotFoundError (FileNotFoundError, GenomeError)
//! └── RunError (ModevoError, RuntimeError)
//!     └── RunFolderNotFoundError (FileNotFoundError, RunError)
//! ```
//!
//! `create_exception!` gives each class one base; [`add_builtin_bases`] gives them the
//! second (the matching Python built-in) when the module is initialised.

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyFileNotFoundError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyTuple, PyType};

create_exception!(
    modevo,
    ModevoError,
    PyException,
    "Base class of modevo's errors; the message is the CLI's, without its `error: ` prefix."
);
create_exception!(
    modevo,
    ConfigError,
    ModevoError,
    "A config file or dict that cannot be read or is invalid (names the file, key and reason); a ValueError."
);
create_exception!(
    modevo,
    GenomeError,
    ModevoError,
    "A genome that cannot be read or is invalid; a ValueError."
);
create_exception!(
    modevo,
    RunError,
    ModevoError,
    "A run or experiment folder that cannot be created, read or continued; a RuntimeError."
);
create_exception!(
    modevo,
    ConfigFileNotFoundError,
    PyFileNotFoundError,
    "A config file that does not exist: a ConfigError and a FileNotFoundError."
);
create_exception!(
    modevo,
    GenomeFileNotFoundError,
    PyFileNotFoundError,
    "A genome file that does not exist: a GenomeError and a FileNotFoundError."
);
create_exception!(
    modevo,
    RunFolderNotFoundError,
    PyFileNotFoundError,
    "A run or experiment folder (or a file it needs) that does not exist: a RunError and a FileNotFoundError."
);

/// Gives each class its second base: ConfigError and GenomeError are ValueErrors, RunError
/// is a RuntimeError, and the *NotFoundError classes are also the matching modevo error.
/// (Their layouts are compatible, so CPython allows the `__bases__` assignment.)
pub(crate) fn add_builtin_bases(py: Python<'_>) -> PyResult<()> {
    let set = |cls: Bound<'_, PyType>, bases: Vec<Bound<'_, PyType>>| -> PyResult<()> {
        cls.setattr("__bases__", PyTuple::new(py, bases)?)
    };
    let modevo = py.get_type::<ModevoError>();
    let value = py.get_type::<PyValueError>();
    let runtime = py.get_type::<PyRuntimeError>();
    let missing = py.get_type::<PyFileNotFoundError>();
    set(
        py.get_type::<ConfigError>(),
        vec![modevo.clone(), value.clone()],
    )?;
    set(py.get_type::<GenomeError>(), vec![modevo.clone(), value])?;
    set(py.get_type::<RunError>(), vec![modevo, runtime])?;
    set(
        py.get_type::<ConfigFileNotFoundError>(),
        vec![missing.clone(), py.get_type::<ConfigError>()],
    )?;
    set(
        py.get_type::<GenomeFileNotFoundError>(),
        vec![missing.clone(), py.get_type::<GenomeError>()],
    )?;
    set(
        py.get_type::<RunFolderNotFoundError>(),
        vec![missing, py.get_type::<RunError>()],
    )?;
    Ok(())
}

/// The CLI's message for an error: the whole cause chain on one line, each cause once,
/// long echoes of the input cut.
pub(crate) fn message(e: impl Into<anyhow::Error>) -> String {
    modevo_base::error_message(&e.into())
}

/// Whether a file or folder the error names does not exist (an I/O "not found" in its
/// cause chain).
fn not_found(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::NotFound)
    })
}

pub(crate) fn config_error(e: impl Into<anyhow::Error>) -> PyErr {
    let e = e.into();
    let msg = modevo_base::error_message(&e);
    if not_found(&e) {
        ConfigFileNotFoundError::new_err(msg)
    } else {
        ConfigError::new_err(msg)
    }
}

pub(crate) fn genome_error(e: impl Into<anyhow::Error>) -> PyErr {
    let e = e.into();
    let msg = modevo_base::error_message(&e);
    if not_found(&e) {
        GenomeFileNotFoundError::new_err(msg)
    } else {
        GenomeError::new_err(msg)
    }
}

/// [`run_error`] for a folder the caller named: a folder that does not exist is a
/// missing folder even when the error does not say so (a folder "that is not a run").
pub(crate) fn run_error_at(e: impl Into<anyhow::Error>, dir: &std::path::Path) -> PyErr {
    let e = e.into();
    if !dir.exists() {
        return RunFolderNotFoundError::new_err(modevo_base::error_message(&e));
    }
    run_error(e)
}

pub(crate) fn run_error(e: impl Into<anyhow::Error>) -> PyErr {
    let e = e.into();
    let msg = modevo_base::error_message(&e);
    if not_found(&e) {
        RunFolderNotFoundError::new_err(msg)
    } else {
        RunError::new_err(msg)
    }
}
