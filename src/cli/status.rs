//! `modevo status EXP_DIR`: where each run of an experiment stands, e.g. the run folders
//! of a Slurm job array (docs/cluster.md), as `experiment::health` reads it, printed as a
//! table or JSON.

use super::Outcome;
use anyhow::Result;
use clap::Args;
use modevo::experiment::health::{health, Health, RunHealth};
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub(crate) struct StatusArgs {
    /// An experiment folder holding run folders (run_000/, run_001/, ...), or one run folder.
    dir: PathBuf,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

/// "42 s", "7 min", "3.5 h", "2.0 d".
fn age(seconds: f64) -> String {
    if seconds < 120.0 {
        format!("{seconds:.0} s")
    } else if seconds < 7200.0 {
        format!("{:.0} min", seconds / 60.0)
    } else if seconds < 172_800.0 {
        format!("{:.1} h", seconds / 3600.0)
    } else {
        format!("{:.1} d", seconds / 86_400.0)
    }
}

fn opt<T: std::fmt::Display>(x: Option<T>) -> String {
    x.map_or_else(|| "-".into(), |v| v.to_string())
}

fn metres(x: Option<f64>) -> String {
    x.map_or_else(|| "-".into(), |v| format!("{v:.3}"))
}

/// How `table` names a run folder: its name, with its condition's in a study
/// (`paper/run_000`).
fn folder_label(e: &Health, r: &RunHealth) -> String {
    Path::new(&r.dir)
        .strip_prefix(&e.dir)
        .ok()
        .filter(|p| p.components().count() > 0)
        .map_or_else(
            || {
                Path::new(&r.dir)
                    .file_name()
                    .map_or_else(|| r.dir.clone(), |n| n.to_string_lossy().into_owned())
            },
            |p| p.display().to_string(),
        )
}

fn table(e: &Health) -> String {
    let w = e
        .run_states
        .iter()
        .map(|r| folder_label(e, r).chars().count())
        .fold(9, usize::max);
    let mut out = format!(
        "{:<w$} {:>4} {:>11}  {:<11} {:<34} {:>10} {:>10} {:>8}\n",
        "folder", "run", "generation", "state", "last checkpoint", "best dis", "best rem", "HV"
    );
    for r in &e.run_states {
        let folder = folder_label(e, r);
        let state = r.state();
        let checkpoint = match (&r.checkpoint_time, r.checkpoint_age_s) {
            (Some(t), Some(a)) => format!("{t} ({} ago)", age(a)),
            _ => "none yet".into(),
        };
        out.push_str(&format!(
            "{folder:<w$} {:>4} {:>11}  {state:<11} {checkpoint:<34} {:>10} {:>10} {:>8}\n",
            opt(r.run_index),
            format!("{}/{}", opt(r.generation), opt(r.generations)),
            metres(r.best_dis),
            metres(r.best_rem),
            r.hypervolume
                .map_or_else(|| "-".into(), |v| format!("{v:.4}")),
        ));
        if let Some(p) = &r.problem {
            out.push_str(&format!("          problem: {p}\n"));
        }
        for a in &r.amendments {
            out.push_str(&format!("          amended: {a}\n"));
        }
    }
    let pct = if e.generations_total > 0 {
        100.0 * e.generations_done as f64 / e.generations_total as f64
    } else {
        0.0
    };
    if let Some(p) = &e.study_problem {
        out.push_str(&format!("study problem: {p}\n"));
    }
    for a in &e.study_amendments {
        out.push_str(&format!("study amended: {a}\n"));
    }
    out.push_str(&format!(
        "{} of {} runs finished; {}/{} generations ({pct:.0}%) in {}\n",
        e.finished, e.runs, e.generations_done, e.generations_total, e.dir
    ));
    out
}

pub(crate) fn run(a: StatusArgs) -> Result<Outcome> {
    let e = health(&a.dir)?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&e).expect("status serialises")
        );
    } else {
        print!("{}", table(&e));
    }
    Ok(if e.has_problem() {
        Outcome::Problem
    } else {
        Outcome::Ok
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ages_read_naturally() {
        assert_eq!(age(42.0), "42 s");
        assert_eq!(age(600.0), "10 min");
        assert_eq!(age(3.0 * 3600.0), "3.0 h");
        assert_eq!(age(3.0 * 86_400.0), "3.0 d");
    }

    #[test]
    fn an_unreadable_folder_shows_in_the_table() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("run_000")).unwrap();
        assert!(table(&health(dir.path()).unwrap()).contains("unreadable"));
    }
}
