//! A thin, safe layer over the current MuJoCo (the version pinned in
//! `crates/mujoco4/MUJOCO_VERSION`, from the `mujoco` Python wheel), made to run in the same
//! process as MuJoCo 2.2 (crates/mujoco22). Like crates/mujoco22 it holds unsafe code
//! (every other crate forbids it); every unsafe block says why it is sound.
//!
//! * The library is opened at run time, privately ([`library_path`]; src/library.rs says
//!   how and why), and called through a table of function pointers: 2.2 and this version
//!   export the same symbol names, and each engine must call its own.
//! * [`Model`] compiles MJCF from a string (through an in-memory VFS) or a file; a compile
//!   error carries MuJoCo's own message. Before it compiles one, [`screen`] (modevo-base's,
//!   the same as crates/mujoco22's) scans it and refuses what MuJoCo cannot survive or
//!   would compile for minutes (docs/fuzz.md says which limits each version needs).
//! * [`Data`] is the simulation state, reused across evaluations: reset, copy from a snapshot,
//!   step, read positions, sensors and warnings.
//! * [`init`] checks the library's version against the pin and installs handlers so that
//!   an error inside MuJoCo unwinds back into Rust as [`MujocoError::Runtime`] and warnings
//!   are recorded, never printed or written to a log file.
//!
//! The API is crates/mujoco22's where the two engines share it, so a backend can be written
//! once for both; what differs: [`version`] and [`version_string`] return a `Result` (the
//! library may be missing at run time), [`Model::set_arena_bytes`] replaces `set_nstack`
//! (MuJoCo 3 put the stack into one arena with the constraint data), and there is no
//! rendering.

mod data;
mod ffi;
mod handlers;
mod library;
mod model;
pub use modevo_base::screen;

pub use data::{Data, Instability, Snapshot};
pub use library::{library_path, LIBRARY_ENV};
pub use model::{Model, ObjectKind};

use std::path::PathBuf;

/// The MuJoCo version this crate is built and tested against, from `MUJOCO_VERSION`.
pub const PINNED_VERSION: &str = env!("MODEVO_MUJOCO4_PIN");

/// [`PINNED_VERSION`] as `mj_version()` reports it (4.2.0 → 4002000).
pub const EXPECTED_VERSION: i32 = version_number(PINNED_VERSION);

/// `major.minor.patch` → major·10⁶ + minor·10³ + patch, at compile time (build.rs has
/// checked the form).
const fn version_number(v: &str) -> i32 {
    let b = v.as_bytes();
    let (mut i, mut part, mut acc) = (0, 0i32, 0i32);
    while i < b.len() {
        if b[i] == b'.' {
            acc = acc * 1000 + part;
            part = 0;
        } else {
            part = part * 10 + (b[i] - b'0') as i32;
        }
        i += 1;
    }
    acc * 1000 + part
}

/// Errors raised by MuJoCo or by this layer.
#[derive(Debug, thiserror::Error)]
pub enum MujocoError {
    /// The MJCF did not compile; `message` is MuJoCo's text (element, attribute, line).
    #[error("MuJoCo could not load {model}: {message}")]
    Load { model: String, message: String },
    /// The MJCF asks for more than modevo lets MuJoCo compile (it would crash or run for
    /// minutes); `message` names the element, its line, the attribute and the limit.
    #[error("{model}: {message}")]
    Refused { model: String, message: String },
    /// An MJCF file could not be read.
    #[error("cannot read MJCF file {path}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// `mju_error` fired during a call (e.g. the arena ran out); the data was reset.
    #[error("MuJoCo error: {0}")]
    Runtime(String),
    /// The library could not be opened (missing file, not a MuJoCo library).
    #[error("cannot load MuJoCo {PINNED_VERSION} from {path}: {message}")]
    Library { path: PathBuf, message: String },
    /// The library opened is not the pinned version.
    #[error(
        "{path} is MuJoCo {found}, modevo needs {expected} (`pip install mujoco=={expected}`)"
    )]
    Version {
        path: PathBuf,
        found: String,
        expected: &'static str,
    },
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

/// MuJoCo's version number as reported by the loaded library (e.g. 4002000).
pub fn version() -> Result<i32, MujocoError> {
    let lib = library::get()?;
    // SAFETY: mj_version takes no arguments and only returns a constant.
    Ok(unsafe { lib.api.mj_version() })
}

/// MuJoCo's version as text (e.g. "4.2.0").
pub fn version_string() -> Result<String, MujocoError> {
    let lib = library::get()?;
    // SAFETY: mj_versionString returns a pointer to a static NUL-terminated string.
    let s = unsafe { std::ffi::CStr::from_ptr(lib.api.mj_versionString()) };
    Ok(s.to_string_lossy().into_owned())
}

/// Opens the library (once), checks its version against the pin and installs the
/// error/warning handlers. Idempotent and cheap; every constructor in this crate calls it,
/// so callers need not.
pub fn init() -> Result<(), MujocoError> {
    let lib = library::get()?;
    let (number, text) = (version()?, version_string()?);
    if number != EXPECTED_VERSION || text != PINNED_VERSION {
        return Err(MujocoError::Version {
            path: lib.path.clone(),
            found: text,
            expected: PINNED_VERSION,
        });
    }
    handlers::install(lib);
    Ok(())
}

/// `len` values from `ptr` (MuJoCo leaves the pointer of an empty array null, which
/// `from_raw_parts` must not see).
///
/// # Safety
/// Unless `len` is 0, `ptr` points to `len` initialised values that outlive `'a` and are
/// not written meanwhile.
pub(crate) unsafe fn slice<'a, T>(ptr: *const T, len: usize) -> &'a [T] {
    if len == 0 || ptr.is_null() {
        &[]
    } else {
        // SAFETY: guaranteed by the caller.
        unsafe { std::slice::from_raw_parts(ptr, len) }
    }
}

/// As [`slice`], mutable.
///
/// # Safety
/// As [`slice`], and nothing else reads or writes the values during `'a`.
pub(crate) unsafe fn slice_mut<'a, T>(ptr: *mut T, len: usize) -> &'a mut [T] {
    if len == 0 || ptr.is_null() {
        &mut []
    } else {
        // SAFETY: guaranteed by the caller.
        unsafe { std::slice::from_raw_parts_mut(ptr, len) }
    }
}

// Thread-safety contract, checked at compile time.
const _: () = {
    const fn send_sync<T: Send + Sync>() {}
    const fn send<T: Send>() {}
    send_sync::<Model>();
    send::<Data>();
    send_sync::<Snapshot>();
};

#[cfg(test)]
mod tests {
    #[test]
    fn version_numbers() {
        assert_eq!(super::version_number("4.2.0"), 4_002_000);
        assert_eq!(super::version_number("3.12.1"), 3_012_001);
    }
}
