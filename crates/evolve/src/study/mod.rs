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

use crate::config::{Config, ConfigError};
use crate::experiment::files;
use crate::experiment::record::{self, Amendment, Seal};
use crate::experiment::RunError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
    modevo_base::read_user_text(path, crate::config::MAX_CONFIG_BYTES, "a config file")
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
        let text =
            modevo_base::read_user_text(path, crate::config::MAX_CONFIG_BYTES, "a study file")
                .map_err(|source| ConfigError::Read {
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
                let text = modevo_base::read_user_text(
                    &p,
                    crate::config::MAX_CONFIG_BYTES,
                    "a config file",
                )
                .map_err(|source| ConfigError::Read {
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
            if RESERVED.iter().any(|r| name == *r) || name.starts_with("run_") {
                return Err(bad(
                    path,
                    &field,
                    format!(
                        "{name:?} cannot name a condition: a study folder holds the \
                         condition's folder beside its own files ({}) and names run folders \
                         run_*",
                        RESERVED.join(", ")
                    ),
                ));
            }
            let toml::Value::Table(mut overlay) = overlay else {
                return Err(bad(path, &field, "must be a table of config keys"));
            };
            if let Some(toml::Value::Table(e)) = overlay.get("experiment") {
                for key in ["runs", "name"] {
                    if e.contains_key(key) {
                        return Err(bad(
                            path,
                            &format!("{field}.experiment.{key}"),
                            format!(
                                "is set by the study (`study.{key}`, and each condition's \
                                 experiment is named <study>-<condition>): remove it from \
                                 the condition"
                            ),
                        ));
                    }
                }
            }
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
}

/// Names a condition cannot take: the study folder's own entries.
const RESERVED: [&str; 4] = ["compare", "lock", "report", "study"];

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

/// Whether `dir` is a study folder: it holds `study.toml`, or at least the seal that a
/// study writes first.
pub fn is_study_folder(dir: &Path) -> bool {
    dir.join(STUDY_FILE).is_file() || dir.join(SEAL_FILE).is_file()
}

/// `study.json` in a study folder: what the study was started with (docs/runs.md, "What
/// is checked on resume"). Written first, so a study killed in its first second can be
/// completed from it.
pub const SEAL_FILE: &str = "study.json";

/// The seal of a study folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudySeal {
    pub format: u32,
    pub record: StudyRecord,
    /// Each condition's seal: its resolved config as `<condition>/config.toml` was first
    /// written, and the digests of the files it reads.
    pub conditions: BTreeMap<String, Seal>,
    /// The fixed bodies copied beside a condition's config (genome JSON), by condition.
    #[serde(default)]
    pub fixed_bodies: BTreeMap<String, String>,
    /// Edits accepted with `modevo resume --accept-edits`, and the sealing of an older
    /// folder.
    #[serde(default)]
    pub amendments: Vec<Amendment>,
}

const SEAL_FORMAT: u32 = 1;

fn folder_err(path: &Path, reason: impl Into<String>) -> RunError {
    RunError::BadRunFolder {
        path: path.to_owned(),
        reason: reason.into(),
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.to_owned(),
        source,
    }
}

/// A condition's config as its folder holds it: a fixed body names the copy beside it.
fn as_written(config: &Config) -> Config {
    let mut c = config.clone();
    if c.genome.fixed_body_genome.is_some() {
        c.genome.fixed_body = Some(modevo_model::genome::FIXED_BODY_FILE.into());
    }
    c
}

impl StudySeal {
    fn of(study: &Study) -> StudySeal {
        let mut conditions = BTreeMap::new();
        let mut fixed_bodies = BTreeMap::new();
        for c in &study.conditions {
            conditions.insert(c.name.clone(), Seal::of(&as_written(&c.config)));
            if let Some(body) = &c.config.genome.fixed_body_genome {
                fixed_bodies.insert(c.name.clone(), format!("{}\n", body.to_json_pretty()));
            }
        }
        StudySeal {
            format: SEAL_FORMAT,
            record: study.record(),
            conditions,
            fixed_bodies,
            amendments: Vec::new(),
        }
    }

    fn read(dir: &Path) -> Result<Option<StudySeal>, RunError> {
        let p = dir.join(SEAL_FILE);
        let text = match std::fs::read(&p) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(io(&p)(e)),
        };
        let s: StudySeal = serde_json::from_slice(&text)
            .map_err(|e| folder_err(&p, format!("is not a study seal: {e}")))?;
        match record::check_digest(&text) {
            record::SelfDigest::Matches => {}
            _ => {
                return Err(folder_err(
                    &p,
                    "its contents do not match its digest: the file was edited after modevo \
                     wrote it (restore it; it is what the study was started with)",
                ))
            }
        }
        if s.format != SEAL_FORMAT {
            return Err(folder_err(
                &p,
                format!("format {} is not {SEAL_FORMAT}", s.format),
            ));
        }
        Ok(Some(s))
    }

    fn write(&self, dir: &Path) -> Result<(), RunError> {
        let p = dir.join(SEAL_FILE);
        let json = record::with_digest(serde_json::to_vec(self).expect("a seal serialises"));
        files::write_atomic(&p, &json).map_err(io(&p))
    }
}

/// A blocking claim on a study folder while it is prepared or checked, so that two
/// processes (Slurm array tasks starting together) do not write its files at once; the
/// runs themselves are claimed one by one (crates/evolve/src/experiment/lock.rs).
fn claim(dir: &Path) -> Result<std::fs::File, RunError> {
    let p = dir.join("lock");
    let f = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&p)
        .map_err(|e| {
            folder_err(
                dir,
                format!(
                    "cannot claim the study folder: cannot open {} for writing ({e}); is the \
                     folder read-only?",
                    p.display()
                ),
            )
        })?;
    // A file system without locks: no claim, as for run folders.
    let _ = f.lock();
    Ok(f)
}

/// The (condition, run) pairs a study runs, in the order it runs them: run 0 of every
/// condition, then run 1, …, so that an interrupted study stays balanced; or, for array
/// index `array_index` (one job of a job array, e.g. Slurm's `$SLURM_ARRAY_TASK_ID`;
/// condition-major: index k is condition k / runs, run k % runs), that one pair.
pub fn run_order(
    record: &StudyRecord,
    array_index: Option<usize>,
) -> Result<Vec<(usize, usize)>, RunError> {
    let (conditions, runs) = (record.conditions.len(), record.runs);
    let n = conditions * runs;
    match array_index {
        Some(k) if k >= n => Err(RunError::OutOfRange(format!(
            "array index {k} is out of range: the study has {conditions} conditions × {runs} runs = {n} runs (0..{n})"
        ))),
        Some(k) => Ok(vec![(k / runs, k % runs)]),
        None => Ok((0..runs)
            .flat_map(|r| (0..conditions).map(move |c| (c, r)))
            .collect()),
    }
}

/// Drives the study's runs in [`run_order`]: each opened or created
/// ([`Run::open_or_create`](crate::experiment::Run::open_or_create), with `edits`) and
/// handed with its condition's config to `advance`, which runs it; the first run that
/// comes back interrupted ends the loop, so an interrupted study stays balanced. Returns
/// each driven run's folder and status. `modevo study`, `modevo resume` and Python's
/// `run_study` / `resume_study` all drive a study through this.
pub fn drive<E: From<RunError>>(
    record: &StudyRecord,
    configs: &[Config],
    out: &Path,
    array_index: Option<usize>,
    edits: crate::experiment::Edits,
    mut advance: impl FnMut(
        &Config,
        crate::experiment::Opened,
    ) -> Result<crate::experiment::RunStatus, E>,
) -> Result<Vec<(PathBuf, crate::experiment::RunStatus)>, E> {
    let mut done = Vec::new();
    for (c, r) in run_order(record, array_index)? {
        let dir = run_dir(record, out, c, r);
        let opened = crate::experiment::Run::open_or_create(&configs[c], r, &dir, edits)?;
        let status = advance(&configs[c], opened)?;
        let interrupted = matches!(status, crate::experiment::RunStatus::Interrupted(_));
        done.push((dir, status));
        if interrupted {
            break;
        }
    }
    Ok(done)
}

/// The folder of run `run` of condition `condition` in the study folder `out`.
pub fn run_dir(record: &StudyRecord, out: &Path, condition: usize, run: usize) -> PathBuf {
    out.join(&record.conditions[condition])
        .join(crate::experiment::run_folder_name(run))
}

/// Creates the study folder of `study` in `out` — its seal first, then each condition's
/// `config.toml` (a fixed body copied beside it) and last `study.toml` — or, when `out`
/// already holds a study, checks that it is this very study and completes what a kill
/// left out. Returns the conditions' configs, in the record's order.
pub fn prepare(study: &Study, out: &Path) -> Result<(StudyRecord, Vec<Config>), RunError> {
    std::fs::create_dir_all(out).map_err(io(out))?;
    let _claim = claim(out)?;
    let want = StudySeal::of(study);
    match StudySeal::read(out)? {
        Some(have) => {
            let mut differs = Vec::new();
            if have.record != want.record {
                differs.push(format!(
                    "it holds {} with {} runs of {}",
                    have.record.name,
                    have.record.runs,
                    have.record.conditions.join(", ")
                ));
            } else {
                for c in &study.conditions {
                    let sealed = &have.conditions[&c.name].config;
                    let file = format!("condition {}", c.name);
                    differs.extend(record::config_changes(
                        sealed,
                        &as_written(&c.config),
                        &file,
                    ));
                }
            }
            if !differs.is_empty() {
                return Err(folder_err(
                    out,
                    format!(
                        "holds another study than this study file's ({}): choose another \
                         --out, or continue the study in it with `modevo resume {}`",
                        differs.join("; "),
                        out.display()
                    ),
                ));
            }
        }
        None if is_study_folder(out) => {
            // A folder from before seals: the study must be the one it records.
            let have = read_record(out)?;
            if have != want.record {
                return Err(folder_err(
                    out,
                    format!(
                        "holds another study ({} with {} runs of {}): choose another --out",
                        have.name,
                        have.runs,
                        have.conditions.join(", ")
                    ),
                ));
            }
        }
        None => want.write(out)?,
    }
    open_claimed(out, crate::experiment::Edits::Refuse)
}

/// Opens a study folder to continue it: completes what a kill in its first second left
/// out (from the seal), checks `study.toml` and every condition's `config.toml` against
/// the seal, and returns the record and the conditions' configs. An edit is refused unless
/// accepted (then recorded in the seal's amendments); a folder from before seals is sealed
/// as it stands.
pub fn open(
    dir: &Path,
    edits: crate::experiment::Edits,
) -> Result<(StudyRecord, Vec<Config>), RunError> {
    if !is_study_folder(dir) {
        return Err(folder_err(
            dir,
            format!("is not a study folder (no {STUDY_FILE} or {SEAL_FILE})"),
        ));
    }
    let _claim = claim(dir)?;
    open_claimed(dir, edits)
}

fn open_claimed(
    dir: &Path,
    edits: crate::experiment::Edits,
) -> Result<(StudyRecord, Vec<Config>), RunError> {
    let mut seal = match StudySeal::read(dir)? {
        Some(s) => s,
        None => {
            // Sealed as it stands.
            let record = read_record(dir)?;
            let configs = load_conditions(dir, &record)?;
            let mut conditions = BTreeMap::new();
            for (name, c) in record.conditions.iter().zip(&configs) {
                conditions.insert(name.clone(), Seal::of(c));
            }
            let s = StudySeal {
                format: SEAL_FORMAT,
                record,
                conditions,
                fixed_bodies: BTreeMap::new(),
                amendments: vec![Amendment::now(vec![
                    "sealed as it stood: the study folder was made before modevo recorded \
                     digests, so edits made before this cannot be detected"
                        .into(),
                ])],
            };
            s.write(dir)?;
            s
        }
    };
    // What a kill in the first second may have left out.
    for name in &seal.record.conditions {
        let cdir = dir.join(name);
        std::fs::create_dir_all(&cdir).map_err(io(&cdir))?;
        if let Some(body) = seal.fixed_bodies.get(name) {
            let p = cdir.join(modevo_model::genome::FIXED_BODY_FILE);
            if !p.exists() {
                files::write_atomic(&p, body.as_bytes()).map_err(io(&p))?;
            }
        }
        let p = cdir.join("config.toml");
        if !p.exists() {
            let text = toml::to_string_pretty(&seal.conditions[name].config)
                .expect("a TOML table serialises");
            files::write_atomic(&p, text.as_bytes()).map_err(io(&p))?;
        }
    }
    let p = dir.join(STUDY_FILE);
    if !p.exists() {
        let text = toml::to_string(&seal.record).expect("a study record serialises");
        files::write_atomic(&p, text.as_bytes()).map_err(io(&p))?;
    }
    let found = check(dir, &seal)?;
    if !found.edits.is_empty() {
        if edits == crate::experiment::Edits::Refuse {
            return Err(folder_err(
                dir,
                format!(
                    "was changed since modevo wrote it: {}. Nothing was changed. Restore what \
                     was edited, or continue with the edits with `modevo resume {} \
                     --accept-edits` (they are then recorded in {SEAL_FILE} and shown by \
                     `modevo status`)",
                    crate::experiment::record::summary(&found.edits),
                    dir.display()
                ),
            ));
        }
        seal.record = found.record.clone();
        seal.conditions = found
            .record
            .conditions
            .iter()
            .zip(&found.configs)
            .map(|(n, c)| (n.clone(), Seal::of(c)))
            .collect();
        seal.amendments.push(Amendment::now(found.edits));
        seal.write(dir)?;
    }
    Ok((found.record, found.configs))
}

/// A study folder read against its seal.
pub struct StudyCheck {
    /// `study.toml` as it is now.
    pub record: StudyRecord,
    /// Each condition's config as its folder holds it now.
    pub configs: Vec<Config>,
    /// What differs from the seal, each naming the file and the key.
    pub edits: Vec<String>,
    /// The seal's amendments, one line each.
    pub amendments: Vec<String>,
}

fn check(dir: &Path, seal: &StudySeal) -> Result<StudyCheck, RunError> {
    let record = read_record(dir)?;
    let file = dir.join(STUDY_FILE);
    let mut edits = Vec::new();
    let was = &seal.record;
    if record.name != was.name {
        edits.push(format!(
            "{}: `name` is {:?}, the study was started as {:?}",
            file.display(),
            record.name,
            was.name
        ));
    }
    if record.runs != was.runs {
        edits.push(format!(
            "{}: `runs` is {}, the study was started with {}",
            file.display(),
            record.runs,
            was.runs
        ));
    }
    if record.conditions != was.conditions {
        edits.push(format!(
            "{}: `conditions` are {}, the study was started with {}",
            file.display(),
            record.conditions.join(", "),
            was.conditions.join(", ")
        ));
    }
    let mut configs = Vec::new();
    for name in &record.conditions {
        let p = dir.join(name).join("config.toml");
        if std::fs::read(&p).is_ok_and(|t| t.iter().all(u8::is_ascii_whitespace)) {
            return Err(folder_err(
                &p,
                "is empty: it should hold the condition's resolved config (as written, it \
                 would run the paper's defaults); restore it, e.g. by preparing the study \
                 again into a new folder and copying that condition's config.toml",
            ));
        }
        let config = Config::load(&p)?;
        match seal.conditions.get(name) {
            Some(s) => edits.extend(s.changes(&config, &format!("{name}/config.toml"))),
            None => edits.push(format!(
                "{}: condition {name} is not one the study was started with",
                file.display()
            )),
        }
        configs.push(config);
    }
    Ok(StudyCheck {
        record,
        configs,
        edits,
        amendments: seal.amendments.iter().map(Amendment::describe).collect(),
    })
}

/// Reads a study folder against its seal, changing nothing (`modevo status`, `modevo
/// compare`); a folder from before seals has no edits to find.
pub fn inspect(dir: &Path) -> Result<StudyCheck, RunError> {
    match StudySeal::read(dir)? {
        Some(seal) => check(dir, &seal),
        None => {
            let record = read_record(dir)?;
            let configs = load_conditions(dir, &record)?;
            Ok(StudyCheck {
                record,
                configs,
                edits: Vec::new(),
                amendments: Vec::new(),
            })
        }
    }
}

/// Each condition's config, as the study folder holds it.
fn load_conditions(dir: &Path, record: &StudyRecord) -> Result<Vec<Config>, RunError> {
    record
        .conditions
        .iter()
        .map(|c| Ok(Config::load(&dir.join(c).join("config.toml"))?))
        .collect()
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
        let r = s.record();
        assert_eq!(run_order(&r, Some(0)).unwrap(), vec![(0, 0)]);
        assert_eq!(run_order(&r, Some(4)).unwrap(), vec![(1, 1)]);
        assert!(run_order(&r, Some(6)).is_err());
    }
}
