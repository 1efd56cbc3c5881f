//! Opening the pinned libmujoco at run time, privately.
//!
//! MuJoCo 2.2 (crates/mujoco22) is linked into the same binary and exports the same names
//! (`mj_step`, `mju_user_error`, …) into the process's global scope. So this library is
//! never linked; it is opened once, with
//!
//! * `RTLD_LOCAL`: its symbols stay out of the global scope, so 2.2's callers keep
//!   resolving to 2.2;
//! * `RTLD_DEEPBIND`: its own references resolve to its own definitions first. Without it
//!   the library's code would read 2.2's `mju_user_error`, `mjcb_*` and `mju_user_malloc`:
//!   it reaches its own globals through GOT entries bound to the first definition in the
//!   global scope, which is 2.2's (`readelf -r libmujoco.so.4.2.0` lists them as
//!   `R_X86_64_GLOB_DAT` relocations);
//! * `RTLD_NOW`: every symbol is bound at once, so a broken library fails here, not mid-step;
//!
//! and every call goes through the table of function pointers that bindgen generated
//! ([`ffi::MujocoLib`]), filled by dlsym on this handle. The library is never closed: the
//! handle lives in a static for the life of the process.
//!
//! One library per file: a process that also imports Python's `mujoco` from the same wheel
//! gets the same loaded object from dlopen, whose globals (the handlers set here) it then
//! shares with those bindings.
//!
//! Where it comes from: the path baked in at build time (build.rs: the pinned wheel's
//! `libmujoco.so.<version>`), or `$MODEVO_MUJOCO4_LIBRARY` when set.

use super::{ffi, MujocoError, PINNED_VERSION};
use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
use std::ffi::{c_char, c_int};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
compile_error!(
    "modevo-mujoco4 opens the wheel's libmujoco with glibc's RTLD_DEEPBIND: Linux (glibc) only"
);

/// glibc's `RTLD_DEEPBIND` (`<dlfcn.h>`; libloading does not export it).
const RTLD_DEEPBIND: c_int = 0x0008;

/// The run-time override of the library's path.
pub const LIBRARY_ENV: &str = "MODEVO_MUJOCO4_LIBRARY";

/// The library's path as found at build time.
const BAKED_LIBRARY: &str = env!("MODEVO_MUJOCO4_BAKED_LIBRARY");

/// MuJoCo's legacy error/warning callback type (`void (*)(const char*)`), as `C-unwind`:
/// ours unwinds out of the error one.
pub(crate) type Callback = Option<unsafe extern "C-unwind" fn(*const c_char)>;

/// The opened library: its function table and the addresses of the global variables that
/// this layer writes.
pub(crate) struct Loaded {
    pub(crate) api: ffi::MujocoLib,
    pub(crate) path: PathBuf,
    /// `&mju_user_error` inside the opened library (not 2.2's).
    pub(crate) user_error: *mut Callback,
    /// `&mju_user_warning` inside the opened library.
    pub(crate) user_warning: *mut Callback,
}

// SAFETY: the function table is immutable after loading and its functions may be called
// from any thread (MuJoCo has no thread affinity). The two pointers are the addresses of
// global variables of a library that is never unloaded; they are written only once, by
// `handlers::install` under a `Once`, before any MuJoCo call of this crate reads them.
unsafe impl Send for Loaded {}
// SAFETY: see above.
unsafe impl Sync for Loaded {}

/// Why the library could not be used (kept, so every later call reports the same thing).
struct Failure {
    path: PathBuf,
    message: String,
}

static LIBRARY: OnceLock<Result<Loaded, Failure>> = OnceLock::new();

/// The path the library is (or would be) opened from.
pub fn library_path() -> PathBuf {
    match std::env::var_os(LIBRARY_ENV) {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => PathBuf::from(BAKED_LIBRARY),
    }
}

/// The opened library, opening it on first use; an `Err` names the path and the reason.
pub(crate) fn get() -> Result<&'static Loaded, MujocoError> {
    match LIBRARY.get_or_init(|| open(&library_path())) {
        Ok(l) => Ok(l),
        Err(f) => Err(MujocoError::Library {
            path: f.path.clone(),
            message: f.message.clone(),
        }),
    }
}

/// The function table, for code that runs only once a [`super::Model`] or
/// [`super::Data`] exists, which requires [`super::init`] to have succeeded.
#[inline]
pub(crate) fn api() -> &'static ffi::MujocoLib {
    match LIBRARY.get() {
        Some(Ok(l)) => &l.api,
        _ => unreachable!("MuJoCo is loaded before any Model or Data exists"),
    }
}

fn open(path: &Path) -> Result<Loaded, Failure> {
    let failure = |message: String| Failure {
        path: path.to_owned(),
        message,
    };
    if !path.is_file() {
        return Err(failure(format!(
            "the file does not exist: run `pip install mujoco=={PINNED_VERSION}` and rebuild, \
             or set {LIBRARY_ENV} to the wheel's libmujoco.so.{PINNED_VERSION}"
        )));
    }
    // SAFETY: opening runs the library's initialisers; MuJoCo's only set up its globals
    // (no threads, no signal handlers). The flags keep its symbols private (see the module
    // documentation).
    let lib = unsafe { Library::open(Some(path), RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND) }
        .map_err(|e| failure(format!("dlopen failed: {e}")))?;
    // SAFETY: both names are `void (*)(const char*)` globals in every MuJoCo since 2.x
    // (mujoco.h); what dlsym returns for a data symbol is its address, valid while the
    // library stays loaded, which is forever (it is never closed).
    let (user_error, user_warning) = unsafe {
        let e = lib.get::<*mut Callback>(b"mju_user_error\0");
        let w = lib.get::<*mut Callback>(b"mju_user_warning\0");
        match (e, w) {
            (Ok(e), Ok(w)) => (*e, *w),
            (Err(e), _) | (_, Err(e)) => return Err(failure(format!("not a MuJoCo library: {e}"))),
        }
    };
    // SAFETY: the table's function types come from the pinned headers (build.rs checks
    // that they are the pinned version's); the version of the library itself is checked by
    // `init` before anything else is called.
    let api = unsafe { ffi::MujocoLib::from_library(lib) }
        .map_err(|e| failure(format!("a MuJoCo function is missing: {e}")))?;
    Ok(Loaded {
        api,
        path: path.to_owned(),
        user_error,
        user_warning,
    })
}
