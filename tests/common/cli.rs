//! Running the `modevo` binary from integration tests.

use std::process::{Command, Output, Stdio};
use std::time::Duration;

/// Runs the built `modevo` binary with `args`.
pub fn modevo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_modevo"))
        .args(args)
        .output()
        .expect("run modevo")
}

/// stdout and stderr as text.
pub fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into(),
        String::from_utf8_lossy(&o.stderr).into(),
    )
}

/// Asserts success (printing both streams otherwise) and returns stdout.
pub fn ok(o: &Output) -> String {
    let (out, err) = text(o);
    assert!(
        o.status.success(),
        "status {:?}\nstdout: {out}\nstderr: {err}",
        o.status
    );
    out
}

/// Exit code 1, `needle` in stderr, and no panic or backtrace.
pub fn assert_clean_failure(o: &Output, needle: &str) {
    let (out, err) = text(o);
    assert_eq!(o.status.code(), Some(1), "stdout: {out}\nstderr: {err}");
    assert!(
        err.contains(needle),
        "stderr should mention {needle:?}: {err}"
    );
    assert!(
        !err.contains("panicked") && !err.contains("backtrace"),
        "{err}"
    );
}

/// Starts `modevo args…` and kills it with SIGKILL after `after`; whether it had ended.
pub fn kill_after(args: &[&str], after: Duration) -> bool {
    let mut child = Command::new(env!("CARGO_BIN_EXE_modevo"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(after);
    let done = child.try_wait().unwrap().is_some();
    let _ = child.kill(); // SIGKILL
    let _ = child.wait();
    done
}
