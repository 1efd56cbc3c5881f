//! A thin, safe layer over MuJoCo 2.2 — the only crate of modevo with `unsafe` (every other
//! crate forbids it: the workspace's `unsafe_code = "forbid"`, which this crate alone does
//! not inherit).
//!
//! * [`Model`] compiles MJCF from a string (through an in-memory VFS) or a file; a compile
//!   error carries MuJoCo's own message.
//! * [`Data`] is the simulation state, reused across evaluations: reset, copy from a snapshot,
//!   step, read positions, sensors and warnings.
//! * MuJoCo's error handler never returns (its default prints, waits for Enter, writes
//!   `MUJOCO_LOG.TXT` and exits). [`init`] installs handlers so that an error inside MuJoCo
//!   unwinds back into Rust as [`MujocoError::Runtime`] and warnings are recorded, never
//!   written to a log file (docs/architecture.md, "crates/mujoco22 — the FFI layer").
//! * Before MuJoCo compiles a model from a user's file or text, [`screen`] (modevo-base's,
//!   shared with crates/mujoco4) scans it and refuses what MuJoCo cannot survive (sizes that overflow its buffers and crash the
//!   process, counts that make its compiler run for minutes), naming the element, the
//!   attribute and the limit ([`MujocoError::Refused`]).
//! * [`Renderer`] (feature `render`) draws a data's scene headless, into an OSMesa context.

mod data;
mod ffi;
mod handlers;
mod model;
#[cfg(feature = "render")]
mod render;
pub use modevo_base::screen;

pub use data::{Data, Instability, Snapshot};
pub use model::{Model, ObjectKind};
#[cfg(feature = "render")]
pub use render::{CameraSpec, Image, Renderer, MAX_SIDE as MAX_RENDER_SIDE};

use std::path::PathBuf;

/// The MuJoCo version modevo is built and tested against (`mj_version()`: 2.2.2 → 222).
pub const EXPECTED_VERSION: i32 = 222;

/// Errors raised by MuJoCo or by this layer.
#[derive(Debug, thiserror::Error)]
pub enum MujocoError {
    /// The MJCF did not compile; `message` is MuJoCo's text (element, attribute, line).
    #[error("MuJoCo could not load {model}: {message}")]
    Load { model: String, message: String },
    /// The MJCF asks for more than modevo lets MuJoCo 2.2 compile (it would crash or run
    /// for minutes); `message` names the element, its line, the attribute and the limit.
    #[error("{model}: {message}")]
    Refused { model: String, message: String },
    /// An MJCF file could not be read.
    #[error("cannot read MJCF file {path}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// `mju_error` fired during a call (e.g. the stack ran out); the data was reset.
    #[error("MuJoCo error: {0}")]
    Runtime(String),
    /// The library loaded at run time is not the version the bindings were made for.
    #[error(
        "libmujoco is version {found}, modevo needs {expected} (Debian's libmujoco-dev 2.2.2)"
    )]
    Version { found: i32, expected: i32 },
    /// Headless rendering failed (OSMesa, OpenGL or a bad image/camera setting).
    #[error("rendering failed: {0}")]
    Render(String),
    /// A name that the model does not contain.
    #[error("the model has no {kind} named {name:?}")]
    NoSuchName { kind: &'static str, name: String },
}

impl From<modevo_base::screen::ScreenError> for MujocoError {
    fn from(e: modevo_base::screen::ScreenError) -> MujocoError {
        use modevo_base::screen::ScreenError;
        match e {
            ScreenError::Load { model, message } => MujocoError::Load { model, message },
            ScreenError::Refused { model, message } => MujocoError::Refused { model, message },
            ScreenError::Read { path, source } => MujocoError::Read { path, source },
        }
    }
}

/// MuJoCo's version number as reported by the loaded library (e.g. 222).
pub fn version() -> i32 {
    // SAFETY: mj_version takes no arguments and only returns a constant.
    unsafe { ffi::mj_version() }
}

/// MuJoCo's version as text (e.g. "2.2.2").
pub fn version_string() -> String {
    // SAFETY: mj_versionString returns a pointer to a static NUL-terminated string.
    unsafe { std::ffi::CStr::from_ptr(ffi::mj_versionString()) }
        .to_string_lossy()
        .into_owned()
}

/// Checks the library version and installs the error/warning handlers. Idempotent and
/// cheap; every constructor in this module calls it, so callers need not.
pub fn init() -> Result<(), MujocoError> {
    handlers::install();
    let found = version();
    if found != EXPECTED_VERSION {
        return Err(MujocoError::Version {
            found,
            expected: EXPECTED_VERSION,
        });
    }
    Ok(())
}

// Thread-safety contract, checked at compile time.
const _: () = {
    const fn send_sync<T: Send + Sync>() {}
    const fn send<T: Send>() {}
    send_sync::<Model>();
    send::<Data>();
    send_sync::<Snapshot>();
};
