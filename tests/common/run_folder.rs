//! What must be identical between two run folders with the same results.

use modevo::config::Config;
use modevo::experiment::{Run, RunStatus};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// A run small enough for the test suite: 4 robots of ≤ 4 modules, 1 s evaluations, 3
/// generations.
pub fn tiny() -> Config {
    Config::from_toml(TINY_TOML, "tiny").unwrap()
}

/// [`tiny`] as TOML, for the CLI.
pub const TINY_TOML: &str = r#"
[experiment]
name = "tiny"
seed = 7
runs = 1
population = 4
generations = 3
[evaluation]
settle_time = 0.5
duration = 1.0
[development]
max_modules = 4
"#;

/// Creates run 0 of `config` in `dir` and runs it to the end.
pub fn full_run(config: &Config, dir: &Path) {
    let mut run = Run::create(config, 0, dir).unwrap();
    assert_eq!(
        run.advance(&AtomicBool::new(false), |_| {}).unwrap(),
        RunStatus::Finished
    );
}

/// Column of `wall_time_s` in `generations.csv`: the only one that varies between runs of
/// the same config and seed (the run counts after it vary only with `racing`).
const WALL: usize = 12;

/// Every result file of a run folder, named: `generations.csv` without its wall-time
/// column (and without the run counts unless `with_counts`), `fronts.jsonl`, the final
/// files, the last checkpoint and the exported robots (if the run finished).
pub fn run_results(dir: &Path, with_counts: bool) -> Vec<(String, String)> {
    let csv = std::fs::read_to_string(dir.join("generations.csv")).unwrap();
    let rows: Vec<String> = csv
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let keep = if with_counts { f.len() } else { WALL + 1 };
            f.iter()
                .enumerate()
                .filter(|&(k, _)| k != WALL && k < keep)
                .map(|(_, x)| *x)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect();
    let mut out = vec![("generations.csv".to_owned(), rows.join("\n"))];
    for f in [
        "fronts.jsonl",
        "final_population.json",
        "final_front.json",
        "checkpoint.json",
    ] {
        let text = std::fs::read_to_string(dir.join(f)).unwrap_or_else(|e| format!("{e}"));
        out.push((f.into(), text));
    }
    let mut robots = files_under(&dir.join("robots"));
    robots.sort();
    for p in robots {
        let name = p.strip_prefix(dir).unwrap().display().to_string();
        out.push((name, std::fs::read_to_string(&p).unwrap()));
    }
    out
}

fn files_under(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return vec![];
    };
    let mut out = Vec::new();
    for p in entries.flatten().map(|e| e.path()) {
        if p.is_dir() {
            out.extend(files_under(&p));
        } else {
            out.push(p);
        }
    }
    out
}
