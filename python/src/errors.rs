//! The exception hierarchy (`ModevoError` and its subclasses) and the conversion of the
//! core's errors into them, with the CLI's one-line message.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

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
    "A config file or dict that cannot be read or is invalid (names the file, key and reason)."
);
create_exception!(
    modevo,
    GenomeError,
    ModevoError,
    "A genome that cannot be read or is invalid."
);
create_exception!(
    modevo,
    RunError,
    ModevoError,
    "A run or experiment folder that cannot be created, read or continued."
);

/// The CLI's message for an error: the whole cause chain on one line, each cause once,
/// long echoes of the input cut.
pub(crate) fn message(e: impl Into<anyhow::Error>) -> String {
    modevo_base::error_message(&e.into())
}

pub(crate) fn config_error(e: impl Into<anyhow::Error>) -> PyErr {
    ConfigError::new_err(message(e))
}

pub(crate) fn genome_error(e: impl Into<anyhow::Error>) -> PyErr {
    GenomeError::new_err(message(e))
}

pub(crate) fn run_error(e: impl Into<anyhow::Error>) -> PyErr {
    RunError::new_err(message(e))
}
