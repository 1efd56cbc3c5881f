//! Generates the MuJoCo 2.2 FFI bindings with bindgen and links `libmujoco`.
//!
//! Looks for the headers in `$MUJOCO_INCLUDE_DIR` (default `/usr/include`, where Debian's
//! `libmujoco-dev` puts `mujoco/mujoco.h`) and the library in `$MUJOCO_LIB_DIR` (default: the
//! system linker path). A missing header or libclang stops the build with one sentence that
//! names the package to install, not a bindgen backtrace.
//!
//! With the `render` feature (on by default) it also links `libOSMesa` (Debian's
//! `libosmesa6-dev`, looked for in `$OSMESA_LIB_DIR` or the usual library folders), the
//! software OpenGL that `crates/mujoco22/src/render.rs` renders into without a display.

use std::env;
use std::path::PathBuf;
use std::process::exit;

fn fail(msg: &str) -> ! {
    // cargo shows build-script stderr on failure; keep it to one readable paragraph.
    eprintln!("\nerror: {msg}\n");
    exit(1);
}

fn main() {
    println!("cargo:rerun-if-env-changed=MUJOCO_INCLUDE_DIR");
    println!("cargo:rerun-if-env-changed=MUJOCO_LIB_DIR");
    println!("cargo:rerun-if-changed=build.rs");

    let include_dir =
        PathBuf::from(env::var("MUJOCO_INCLUDE_DIR").unwrap_or_else(|_| "/usr/include".into()));
    let header = include_dir.join("mujoco").join("mujoco.h");
    if !header.is_file() {
        fail(&format!(
            "MuJoCo headers not found at {}: install Debian's `libmujoco-dev` \
             (`scripts/install-deps.sh` does it) or set MUJOCO_INCLUDE_DIR to the folder that holds mujoco/mujoco.h.",
            header.display()
        ));
    }
    println!("cargo:rerun-if-changed={}", header.display());

    if let Ok(lib_dir) = env::var("MUJOCO_LIB_DIR") {
        println!("cargo:rustc-link-search=native={lib_dir}");
    }
    println!("cargo:rustc-link-lib=dylib=mujoco");
    if env::var_os("CARGO_FEATURE_RENDER").is_some() {
        link_osmesa();
    }

    if clang_sys_missing() {
        fail(
            "libclang was not found, and bindgen needs it to read the MuJoCo headers: install Debian's \
             `libclang-dev` (`scripts/install-deps.sh` does it) or set LIBCLANG_PATH.",
        );
    }

    let bindings = bindgen::Builder::default()
        .header(header.to_string_lossy())
        .clang_arg(format!("-I{}", include_dir.display()))
        .allowlist_function("mj_.*")
        .allowlist_function("mju_.*")
        .allowlist_function("mjv_.*")
        .allowlist_function("mjr_.*")
        .allowlist_type("mj.*")
        .allowlist_var("mj.*")
        .rustified_enum("mjt.*")
        .override_abi(bindgen::Abi::CUnwind, "mj.*")
        .derive_default(true)
        .layout_tests(true)
        .generate_comments(false)
        .generate();
    let bindings = match bindings {
        Ok(b) => b,
        Err(e) => fail(&format!(
            "bindgen could not read the MuJoCo headers in {} ({e}): check that `libmujoco-dev` 2.2 and `libclang-dev` are installed.",
            include_dir.display()
        )),
    };
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    if let Err(e) = bindings.write_to_file(out.join("mujoco_bindings.rs")) {
        fail(&format!("could not write the MuJoCo bindings: {e}"));
    }
}

/// Links libOSMesa for the `render` feature, or stops with one sentence naming the package.
fn link_osmesa() {
    println!("cargo:rerun-if-env-changed=OSMESA_LIB_DIR");
    let custom = env::var("OSMESA_LIB_DIR").ok();
    let mut dirs: Vec<String> = custom.iter().cloned().collect();
    dirs.extend(
        [
            "/usr/lib/x86_64-linux-gnu",
            "/usr/lib/aarch64-linux-gnu",
            "/usr/lib64",
            "/usr/lib",
            "/usr/local/lib",
        ]
        .map(String::from),
    );
    // The unversioned libOSMesa.so (from the -dev package) is what the linker needs.
    if !dirs
        .iter()
        .any(|d| std::path::Path::new(d).join("libOSMesa.so").exists())
    {
        fail(
            "libOSMesa.so was not found, and the `render` feature needs it for headless rendering: \
             install Debian's `libosmesa6-dev` (`scripts/install-deps.sh` does it), set OSMESA_LIB_DIR, \
             or build with `--no-default-features` to leave rendering out.",
        );
    }
    if let Some(d) = custom {
        println!("cargo:rustc-link-search=native={d}");
    }
    println!("cargo:rustc-link-lib=dylib=OSMesa");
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
