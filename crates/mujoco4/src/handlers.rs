//! MuJoCo's user error/warning callbacks, installed in the opened library's own globals.
//!
//! As in crates/mujoco22: `mju_error` must not return, so ours panics with a
//! [`MujocoPanic`] payload through the `C-unwind` ABI, out through the library's frames
//! (they carry unwind tables; no C++ `catch` lies on the way for the calls made through
//! [`guard`]); `guard` catches it around each call into MuJoCo and turns it into an `Err`.
//! Warnings are recorded per thread (the thread that called MuJoCo) and returned to whoever
//! asks. Nothing is printed and no MUJOCO_LOG.TXT is written: the default log handler
//! hands errors and warnings to these callbacks, and its console and file output (which
//! info messages, enabled by `$MUJOCO_LOG_TOPICS`, would still use) is switched off.
//!
//! The payload type is this crate's own, so a 2.2 error (crates/mujoco22's payload) is
//! never mistaken for a 4.x one, and the reverse.

use super::library::Loaded;
use super::MujocoError;
use std::cell::RefCell;
use std::ffi::{c_char, CStr};
use std::panic::{self, AssertUnwindSafe};
use std::sync::Once;

/// Panic payload carrying MuJoCo's error text.
pub(crate) struct MujocoPanic(pub String);

thread_local! {
    static LAST_WARNING: RefCell<Option<String>> = const { RefCell::new(None) };
}

static INSTALL: Once = Once::new();

fn text(msg: *const c_char) -> String {
    if msg.is_null() {
        return String::from("(no message)");
    }
    // SAFETY: MuJoCo passes a NUL-terminated message buffer valid for the call.
    let s = unsafe { CStr::from_ptr(msg) }.to_string_lossy();
    // One paragraph: MuJoCo 3+ puts details on lines of their own ("mj_stackAlloc: out of
    // memory …\n  max = 432, available = 72, …").
    s.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

extern "C-unwind" fn on_error(msg: *const c_char) {
    panic::panic_any(MujocoPanic(text(msg)));
}

extern "C-unwind" fn on_warning(msg: *const c_char) {
    let t = text(msg);
    LAST_WARNING.with(|w| *w.borrow_mut() = Some(t));
}

/// Installs the handlers into `lib` and a panic hook that keeps MuJoCo errors quiet (they
/// are reported as `Err`, not as a panic message); other panics reach the previous hook.
pub(crate) fn install(lib: &Loaded) {
    INSTALL.call_once(|| {
        // SAFETY: `user_error`/`user_warning` are the addresses of the opened library's
        // `mju_user_error`/`mju_user_warning` (dlsym on its handle), plain function-pointer
        // globals that MuJoCo reads when it reports; they are written once, here, under a
        // `Once`, before any other call into this library (every entry point calls `init`
        // first). mju_getLogConfig/mju_setLogConfig copy a plain struct.
        unsafe {
            *lib.user_error = Some(on_error);
            *lib.user_warning = Some(on_warning);
            let mut config = lib.api.mju_getLogConfig();
            config.logto_console = false;
            config.logto_file = false;
            lib.api.mju_setLogConfig(config);
        }
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if info.payload().downcast_ref::<MujocoPanic>().is_none() {
                previous(info);
            }
        }));
    });
}

/// Runs `f` (a call into MuJoCo), turning an `mju_error` raised inside into an `Err`.
#[inline]
pub(crate) fn guard<T>(f: impl FnOnce() -> T) -> Result<T, MujocoError> {
    match panic::catch_unwind(AssertUnwindSafe(f)) {
        Ok(v) => Ok(v),
        Err(payload) => match payload.downcast::<MujocoPanic>() {
            Ok(p) => Err(MujocoError::Runtime(p.0)),
            Err(other) => panic::resume_unwind(other),
        },
    }
}

/// Takes the last warning text MuJoCo reported on this thread, if any.
pub(crate) fn take_warning() -> Option<String> {
    LAST_WARNING.with(|w| w.borrow_mut().take())
}
