//! The health of run folders (`modevo status`, docs/cluster.md): where each run of an
//! experiment or a study stands — generation done of total, time of the last checkpoint,
//! finished or not, the best distances of the last generation — and what is wrong with a
//! folder that `modevo resume` would refuse or repair.
//!
//! It only reads the run folders, so it is safe while the runs are going, on any machine
//! that sees the shared file system.

use super::folders::FoldersError;
use super::{files, Start};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// One run folder as `status` reports it; `None` where the folder does not tell yet.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RunHealth {
    pub dir: String,
    pub run_index: Option<usize>,
    /// Last generation in generations.csv (0 = the random initial population).
    pub generation: Option<usize>,
    /// Generations the run's config asks for.
    pub generations: Option<usize>,
    /// final_front.json written and every generation done.
    pub finished: bool,
    /// Modification time of checkpoint.json, RFC 3339 UTC.
    pub checkpoint_time: Option<String>,
    pub checkpoint_age_s: Option<f64>,
    pub evaluations: Option<u64>,
    pub hypervolume: Option<f64>,
    pub best_dis: Option<f64>,
    pub best_rem: Option<f64>,
    /// Why the folder could not be read, if it could not.
    pub problem: Option<String>,
    /// The problem is an edit since modevo wrote the folder (`resume` refuses it).
    pub edited: bool,
    /// The problem is one `resume` repairs (a lost checkpoint).
    pub repairable: bool,
    /// A run of a study that has not started yet (its folder does not exist): not a
    /// problem.
    pub not_started: bool,
    /// Edits accepted with `resume --accept-edits`, and the sealing of an older folder
    /// (run.json's `amendments`), one line each.
    pub amendments: Vec<String>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Health {
    pub dir: String,
    pub runs: usize,
    pub finished: usize,
    pub generations_done: usize,
    pub generations_total: usize,
    /// A study folder that differs from its seal (study.json), or cannot be read.
    pub study_problem: Option<String>,
    /// The study seal's amendments, one line each.
    pub study_amendments: Vec<String>,
    pub run_states: Vec<RunHealth>,
}

/// The run folders under `dir`: itself if it holds run.json, else its children that hold
/// run.json or are named run_* (a run_* folder without run.json is reported as a problem).
fn run_dirs(dir: &Path) -> Result<Vec<PathBuf>, FoldersError> {
    if crate::study::is_study_folder(dir) {
        // A study: every condition's run folders, condition by condition.
        let Ok(record) = crate::study::read_record(dir) else {
            return Ok(Vec::new()); // reported as the study's problem
        };
        let mut v = Vec::new();
        for c in &record.conditions {
            let cdir = dir.join(c);
            for r in 0..record.runs {
                v.push(cdir.join(crate::experiment::run_folder_name(r)));
            }
        }
        return Ok(v);
    }
    Ok(super::folders::discover(dir)?.all())
}

fn read_run(dir: &Path, now: SystemTime) -> RunHealth {
    let mut s = RunHealth {
        dir: dir.display().to_string(),
        ..RunHealth::default()
    };
    if !dir.exists()
        && dir
            .parent()
            .and_then(Path::parent)
            .is_some_and(crate::study::is_study_folder)
    {
        s.not_started = true;
        return s;
    }
    if let Err(problem) = fill(&mut s, dir, now) {
        s.problem = Some(problem);
    }
    s
}

fn fill(s: &mut RunHealth, dir: &Path, now: SystemTime) -> Result<(), String> {
    // Read as `modevo resume` would, changing nothing (docs/runs.md).
    let ins = super::inspect(dir).map_err(|e| e.to_string())?;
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
            crate::experiment::record::summary(&ins.edits)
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

/// Where every run under `dir` stands: an experiment folder's runs, a study's runs
/// condition by condition (those not started yet included), or one run folder. Only reads.
pub fn health(dir: &Path) -> Result<Health, FoldersError> {
    let now = SystemTime::now();
    let run_states: Vec<RunHealth> = run_dirs(dir)?.iter().map(|d| read_run(d, now)).collect();
    let (mut study_problem, mut study_amendments) = (None, Vec::new());
    if crate::study::is_study_folder(dir) {
        match crate::study::inspect(dir) {
            Ok(c) => {
                study_amendments = c.amendments;
                if !c.edits.is_empty() {
                    study_problem = Some(format!(
                        "edited since modevo wrote it: {} (`modevo resume` refuses it; \
                         `--accept-edits` continues with the edits and records them)",
                        crate::experiment::record::summary(&c.edits)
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
    Ok(Health {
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

impl RunHealth {
    /// The one-word state `status` shows: "not started", "edited", "to repair",
    /// "unreadable", "finished" or "unfinished".
    pub fn state(&self) -> &'static str {
        if self.not_started {
            "not started"
        } else if self.edited {
            "edited"
        } else if self.repairable {
            "to repair"
        } else if self.problem.is_some() {
            "unreadable"
        } else if self.finished {
            "finished"
        } else {
            "unfinished"
        }
    }
}

impl Health {
    /// Whether any folder has a problem (then `status` exits with 2).
    pub fn has_problem(&self) -> bool {
        self.study_problem.is_some() || self.run_states.iter().any(|r| r.problem.is_some())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_folder_without_run_json_is_a_problem_not_a_failure() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("run_000")).unwrap();
        let e = health(dir.path()).unwrap();
        assert_eq!(e.runs, 1);
        assert!(e.run_states[0]
            .problem
            .as_deref()
            .unwrap()
            .contains("run.json"));
        assert_eq!(e.run_states[0].state(), "unreadable");
        assert!(e.has_problem());
    }

    #[test]
    fn an_empty_folder_is_refused_clearly() {
        let dir = tempfile::tempdir().unwrap();
        let err = health(dir.path()).unwrap_err().to_string();
        assert!(err.contains("nor an experiment folder"), "{err}");
    }
}
