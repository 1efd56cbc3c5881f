//! Finds the pinned MuJoCo (the `mujoco` Python wheel), generates its FFI with bindgen, and
//! bakes the library's path into the crate. Nothing is linked: the library is opened at run
//! time (src/library.rs), because MuJoCo 2.2 (crates/mujoco22, linked with `-lmujoco`)
//! exports the same symbol names into the same process.
//!
//! * The version is pinned in one place, `MUJOCO_VERSION` beside this file (e.g. `4.2.0`).
//! * The package folder (the one holding `include/mujoco/mujoco.h` and
//!   `libmujoco.so.<version>`) is `$MODEVO_MUJOCO4_DIR`, or else where
//!   `python3 -c 'import mujoco'` finds the wheel. Its headers must be the pinned version's.
//! * The library's path is baked in as `MODEVO_MUJOCO4_BAKED_LIBRARY` (read with `env!`);
//!   at run time `$MODEVO_MUJOCO4_LIBRARY` overrides it.
//!
//! A missing or mismatched wheel, or a missing libclang, stops the build with one sentence
//! that says what to install, not a bindgen backtrace. (The crate is a default member of
//! the workspace, so a plain `cargo build` at the root needs the wheel too.)

use std::env;
use std::path::{Path, PathBuf};
use std::process::{exit, Command};

fn fail(msg: &str) -> ! {
    // cargo shows build-script stderr on failure; keep it to one readable paragraph.
    eprintln!("\nerror: {msg}\n");
    exit(1);
}

/// The functions the safe layer calls; bindgen makes a table of exactly these, resolved
/// with dlsym when the library is opened (all of them must be there).
const FUNCTIONS: &[&str] = &[
    "mj_version",
    "mj_versionString",
    "mju_getLogConfig",
    "mju_setLogConfig",
    "mj_defaultVFS",
    "mj_addBufferVFS",
    "mj_deleteVFS",
    "mj_loadXML",
    "mj_copyModel",
    "mj_deleteModel",
    "mj_makeData",
    "mj_copyData",
    "mj_resetData",
    "mj_deleteData",
    "mj_step",
    "mj_forward",
    "mj_solveM",
    "mj_stateSize",
    "mj_getState",
    "mj_setState",
    "mj_name2id",
    "mj_id2name",
];

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=MUJOCO_VERSION");
    println!("cargo:rerun-if-env-changed=MODEVO_MUJOCO4_DIR");

    let manifest = PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let pin = match std::fs::read_to_string(manifest.join("MUJOCO_VERSION")) {
        Ok(s) => s.trim().to_owned(),
        Err(e) => fail(&format!(
            "cannot read crates/mujoco4/MUJOCO_VERSION, the pinned MuJoCo version: {e}"
        )),
    };
    let Some(number) = version_number(&pin) else {
        fail(&format!(
            "crates/mujoco4/MUJOCO_VERSION holds {pin:?}, not a version like 4.2.0"
        ))
    };
    let install = format!(
        "`pip install mujoco=={pin}`, or set MODEVO_MUJOCO4_DIR to the folder that holds \
         include/mujoco/mujoco.h and libmujoco.so.{pin}"
    );

    let dir = match env::var_os("MODEVO_MUJOCO4_DIR") {
        Some(d) => PathBuf::from(d),
        None => wheel_dir(&pin, &install),
    };
    let include = dir.join("include");
    let header = include.join("mujoco").join("mujoco.h");
    let library = dir.join(format!("libmujoco.so.{pin}"));
    if !header.is_file() || !library.is_file() {
        fail(&format!(
            "MuJoCo {pin} is not in {} (no {}): run {install}.",
            dir.display(),
            if header.is_file() {
                library.display()
            } else {
                header.display()
            }
        ));
    }
    match header_version(&header) {
        Some(v) if v == number => {}
        found => fail(&format!(
            "the MuJoCo headers in {} are version {}, not the pinned {pin} ({number}): run {install}.",
            include.display(),
            found.map_or("unknown".into(), |v| v.to_string())
        )),
    }
    println!("cargo:rerun-if-changed={}", header.display());
    let library = library.canonicalize().unwrap_or(library);
    println!(
        "cargo:rustc-env=MODEVO_MUJOCO4_BAKED_LIBRARY={}",
        library.display()
    );
    println!("cargo:rustc-env=MODEVO_MUJOCO4_PIN={pin}");

    if clang_sys_missing() {
        fail(
            "libclang was not found, and bindgen needs it to read the MuJoCo headers: install Debian's \
             `libclang-dev` (`scripts/install-deps.sh` does it) or set LIBCLANG_PATH.",
        );
    }

    let mut builder = bindgen::Builder::default()
        .header(header.to_string_lossy())
        .clang_arg(format!("-I{}", include.display()))
        // A table of function pointers filled by dlsym, never a link-time reference.
        .dynamic_library_name("MujocoLib")
        .dynamic_link_require_all(true)
        .allowlist_type("mjtObj")
        .allowlist_type("mjtWarning")
        .allowlist_type("mjtState")
        .rustified_enum("mjt.*")
        // mju_error's handler unwinds (a Rust panic) out through these calls.
        .override_abi(bindgen::Abi::CUnwind, "mj.*")
        .derive_default(true)
        .layout_tests(true)
        .generate_comments(false);
    for f in FUNCTIONS {
        builder = builder.allowlist_function(f);
    }
    let bindings = match builder.generate() {
        Ok(b) => b,
        Err(e) => fail(&format!(
            "bindgen could not read the MuJoCo headers in {} ({e}): check the wheel (`pip install --force-reinstall mujoco=={pin}`) and `libclang-dev`.",
            include.display()
        )),
    };
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    if let Err(e) = bindings.write_to_file(out.join("mujoco4_bindings.rs")) {
        fail(&format!("could not write the MuJoCo bindings: {e}"));
    }
}

/// `4.2.0` → 4002000, MuJoCo's `mjVERSION_HEADER` / `mj_version()` encoding.
fn version_number(v: &str) -> Option<i64> {
    let parts: Vec<i64> = v
        .split('.')
        .map(|p| p.parse().ok().filter(|n| (0..1000).contains(n)))
        .collect::<Option<_>>()?;
    match parts[..] {
        [major, minor, patch] => Some(major * 1_000_000 + minor * 1000 + patch),
        _ => None,
    }
}

/// The wheel's package folder, as `python3` finds it; stops the build if it does not.
fn wheel_dir(pin: &str, install: &str) -> PathBuf {
    let probe = Command::new("python3")
        .args([
            "-c",
            "import mujoco, os; print(mujoco.__version__); print(os.path.dirname(mujoco.__file__))",
        ])
        .output();
    let out = match probe {
        Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout).into_owned(),
        Ok(_) => fail(&format!(
            "MuJoCo {pin} was not found (`python3 -c 'import mujoco'` failed): run {install}."
        )),
        Err(e) => fail(&format!(
            "MuJoCo {pin} was not found (python3 could not be run: {e}): run {install}."
        )),
    };
    let mut lines = out.lines().map(str::trim);
    let (version, dir) = (lines.next().unwrap_or(""), lines.next().unwrap_or(""));
    if version != pin {
        fail(&format!(
            "python3's mujoco is version {version} (in {dir}), not the pinned {pin}: run {install}."
        ));
    }
    PathBuf::from(dir)
}

/// `#define mjVERSION_HEADER 4002000` of mujoco.h.
fn header_version(header: &Path) -> Option<i64> {
    let text = std::fs::read_to_string(header).ok()?;
    text.lines().find_map(|l| {
        let rest = l.trim().strip_prefix("#define")?.trim();
        rest.strip_prefix("mjVERSION_HEADER")?.trim().parse().ok()
    })
}

/// True when no libclang shared library can be found where clang-sys would look.
fn clang_sys_missing() -> bool {
    if env::var_os("LIBCLANG_PATH").is_some() {
        return false;
    }
    let dirs = [
        "/usr/lib/llvm-14/lib",
        "/usr/lib/llvm-15/lib",
        "/usr/lib/llvm-16/lib",
        "/usr/lib/x86_64-linux-gnu",
        "/usr/lib/aarch64-linux-gnu",
        "/usr/lib64",
        "/usr/lib",
        "/usr/local/lib",
    ];
    !dirs.iter().any(|d| {
        std::fs::read_dir(d)
            .map(|it| {
                it.flatten().any(|e| {
                    let n = e.file_name();
                    let n = n.to_string_lossy();
                    n.starts_with("libclang") && n.contains(".so") && !n.starts_with("libclang-cpp")
                })
            })
            .unwrap_or(false)
    })
}
