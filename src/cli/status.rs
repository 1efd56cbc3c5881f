//! `modevo status EXP_DIR`: where each run of an experiment stands, e.g. the run folders
//! of a Slurm job array (docs/cluster.md): generation done of total, time of the last
//! checkpoint, finished or not, and the best distances of the last generation.
//!
//! It only reads the run folders, so it is safe while the runs are going, on any machine
//! that sees the shared file system.

use super::Outcome;
use anyhow::Result;
use clap::Args;
use modevo::experiment::{self, files, Start};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

#[derive(Args, Debug)]
pub(crate) struct StatusArgs {
    /// An experiment folder holding run folders (run_000/, run_001/, ...), or one run folder.
    dir: PathBuf,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

/// One run folder as `status` reports it; `None` where the folder does not tell yet.
#[derive(Debug, Default, PartialEq, Serialize)]
struct RunState {
    dir: String,
    run_index: Option<usize>,
    /// Last generation in generations.csv (0 = the random initial population).
    generation: Option<usize>,
    /// Generations the run's config asks for.
    generations: Option<usize>,
    /// final_front.json written and every generation done.
    finished: bool,
    /// Modification time of checkpoint.json, RFC 3339 UTC.
    checkpoint_time: Option<String>,
    checkpoint_age_s: Option<f64>,
    evaluations: Option<u64>,
    hypervolume: Option<f64>,
    best_dis: Option<f64>,
    best_rem: Option<f64>,
    /// Why the folder could not be read, if it could not.
    problem: Option<String>,
    /// The problem is an edit since modevo wrote the folder (`resume` refuses it).
    edited: bool,
    /// The problem is one `resume` repairs (a lost checkpoint).
    repairable: bool,
    /// A run of a study that has not started yet (its folder does not exist): not a
    /// problem.
    not_started: bool,
    /// Edits accepted with `resume --accept-edits`, and the sealing of an older folder
    /// (run.json's `amendments`), one line each.
    amendments: Vec<String>,
}

#[derive(Debug, Serialize)]
struct ExperimentState {
    dir: String,
    runs: usize,
    finished: usize,
    generations_done: usize,
    generations_total: usize,
    /// A study folder that differs from its seal (study.json), or cannot be read.
    study_problem: Option<String>,
    /// The study seal's amendments, one line each.
    study_amendments: Vec<String>,
    run_states: Vec<RunState>,
}

/// The run folders under `dir`: itself if it holds run.json, else its children that hold
/// run.json or are named run_* (a run_* folder without run.json is reported as a problem).
fn run_dirs(dir: &Path) -> Result<Vec<PathBuf>> {
    if modevo::study::is_study_folder(dir) {
        // A study: every condition's run folders, condition by condition.
        let Ok(record) = modevo::study::read_record(dir) else {
            return Ok(Vec::new()); // reported as the study's problem
        };
        let mut v = Vec::new();
        for c in &record.conditions {
            let cdir = dir.join(c);
            for r in 0..record.runs {
                v.push(cdir.join(modevo::experiment::run_folder_name(r)));
            }
        }
        return Ok(v);
    }
    Ok(modevo::experiment::folders::discover(dir)?.all())
}

fn read_run(dir: &Path, now: SystemTime) -> RunState {
    let mut s = RunState {
        dir: dir.display().to_string(),
        ..RunState::default()
    };
    if !dir.exists()
        && dir
            .parent()
            .and_then(Path::parent)
            .is_some_and(modevo::study::is_study_folder)
    {
        s.not_started = true;
        return s;
    }
    if let Err(problem) = fill(&mut s, dir, now) {
        s.problem = Some(problem);
    }
    s
}

fn fill(s: &mut RunState, dir: &Path, now: SystemTime) -> Result<(), String> {
    // Read as `modevo resume` would, changing nothing (docs/runs.md).
    let ins = experiment::inspect(dir).map_err(|e| e.to_string())?;
    s.run_index = Some(ins.info.run_index);
    s.generations = Some(ins.config.experiment.generations);
    s.amendments = ins.info.amendments.iter().map(|a| a.describe()).collect();
    if let Ok(t) = std::fs::metadata(dir.join("checkpoint.json")).and_then(|m| m.modified()) {
        s.checkpoint_time = Some(files::utc_string(t));
        s.checkpoint_age_s = Some(now.duration_since(t).map_or(0.0, |d| d.as_secs_f64()));
    }
    let h = &ins.history;
    if let Some(row) = h.rows.last() {
        s.generation = Some(row.generation);
        s.evaluations = Some(row.evaluations);
        s.hypervolume = Some(row.hypervolume);
        s.best_dis = Some(row.best_dis);
        s.best_rem = Some(row.best_rem);
    }
    if let Some(problem) = h.problem() {
        return Err(format!("damaged history: {problem}"));
    }
    if !ins.edits.is_empty() {
        s.edited = true;
        return Err(format!(
            "edited since modevo wrote it: {} (`modevo resume` refuses it; `--accept-edits` \
             continues with the edits and records them)",
            modevo::experiment::record::summary(&ins.edits)
        ));
    }
    // A run in its first generation has no checkpoint yet: that is no problem.
    let first_generation = matches!(ins.start, Start::Fresh) && h.whole() == 0;
    if let Some(repair) = ins.repair.filter(|_| !first_generation) {
        s.repairable = true;
        return Err(format!("`modevo resume` would repair it: {repair}"));
    }
    s.finished = dir.join("final_front.json").exists()
        && matches!(&ins.start, Start::Checkpoint(c) if c.generation == ins.config.experiment.generations)
        && s.generation == Some(ins.config.experiment.generations);
    Ok(())
}

fn experiment_state(dir: &Path) -> Result<ExperimentState> {
    let now = SystemTime::now();
    let run_states: Vec<RunState> = run_dirs(dir)?.iter().map(|d| read_run(d, now)).collect();
    let (mut study_problem, mut study_amendments) = (None, Vec::new());
    if modevo::study::is_study_folder(dir) {
        match modevo::study::inspect(dir) {
            Ok(c) => {
                study_amendments = c.amendments;
                if !c.edits.is_empty() {
                    study_problem = Some(format!(
                        "edited since modevo wrote it: {} (`modevo resume` refuses it; \
                         `--accept-edits` continues with the edits and records them)",
                        modevo::experiment::record::summary(&c.edits)
                    ));
                }
            }
            Err(e) => {
                study_problem = Some(format!(
                    "{e} (`modevo resume {}` completes a study folder that was stopped in \
                     its first second)",
                    dir.display()
                ))
            }
        }
    }
    Ok(ExperimentState {
        study_problem,
        study_amendments,
        dir: dir.display().to_string(),
        runs: run_states.len(),
        finished: run_states.iter().filter(|r| r.finished).count(),
        generations_done: run_states.iter().filter_map(|r| r.generation).sum(),
        generations_total: run_states.iter().filter_map(|r| r.generations).sum(),
        run_states,
    })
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
fn folder_label(e: &ExperimentState, r: &RunState) -> String {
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

fn table(e: &ExperimentState) -> String {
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
        let state = if r.not_started {
            "not started"
        } else if r.edited {
            "edited"
        } else if r.repairable {
            "to repair"
        } else if r.problem.is_some() {
            "unreadable"
        } else if r.finished {
            "finished"
        } else {
            "unfinished"
        };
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
    let e = experiment_state(&a.dir)?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&e).expect("status serialises")
        );
    } else {
        print!("{}", table(&e));
    }
    Ok(
        if e.study_problem.is_some() || e.run_states.iter().any(|r| r.problem.is_some()) {
            Outcome::Problem
        } else {
            Outcome::Ok
        },
    )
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
    fn a_run_folder_without_run_json_is_a_problem_not_a_failure() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("run_000")).unwrap();
        let e = experiment_state(dir.path()).unwrap();
        assert_eq!(e.runs, 1);
        assert!(e.run_states[0]
            .problem
            .as_deref()
            .unwrap()
            .contains("run.json"));
        assert!(table(&e).contains("unreadable"));
    }

    #[test]
    fn an_empty_folder_is_refused_clearly() {
        let dir = tempfile::tempdir().unwrap();
        let err = experiment_state(dir.path()).unwrap_err().to_string();
        assert!(err.contains("nor an experiment folder"), "{err}");
    }
}
