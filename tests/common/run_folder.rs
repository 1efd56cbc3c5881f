//! What must be identical between two run folders with the same results.

use modevo::config::Config;
use modevo::experiment::{Run, RunStatus};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use super::in_pool;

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

/// `text` parsed, with racing on or off.
pub fn config(text: &str, racing: bool) -> Config {
    let mut c = Config::from_toml(text, "test").unwrap();
    c.experiment.racing = racing;
    c
}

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

/// (runs_simulated, runs_skipped) of every generation.
pub fn costs(dir: &Path) -> Vec<(u64, u64)> {
    std::fs::read_to_string(dir.join("generations.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let n = f.len();
            (f[n - 2].parse().unwrap(), f[n - 1].parse().unwrap())
        })
        .collect()
}

/// Run folders of `text` with racing off (2 threads) and on (each of `threads`) are
/// identical but for the run counts, and racing saved runs; with `cuts`, some of them by
/// stopping offspring early (without, only by reusing identical robots).
pub fn on_and_off_identical(text: &str, threads: &[usize], cuts: bool) {
    let t = tempfile::tempdir().unwrap();
    let off = t.path().join("off");
    in_pool(2, || full_run(&config(text, false), &off));
    let reference = run_results(&off, false);
    let on: Vec<_> = threads
        .iter()
        .map(|&n| {
            let dir = t.path().join(format!("on{n}"));
            in_pool(n, || full_run(&config(text, true), &dir));
            assert_eq!(reference, run_results(&dir, false), "racing, {n} threads");
            dir
        })
        .collect();
    // Racing only moves runs from simulated to skipped, generation by generation.
    let (c_off, c_on) = (costs(&off), costs(&on[0]));
    for dir in &on[1..] {
        assert_eq!(c_on, costs(dir));
    }
    for (g, (a, b)) in c_off.iter().zip(&c_on).enumerate() {
        assert_eq!(a.1, 0, "generation {g}: nothing is skipped without racing");
        assert_eq!(a.0, b.0 + b.1, "generation {g}: off {a:?}, on {b:?}");
    }
    if !cuts {
        return;
    }
    let skipped: u64 = c_on.iter().map(|c| c.1).sum();
    assert!(skipped > 0, "racing saved no run: {c_on:?}");
    // costs.jsonl says where the savings came from.
    let lines = std::fs::read_to_string(on[0].join("costs.jsonl")).unwrap();
    let v: Vec<serde_json::Value> = lines
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(
        v.len(),
        c_on.len(),
        "one line per generation, the first included"
    );
    let cut: u64 = v
        .iter()
        .flat_map(|l| l["cut_after"].as_array().unwrap().clone())
        .map(|x| x.as_u64().unwrap())
        .sum();
    assert!(cut > 0, "no offspring was stopped early: {lines}");
}
