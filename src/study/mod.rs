//! Studies: named conditions × seeded runs, side by side (docs/study.md).
//!
//! A study file names a base config, a number of runs per condition and the conditions,
//! each an overlay of config keys on the base:
//!
//! ```toml
//! [study]
//! name = "resilience"
//! base = "../configs/robust.toml"   # relative to this file
//! runs = 5                           # per condition
//!
//! [conditions.paper]                 # the base as it is
//!
//! [conditions.damage_blind.task]
//! kind = "damage_blind"
//!
//! [conditions.fixed_body.genome]
//! fixed_body = "bodies/snake.json"   # relative to this file
//! ```
//!
//! A study folder holds `study.toml` (the conditions' order and run count) and one
//! experiment folder per condition (`<condition>/config.toml`, the condition's resolved
//! config, and its run folders `<condition>/run_000`, …). Run k of every condition uses
//! the same seed (derived from the base's `experiment.seed` and k), so the conditions are
//! compared on common random numbers.

pub mod compare;

use crate::config::{Config, ConfigError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The name of the file a study folder is recognised by.
pub const STUDY_FILE: &str = "study.toml";

/// A study: its conditions (in file order of their names, sorted), each a whole config.
#[derive(Clone, Debug)]
pub struct Study {
    pub name: String,
    pub runs: usize,
    pub conditions: Vec<Condition>,
}

/// One condition of a study: its name and resolved config (`experiment.runs` = the
/// study's runs, `experiment.name` = `<study>-<condition>`).
#[derive(Clone, Debug)]
pub struct Condition {
    pub name: String,
    pub config: Config,
}

/// `study.toml` in a study folder: enough to find and continue its runs.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyRecord {
    pub name: String,
    pub runs: usize,
    pub conditions: Vec<String>,
}

/// The `[study]` table of a study file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    name: String,
    base: Option<PathBuf>,
    runs: usize,
}

/// Whether the TOML file at `path` is a study file (has a `[study]` table).
pub fn is_study_file(path: &Path) -> bool {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .is_some_and(|t| t.contains_key("study"))
}

fn bad(path: &Path, field: &str, reason: impl Into<String>) -> ConfigError {
    ConfigError::BadValue {
        path: path.display().to_string(),
        field: field.to_owned(),
        reason: reason.into(),
    }
}

/// Overlays `over` on `base`, key by key, tables recursively.
fn merge(base: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

/// Makes a relative `genome.fixed_body` absolute against `dir`, so that a base's and a
/// condition's paths each keep their own file's folder once merged.
fn anchor_paths(t: &mut toml::Table, dir: &Path) {
    if let Some(toml::Value::Table(g)) = t.get_mut("genome") {
        if let Some(toml::Value::String(p)) = g.get_mut("fixed_body") {
            let path = Path::new(p.as_str());
            if !p.is_empty() && path.is_relative() {
                *p = dir.join(path).display().to_string();
            }
        }
    }
}

impl Study {
    /// Reads a study file; errors name the file, the key and the reason.
    pub fn load(path: &Path) -> Result<Study, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.to_owned(),
            source,
        })?;
        let parse = |text: &str, p: &Path| -> Result<toml::Table, ConfigError> {
            text.parse::<toml::Table>().map_err(|e| ConfigError::Parse {
                path: p.display().to_string(),
                message: e.to_string(),
            })
        };
        let mut table = parse(&text, path)?;
        let dir = path.parent().unwrap_or(Path::new("")).to_owned();
        let dir = if dir.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            dir
        };
        for key in table.keys() {
            if key != "study" && key != "conditions" {
                return Err(bad(
                    path,
                    key,
                    "is not a study key: a study file has [study] and [conditions.<name>] tables only (put config keys in the base config or a condition)",
                ));
            }
        }
        let header: Header = table
            .remove("study")
            .ok_or_else(|| {
                bad(
                    path,
                    "study",
                    "is missing: a study file starts with [study]",
                )
            })?
            .try_into()
            .map_err(|e: toml::de::Error| bad(path, "study", e.message().to_owned()))?;
        if header.runs == 0 || header.runs > crate::config::MAX_RUNS {
            return Err(bad(
                path,
                "study.runs",
                format!(
                    "must be from 1 to {}, got {}",
                    crate::config::MAX_RUNS,
                    header.runs
                ),
            ));
        }
        if !valid_name(&header.name) {
            return Err(bad(
                path,
                "study.name",
                format!("must be letters, digits, '-' or '_', got {:?}", header.name),
            ));
        }
        let base = match &header.base {
            None => toml::Table::new(),
            Some(b) => {
                let p = dir.join(b);
                let text = std::fs::read_to_string(&p).map_err(|source| ConfigError::Read {
                    path: p.clone(),
                    source,
                })?;
                let mut t = parse(&text, &p)?;
                anchor_paths(&mut t, p.parent().unwrap_or(Path::new(".")));
                t
            }
        };
        let conditions = match table.remove("conditions") {
            Some(toml::Value::Table(c)) if !c.is_empty() => c,
            _ => return Err(bad(
                path,
                "conditions",
                "must name at least one condition: [conditions.<name>] (empty: the base as it is)",
            )),
        };
        let mut out = Vec::new();
        for (name, overlay) in conditions {
            let field = format!("conditions.{name}");
            if !valid_name(&name) {
                return Err(bad(
                    path,
                    &field,
                    "a condition's name must be letters, digits, '-' or '_'",
                ));
            }
            let toml::Value::Table(mut overlay) = overlay else {
                return Err(bad(path, &field, "must be a table of config keys"));
            };
            anchor_paths(&mut overlay, &dir);
            let mut t = base.clone();
            merge(&mut t, &overlay);
            let exp = t
                .entry("experiment")
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            if let toml::Value::Table(e) = exp {
                e.insert("runs".into(), (header.runs as i64).into());
                e.insert("name".into(), format!("{}-{name}", header.name).into());
            }
            let text = toml::to_string(&t).expect("a TOML table serialises");
            let label = format!("{} (condition {name})", path.display());
            let config = Config::from_toml(&text, &label)?;
            out.push(Condition { name, config });
        }
        Ok(Study {
            name: header.name,
            runs: header.runs,
            conditions: out,
        })
    }

    /// What `study.toml` in the study folder records.
    pub fn record(&self) -> StudyRecord {
        StudyRecord {
            name: self.name.clone(),
            runs: self.runs,
            conditions: self.conditions.iter().map(|c| c.name.clone()).collect(),
        }
    }

    /// The (condition, run) pair of array task `k` (condition-major: task k is run
    /// k mod runs of condition k / runs), e.g. a Slurm array index.
    pub fn task(&self, k: usize) -> Option<(usize, usize)> {
        (k < self.conditions.len() * self.runs).then(|| (k / self.runs, k % self.runs))
    }
}

fn valid_name(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

/// Reads `study.toml` of a study folder.
pub fn read_record(dir: &Path) -> Result<StudyRecord, ConfigError> {
    let p = dir.join(STUDY_FILE);
    let text = std::fs::read_to_string(&p).map_err(|source| ConfigError::Read {
        path: p.clone(),
        source,
    })?;
    toml::from_str(&text).map_err(|e| ConfigError::Parse {
        path: p.display().to_string(),
        message: e.message().to_owned(),
    })
}

/// Whether `dir` is a study folder.
pub fn is_study_folder(dir: &Path) -> bool {
    dir.join(STUDY_FILE).is_file()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlays_merge_key_by_key() {
        let mut a: toml::Table = "[x]\na = 1\nb = 2\n[y]\nc = 3".parse().unwrap();
        let b: toml::Table = "[x]\nb = 5\n[z]\nd = 4".parse().unwrap();
        merge(&mut a, &b);
        assert_eq!(a["x"]["a"].as_integer(), Some(1));
        assert_eq!(a["x"]["b"].as_integer(), Some(5));
        assert_eq!(a["y"]["c"].as_integer(), Some(3));
        assert_eq!(a["z"]["d"].as_integer(), Some(4));
    }

    #[test]
    fn tasks_are_condition_major() {
        let s = Study {
            name: "s".into(),
            runs: 3,
            conditions: vec![
                Condition {
                    name: "a".into(),
                    config: Config::default(),
                },
                Condition {
                    name: "b".into(),
                    config: Config::default(),
                },
            ],
        };
        assert_eq!(s.task(0), Some((0, 0)));
        assert_eq!(s.task(4), Some((1, 1)));
        assert_eq!(s.task(6), None);
    }
}
