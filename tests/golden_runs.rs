//! Golden run folders: the paper's protocol (and a robust, multi-mode variant of it) give
//! the same result files as the commit that introduced tasks, bit for bit. A fingerprint
//! (FNV-1a 64 of every result file, `generations.csv` without its wall-time column) is
//! kept in tests/golden/runs/; `MODEVO_BLESS=1 cargo test --release --test golden_runs`
//! rewrites it, which only a change that means to alter results may do (and says why);
//! under CI (`CI` set) a set `MODEVO_BLESS` fails the test instead.

mod common;

use common::run_folder::{full_run, run_results};
use modevo::config::Config;
use std::path::Path;

const PAPER: &str = r#"
[experiment]
name = "golden"
seed = 11
runs = 1
population = 6
generations = 3
[evaluation]
settle_time = 0.5
duration = 1.0
[development]
max_modules = 5
"#;

/// Robust evaluation (worst of 2), two failure modes and the toppling guard.
const ROBUST: &str = r#"
[experiment]
name = "golden-robust"
seed = 12
runs = 1
population = 6
generations = 2
[evaluation]
settle_time = 0.5
duration = 1.0
failure_modes = ["passive", "weak"]
replicates = 2
aggregate = "worst"
max_com_drop = 0.05
[development]
max_modules = 5
"#;

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// `name hash` per result file, and the CSV itself (readable when it differs).
fn fingerprint(dir: &Path) -> String {
    let mut out = String::new();
    for (name, text) in run_results(dir, true) {
        out.push_str(&format!("{name} {:016x}\n", fnv1a(text.as_bytes())));
        if name == "generations.csv" {
            for l in text.lines() {
                out.push_str(&format!("  {l}\n"));
            }
        }
    }
    out
}

fn check(name: &str, toml: &str) {
    // Asked before the run: under CI a set MODEVO_BLESS fails at once.
    let bless = common::tools::bless();
    let tmp = tempfile::tempdir().unwrap();
    let config = Config::from_toml(toml, name).unwrap();
    full_run(&config, tmp.path());
    let got = fingerprint(tmp.path());
    let file = Path::new("tests/golden/runs").join(format!("{name}.txt"));
    if bless {
        std::fs::write(&file, &got).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&file).unwrap();
    assert_eq!(
        got,
        want,
        "{name}: the run folder differs from {}",
        file.display()
    );
}

#[test]
fn the_paper_protocol_gives_the_golden_run_folder() {
    check("paper", PAPER);
}

#[test]
fn robust_multi_mode_evaluation_gives_the_golden_run_folder() {
    check("robust", ROBUST);
}
