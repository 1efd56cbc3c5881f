//! The tools some tests need beyond cargo, and the one way a test says one is missing: it
//! fails, naming the tool and what installs it. No test skips for a missing tool, so a
//! green `make test` (which runs `scripts/install-deps.sh` first) means every test ran.
//! Also the one switch that rewrites golden files, refused under CI.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// Fails the test: `tool` is missing (`why`), and `scripts/install-deps.sh` installs it.
#[track_caller]
pub fn missing(tool: &str, why: &str) -> ! {
    panic!("missing tool: {tool} ({why}); `scripts/install-deps.sh` (or `make deps`) installs it")
}

/// The first of `names` that is a file in a folder of PATH.
pub fn on_path(names: &[&str]) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .flat_map(|d| names.iter().map(move |n| d.join(n)))
        .find(|p| p.is_file())
}

/// `name` on PATH, or the test fails naming it (`package`: what provides it).
#[track_caller]
pub fn require(name: &str, package: &str) -> PathBuf {
    match on_path(&[name]) {
        Some(p) => p,
        None => missing(name, &format!("{package}; not on PATH")),
    }
}

/// Runs `python -c code`: Ok(stdout) on success, else why not.
fn python_says(python: &Path, code: &str) -> Result<String, String> {
    match Command::new(python).args(["-c", code]).output() {
        Ok(o) if o.status.success() => Ok(String::from_utf8_lossy(&o.stdout).trim().into()),
        Ok(o) => Err(String::from_utf8_lossy(&o.stderr)
            .lines()
            .last()
            .unwrap_or("it failed")
            .trim()
            .to_string()),
        Err(e) => Err(format!("does not run: {e}")),
    }
}

/// `python3` of PATH, which imports current MuJoCo's Python package `mujoco` (PyPI) and
/// numpy, or the test fails saying so.
#[track_caller]
pub fn python_with_mujoco() -> &'static Path {
    static PROBE: OnceLock<Result<String, String>> = OnceLock::new();
    let python = Path::new("python3");
    let probe = PROBE.get_or_init(|| python_says(python, "import mujoco, numpy"));
    if let Err(why) = probe {
        missing(
            "Python's `mujoco` and `numpy` (PyPI) on python3",
            &format!("python3 -c 'import mujoco, numpy': {why}"),
        );
    }
    python
}

/// The current MuJoCo version modevo pins (`crates/mujoco4/MUJOCO_VERSION`: the engine
/// `mujoco-4` and the `mujoco` wheel the install script installs).
pub fn pinned_mujoco() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/mujoco4/MUJOCO_VERSION"),
    )
    .expect("crates/mujoco4/MUJOCO_VERSION")
    .trim()
    .to_owned()
}

/// `python3` of PATH with the pinned current MuJoCo ([`pinned_mujoco`]) and numpy, or the
/// test fails saying so.
#[track_caller]
pub fn python_with_pinned_mujoco() -> &'static Path {
    let python = python_with_mujoco();
    let pin = pinned_mujoco();
    match python_says(python, "import mujoco; print(mujoco.__version__)") {
        Ok(v) if v == pin => python,
        Ok(v) => missing(
            &format!("the pinned `mujoco=={pin}` on python3"),
            &format!("python3 has mujoco {v}"),
        ),
        Err(why) => missing(&format!("the pinned `mujoco=={pin}` on python3"), &why),
    }
}

/// A Python that imports MuJoCo 2.2.2, modevo's engine: `$MODEVO_MUJOCO222_PYTHON`, else
/// .venv-mujoco222/bin/python (scripts/mujoco222-env.sh, run by install-deps.sh), or the
/// test fails saying so.
#[track_caller]
pub fn mujoco_222_python() -> PathBuf {
    let python = match std::env::var_os("MODEVO_MUJOCO222_PYTHON") {
        Some(p) => PathBuf::from(p),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv-mujoco222/bin/python"),
    };
    match python_says(&python, "import mujoco, numpy; print(mujoco.__version__)") {
        Ok(v) if v == "2.2.2" => python,
        Ok(v) => missing(
            "MuJoCo 2.2.2's Python package (`mujoco==2.2.2`)",
            &format!("{} has mujoco {v}", python.display()),
        ),
        Err(why) => missing(
            "MuJoCo 2.2.2's Python package (`mujoco==2.2.2`)",
            &format!("{}: {why}", python.display()),
        ),
    }
}

/// Whether to rewrite the golden files instead of comparing with them: `MODEVO_BLESS` is
/// set. Under CI (`CI` set) that fails the test instead: CI compares, it never accepts.
#[track_caller]
pub fn bless() -> bool {
    if std::env::var_os("MODEVO_BLESS").is_none() {
        return false;
    }
    if let Some(ci) = std::env::var_os("CI") {
        panic!(
            "MODEVO_BLESS is set under CI (CI={}): blessing (rewriting the golden files) is \
             not allowed under CI; bless locally and commit the files",
            ci.to_string_lossy()
        );
    }
    true
}
