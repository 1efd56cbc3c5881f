//! MuJoCo's user error/warning callbacks.
//!
//! `mju_error` must not return. Ours panics with a [`MujocoPanic`] payload through the
//! `C-unwind` ABI; [`catching`] catches it around each call into MuJoCo and turns it into an
//! `Err`. Warnings are recorded per thread (the thread that called MuJoCo) and returned to
//! whoever asks; nothing is printed and no MUJOCO_LOG.TXT is written.

use super::{ffi, MujocoError};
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
    unsafe { CStr::from_ptr(msg) }
        .to_string_lossy()
        .trim()
        .to_owned()
}

extern "C-unwind" fn on_error(msg: *const c_char) {
    panic::panic_any(MujocoPanic(text(msg)));
}

extern "C-unwind" fn on_warning(msg: *const c_char) {
    let t = text(msg);
    LAST_WARNING.with(|w| *w.borrow_mut() = Some(t));
}

/// Installs the handlers and a panic hook that keeps MuJoCo errors quiet (they are
/// reported as `Err`, not as a panic message); other panics reach the previous hook.
pub(crate) fn install() {
    INSTALL.call_once(|| {
        // SAFETY: the callbacks are plain global function pointers read by MuJoCo; they are
        // written once, before any other call into MuJoCo from this crate (all entry points
        // call `init` first), under a `Once`.
        unsafe {
            ffi::mju_user_error = Some(on_error);
            ffi::mju_user_warning = Some(on_warning);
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
pub(crate) fn catching<T>(f: impl FnOnce() -> T) -> Result<T, MujocoError> {
    match panic::catch_unwind(AssertUnwindSafe(f)) {
        Ok(v) => Ok(v),
        Err(payload) => match payload.downcast::<MujocoPanic>() {
            Ok(p) => Err(MujocoError::Runtime(p.0)),
            Err(other) => panic::resume_unwind(other),
        },
    }
}

/// Takes the last warning text MuJoCo printed on this thread, if any.
pub(crate) fn take_warning() -> Option<String> {
    LAST_WARNING.with(|w| w.borrow_mut().take())
}
