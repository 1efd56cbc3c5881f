//! Records the version of rapier3d-f64 that this build uses (from the workspace's
//! Cargo.lock) as `MODEVO_RAPIER_VERSION`, which run folders record as the engine version
//! of a Rapier run.

fn main() {
    let lock = concat!(env!("CARGO_MANIFEST_DIR"), "/../../Cargo.lock");
    println!("cargo:rerun-if-changed={lock}");
    let text = std::fs::read_to_string(lock).unwrap_or_default();
    let version = text
        .split("[[package]]")
        .find(|p| p.contains("name = \"rapier3d-f64\""))
        .and_then(|p| p.lines().find_map(|l| l.strip_prefix("version = ")))
        .map_or("unknown".to_owned(), |v| v.trim_matches('"').to_owned());
    println!("cargo:rustc-env=MODEVO_RAPIER_VERSION={version}");
}
