//! Which run folders a folder a user names holds — the one rule that `modevo resume`,
//! `status`, `report`, `crossval` and Python's `run_folders` share:
//!
//! * a folder holding `run.json` is one run folder;
//! * otherwise its children are: every sub-folder named `run_*` (what `modevo run` writes,
//!   [`super::run_folder_name`]) or holding `run.json`, in name order. A `run_*` folder
//!   without `run.json` is a run that has not written its first file yet: it is listed in
//!   [`RunFolders::unstarted`], for each caller to say what it means (status reports it,
//!   resume cannot continue it).
//!
//! Study folders (`study.json`) are a level up and have their own reader (`crate::study`).

use std::path::{Path, PathBuf};

/// The run folders found under a folder.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RunFolders {
    /// Folders holding `run.json`, in name order.
    pub runs: Vec<PathBuf>,
    /// `run_*` folders without `run.json` (a run killed before its first write).
    pub unstarted: Vec<PathBuf>,
}

impl RunFolders {
    /// Every folder found, started or not, in name order.
    pub fn all(&self) -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = self.runs.iter().chain(&self.unstarted).cloned().collect();
        v.sort();
        v
    }
}

/// Why a folder holds no run folders.
#[derive(Debug, thiserror::Error)]
pub enum FoldersError {
    #[error("{path} does not exist")]
    NotFound { path: PathBuf },
    #[error("{path} is not a folder")]
    NotAFolder { path: PathBuf },
    #[error("cannot list {path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(
        "{path} is not a modevo run folder (no run.json) nor an experiment folder (no run_*/ \
         folders inside); give the folder that `modevo run --out` wrote"
    )]
    NoRuns { path: PathBuf },
}

/// Whether `dir` is one run folder.
pub fn is_run_folder(dir: &Path) -> bool {
    dir.join("run.json").is_file()
}

/// The run folders `dir` is or holds (module docs); an error when it holds none.
pub fn discover(dir: &Path) -> Result<RunFolders, FoldersError> {
    if !dir.exists() {
        return Err(FoldersError::NotFound {
            path: dir.to_owned(),
        });
    }
    if is_run_folder(dir) {
        return Ok(RunFolders {
            runs: vec![dir.to_owned()],
            unstarted: Vec::new(),
        });
    }
    if !dir.is_dir() {
        return Err(FoldersError::NotAFolder {
            path: dir.to_owned(),
        });
    }
    let read = |source| FoldersError::Read {
        path: dir.to_owned(),
        source,
    };
    let mut found = RunFolders::default();
    for entry in std::fs::read_dir(dir).map_err(read)? {
        let path = entry.map_err(read)?.path();
        if !path.is_dir() {
            continue;
        }
        if is_run_folder(&path) {
            found.runs.push(path);
        } else if path
            .file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with("run_"))
        {
            found.unstarted.push(path);
        }
    }
    if found.runs.is_empty() && found.unstarted.is_empty() {
        return Err(FoldersError::NoRuns {
            path: dir.to_owned(),
        });
    }
    found.runs.sort();
    found.unstarted.sort();
    Ok(found)
}

/// The run folders of several inputs, in the order given (each input's in name order),
/// started or not.
pub fn discover_all(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, FoldersError> {
    let mut out = Vec::new();
    for dir in inputs {
        out.extend(discover(dir)?.all());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_rule_for_runs_experiments_and_unstarted_runs() {
        let t = tempfile::tempdir().unwrap();
        let e = t.path();
        for (name, started) in [("run_001", true), ("run_000", true), ("run_002", false)] {
            std::fs::create_dir(e.join(name)).unwrap();
            if started {
                std::fs::write(e.join(name).join("run.json"), "{}").unwrap();
            }
        }
        std::fs::create_dir(e.join("report")).unwrap();
        std::fs::create_dir(e.join("renamed")).unwrap();
        std::fs::write(e.join("renamed/run.json"), "{}").unwrap();
        let f = discover(e).unwrap();
        assert_eq!(
            f.runs,
            vec![e.join("renamed"), e.join("run_000"), e.join("run_001")]
        );
        assert_eq!(f.unstarted, vec![e.join("run_002")]);
        assert_eq!(
            discover(&e.join("run_000")).unwrap().runs,
            vec![e.join("run_000")]
        );
        assert!(matches!(
            discover(&e.join("report")),
            Err(FoldersError::NoRuns { .. })
        ));
        assert!(matches!(
            discover(&e.join("nothing")),
            Err(FoldersError::NotFound { .. })
        ));
        std::fs::write(e.join("file"), "").unwrap();
        assert!(matches!(
            discover(&e.join("file")),
            Err(FoldersError::NotAFolder { .. })
        ));
    }
}
