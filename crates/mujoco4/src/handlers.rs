//! MuJoCo's user error/warning callbacks, installed in the opened library's own globals.
//!
//! As in crates/mujoco22: `mju_error` must not return, so ours panics with a
//! [`MujocoPanic`] payload through the `C-unwind` ABI, out through the library's frames
//! (they carry unwind tables; no C++ `catch` lies on the way for the calls made through
//! [`catching`]); `catching` catches it around each call into MuJoCo and turns it into an `Err`.
//! Warnings are recorded per thread (the thread that called MuJoCo) and returned to whoever
//! asks. Nothing is printed and no MUJOCO_LOG.TXT is written: the default log handler
//! hands errors and warnings to these callbacks, and its console and file output (which
//! info messages, enabled by `$MUJOCO_LOG_TOPICS`, would still use) is switched off.
//!
//! The payload type is this crate's own, so a 2.2 error (crates/mujoco22's payload) is
//! never mistaken for a 4.x one, and the reverse.
//!
//! The library may be shared: a process that also imports Python's `mujoco` of the same
//! wheel has one copy of it, whose callbacks that package sets too. So the callbacks act
//! only inside [`catching`] (a per-thread depth); an error or warning raised outside it —
//! by someone else's call into the library — goes to the callback that was installed
//! before ours (MuJoCo's own behaviour if there was none: the message, then exit). And
//! [`install`], which every entry point calls, puts ours back if another was installed
//! since, remembering that one as the one to pass outside calls on to.

use super::library::{Callback, Loaded};
use super::MujocoError;
use std::cell::{Cell, RefCell};
use std::ffi::{c_char, CStr};
use std::panic::{self, AssertUnwindSafe};
use std::sync::{Mutex, Once};

/// Panic payload carrying MuJoCo's error text.
pub(crate) struct MujocoPanic(pub String);

thread_local! {
    static LAST_WARNING: RefCell<Option<String>> = const { RefCell::new(None) };
    /// How many [`catching`] calls this thread is inside.
    static DEPTH: Cell<u32> = const { Cell::new(0) };
}

static INSTALL: Once = Once::new();

/// The callbacks installed before ours (error, warning), to which messages raised outside
/// [`catching`] are passed on.
static PREVIOUS: Mutex<(Callback, Callback)> = Mutex::new((None, None));

fn inside() -> bool {
    DEPTH.with(|d| d.get() > 0)
}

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
    if inside() {
        panic::panic_any(MujocoPanic(text(msg)));
    }
    let previous = PREVIOUS.lock().map_or(None, |p| p.0);
    if let Some(f) = previous {
        // SAFETY: `f` is the error callback that was installed in this library before
        // ours, called as MuJoCo would have called it, with MuJoCo's message.
        unsafe { f(msg) };
    }
    // An error callback must not return (MuJoCo's own prints and exits).
    eprintln!("MuJoCo error: {}", text(msg));
    std::process::abort();
}

extern "C-unwind" fn on_warning(msg: *const c_char) {
    if inside() {
        let t = text(msg);
        LAST_WARNING.with(|w| *w.borrow_mut() = Some(t));
        return;
    }
    let previous = PREVIOUS.lock().map_or(None, |p| p.1);
    match previous {
        // SAFETY: as for the error callback.
        Some(f) => unsafe { f(msg) },
        None => eprintln!("MuJoCo warning: {}", text(msg)),
    }
}

/// Installs the handlers into `lib` and a panic hook that keeps MuJoCo errors quiet (they
/// are reported as `Err`, not as a panic message); other panics reach the previous hook.
pub(crate) fn install(lib: &Loaded) {
    let ours: (Callback, Callback) = (Some(on_error), Some(on_warning));
    if let Ok(mut previous) = PREVIOUS.lock() {
        // SAFETY: `user_error`/`user_warning` are the addresses of the opened library's
        // `mju_user_error`/`mju_user_warning` (dlsym on its handle), plain function-pointer
        // globals that MuJoCo reads when it reports. This layer writes them only here,
        // under the lock, before its own calls into the library (every entry point calls
        // `init`); a writer outside it (Python's `mujoco`) sets them at import.
        unsafe {
            let current = (*lib.user_error, *lib.user_warning);
            if current.0.map(|f| f as usize) != ours.0.map(|f| f as usize) {
                previous.0 = current.0;
                *lib.user_error = ours.0;
            }
            if current.1.map(|f| f as usize) != ours.1.map(|f| f as usize) {
                previous.1 = current.1;
                *lib.user_warning = ours.1;
            }
        }
    }
    INSTALL.call_once(|| {
        // SAFETY: mju_getLogConfig/mju_setLogConfig copy a plain struct.
        unsafe {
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
pub(crate) fn catching<T>(f: impl FnOnce() -> T) -> Result<T, MujocoError> {
    /// Leaves the depth as it found it, also when `f` unwinds.
    struct Depth;
    impl Drop for Depth {
        fn drop(&mut self) {
            DEPTH.with(|d| d.set(d.get() - 1));
        }
    }
    DEPTH.with(|d| d.set(d.get() + 1));
    let _depth = Depth;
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    static THEIR_WARNINGS: AtomicUsize = AtomicUsize::new(0);

    extern "C-unwind" fn their_error(_: *const c_char) {}
    extern "C-unwind" fn their_warning(_: *const c_char) {
        THEIR_WARNINGS.fetch_add(1, Ordering::SeqCst);
    }

    /// Another user of the library (Python's `mujoco`) installs its callbacks after ours:
    /// the next entry point puts ours back and keeps theirs for what is raised outside
    /// our calls, where a warning reaches them and not our record.
    #[test]
    fn callbacks_installed_by_someone_else_are_kept_for_their_calls() {
        let lib = crate::library::get().unwrap();
        crate::init().unwrap();
        // SAFETY: the library's callback globals, written as `install` writes them; no
        // other test of this binary calls into MuJoCo meanwhile.
        unsafe {
            *lib.user_error = Some(their_error);
            *lib.user_warning = Some(their_warning);
        }
        crate::init().unwrap();
        let addr = |c: Callback| c.map(|f| f as usize);
        // SAFETY: as above, read.
        let now = unsafe { (*lib.user_error, *lib.user_warning) };
        assert_eq!(addr(now.0), addr(Some(on_error)));
        assert_eq!(addr(now.1), addr(Some(on_warning)));
        let previous = *PREVIOUS.lock().unwrap();
        assert_eq!(addr(previous.0), addr(Some(their_error)));
        assert_eq!(addr(previous.1), addr(Some(their_warning)));
        let msg = c"a warning".as_ptr();
        on_warning(msg);
        assert_eq!(THEIR_WARNINGS.load(Ordering::SeqCst), 1);
        assert_eq!(take_warning(), None);
        catching(|| on_warning(msg)).unwrap();
        assert_eq!(THEIR_WARNINGS.load(Ordering::SeqCst), 1);
        assert_eq!(take_warning().as_deref(), Some("a warning"));
        *PREVIOUS.lock().unwrap() = (None, None);
    }
}
