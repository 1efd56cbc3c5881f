//! Records nobody can change silently (docs/runs.md, "What is checked on resume").
//!
//! A run folder knows what it was started with — its **seal** in `run.json`: the resolved
//! config, digests of the files that config reads (a fixed body, a terrain map) and the
//! engine's exact version — and every checkpoint carries a chained digest of the history
//! it continues from and a digest of itself. `resume`, `status` and `report` compare them
//! with the folder: an edit is refused, naming the file and what changed, unless the user
//! accepts it (`modevo resume --accept-edits`), which is itself recorded (`amendments` in
//! `run.json`) and shown by `status` and the report. Study and repertoire folders use the
//! same pieces (crates/evolve/src/study, crates/evolve/src/recovery).
//!
//! These are digests against accidents and forgotten edits, not signatures: whoever edits
//! a file and recomputes its digest on purpose is not silent.

use crate::config::Config;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;

/// The edits found, as one clause: the first three, then how many more.
pub fn summary(edits: &[String]) -> String {
    const SHOWN: usize = 3;
    let mut s = edits[..edits.len().min(SHOWN)].join("; ");
    if edits.len() > SHOWN {
        s.push_str(&format!("; and {} more", edits.len() - SHOWN));
    }
    s
}

/// SHA-256 of `bytes`, lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The next link of a chained digest: SHA-256 of the previous link and the new bytes.
/// A history file's chain after generation g covers generations 0..=g, so a checkpoint
/// holds one digest per file however long the run.
pub fn chain(prev: &str, chunk: &[u8]) -> String {
    let mut h = Sha256::new();
    h.update(prev.as_bytes());
    h.update(chunk);
    hex(&h.finalize())
}

/// The keys of a run's config that may change between resumes without changing its
/// results: the number of generations (`resume --generations`; it only decides when a run
/// stops) and how many threads compute them.
pub const FREE_KEYS: [&str; 3] = [
    "experiment.generations",
    "experiment.threads",
    "experiment.parallel_runs",
];

/// What a run (or a study's condition) was started with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Seal {
    /// The resolved config, as `config.toml` was first written (a table: every section and
    /// key).
    pub config: toml::Table,
    /// Digests of what the config reads from other files, by key (`genome.fixed_body`,
    /// `environment.path`): the contents as loaded, so a replaced file is seen.
    #[serde(default)]
    pub inputs: BTreeMap<String, String>,
    /// The physics engine and its exact version.
    pub engine: String,
    pub engine_version: String,
}

/// An edit the user accepted (`--accept-edits`), or the sealing of a folder from before
/// seals existed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Amendment {
    /// RFC 3339 UTC.
    pub time: String,
    pub modevo_version: String,
    /// One sentence per change.
    pub changes: Vec<String>,
}

impl Amendment {
    pub fn now(changes: Vec<String>) -> Amendment {
        Amendment {
            time: super::files::utc_now(),
            modevo_version: env!("CARGO_PKG_VERSION").into(),
            changes,
        }
    }

    /// One line: when, and what.
    pub fn describe(&self) -> String {
        format!("{}: {}", self.time, self.changes.join("; "))
    }
}

/// The engine `config` simulates with (`[physics] engine`), and the exact version of it
/// that this modevo runs (or why it cannot be loaded).
pub fn engine(config: &Config) -> (String, String) {
    let e = config.engine();
    let version = e
        .version()
        .unwrap_or_else(|why| format!("unavailable ({why})"));
    (e.name().into(), version)
}

impl Seal {
    /// The seal of `config` (resolved, as the folder's `config.toml` holds it).
    pub fn of(config: &Config) -> Seal {
        let (engine, engine_version) = engine(config);
        Seal {
            config: config
                .to_toml()
                .parse()
                .expect("a config's own TOML parses"),
            inputs: inputs(config),
            engine,
            engine_version,
        }
    }

    /// What differs between this seal and `config`, one sentence each (empty: nothing).
    /// `file` names the config file in the sentences.
    pub fn changes(&self, config: &Config, file: &str) -> Vec<String> {
        let mut out = config_changes(&self.config, config, file);
        let now = inputs(config);
        for (key, digest) in &self.inputs {
            match now.get(key) {
                Some(d) if d == digest => {}
                Some(_) => out.push(format!(
                    "the file that `{key}` names has other contents than when the run started"
                )),
                None => out.push(format!("`{key}` no longer names a file")),
            }
        }
        for key in now.keys().filter(|k| !self.inputs.contains_key(*k)) {
            out.push(format!(
                "`{key}` names a file it did not name when the run started"
            ));
        }
        let (engine, version) = engine(config);
        if (engine.as_str(), version.as_str())
            != (self.engine.as_str(), self.engine_version.as_str())
        {
            out.push(format!(
                "the run was started on {} {}, this modevo simulates with {engine} {version} \
                 (results would differ)",
                self.engine, self.engine_version
            ));
        }
        out
    }
}

/// Digests of the files `config` has read: the fixed body's genome and a terrain map, as
/// loaded.
pub fn inputs(config: &Config) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    if let Some(body) = &config.genome.fixed_body_genome {
        out.insert(
            "genome.fixed_body".into(),
            sha256_hex(body.to_json_pretty().as_bytes()),
        );
    }
    if let modevo_model::terrain::Terrain::File {
        grid: Some(grid), ..
    } = &config.environment
    {
        let mut bytes = Vec::with_capacity(16 + 4 * grid.data.len());
        bytes.extend_from_slice(&(grid.nrow as u64).to_le_bytes());
        bytes.extend_from_slice(&(grid.ncol as u64).to_le_bytes());
        for x in [grid.half[0], grid.half[1], grid.z_min, grid.elevation] {
            bytes.extend_from_slice(&x.to_bits().to_le_bytes());
        }
        for v in &grid.data {
            bytes.extend_from_slice(&v.to_bits().to_le_bytes());
        }
        out.insert("environment.path".into(), sha256_hex(&bytes));
    }
    out
}

/// The keys whose values differ between the sealed config text and `config`, as
/// "`file`: `section.key` is NEW, the run was started with OLD"; [`FREE_KEYS`] aside.
pub fn config_changes(old: &toml::Table, config: &Config, file: &str) -> Vec<String> {
    let new: toml::Table = config
        .to_toml()
        .parse()
        .expect("a config's own TOML parses");
    let mut out = Vec::new();
    diff("", old, &new, &mut |key, was, now| {
        if FREE_KEYS.contains(&key) {
            return;
        }
        out.push(format!(
            "{file}: `{key}` is {}, the run was started with {}",
            shown(now),
            shown(was)
        ));
    });
    out
}

fn shown(v: Option<&toml::Value>) -> String {
    match v {
        None => "no value (the key is gone)".into(),
        Some(v) => {
            let s = v.to_string();
            if s.chars().count() > 60 {
                format!("{}…", s.chars().take(60).collect::<String>())
            } else {
                s
            }
        }
    }
}

/// Calls `f(key, old, new)` for every leaf key whose value differs.
fn diff(
    prefix: &str,
    old: &toml::Table,
    new: &toml::Table,
    f: &mut impl FnMut(&str, Option<&toml::Value>, Option<&toml::Value>),
) {
    let keys: std::collections::BTreeSet<&String> = old.keys().chain(new.keys()).collect();
    for k in keys {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match (old.get(k), new.get(k)) {
            (Some(toml::Value::Table(a)), Some(toml::Value::Table(b))) => diff(&key, a, b, f),
            (Some(toml::Value::Table(a)), None) => diff(&key, a, &toml::Table::new(), f),
            (None, Some(toml::Value::Table(b))) => diff(&key, &toml::Table::new(), b, f),
            (a, b) if a != b => f(&key, a, b),
            _ => {}
        }
    }
}

/// A JSON object with its own digest as its last key: `{…,"digest":"<sha256 of the
/// object without it>"}`. The digest covers the exact bytes, so nothing is re-serialised
/// to check it.
pub fn with_digest(mut json: Vec<u8>) -> Vec<u8> {
    debug_assert_eq!(json.last(), Some(&b'}'));
    let d = sha256_hex(&json);
    json.pop();
    json.extend_from_slice(format!(",\"digest\":\"{d}\"}}").as_bytes());
    json
}

/// How a self-digested JSON file stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SelfDigest {
    /// The digest matches the bytes.
    Matches,
    /// There is no digest (a file of an older format).
    Missing,
    /// The bytes were changed after they were written.
    Differs,
}

/// Checks a file written by [`with_digest`].
pub fn check_digest(bytes: &[u8]) -> SelfDigest {
    const KEY: &[u8] = b",\"digest\":\"";
    let text = bytes.trim_ascii_end();
    // ,"digest":"<64 hex>"}
    let n = KEY.len() + 64 + 2;
    if text.len() < n + 1 || !text.ends_with(b"\"}") {
        return SelfDigest::Missing;
    }
    let tail = &text[text.len() - n..];
    if !tail.starts_with(KEY) {
        return SelfDigest::Missing;
    }
    let Ok(digest) = std::str::from_utf8(&tail[KEY.len()..KEY.len() + 64]) else {
        return SelfDigest::Differs;
    };
    let mut body = text[..text.len() - n].to_vec();
    body.push(b'}');
    if sha256_hex(&body) == digest {
        SelfDigest::Matches
    } else {
        SelfDigest::Differs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_self_digest_sees_one_changed_digit() {
        let j = with_digest(br#"{"a":1,"b":[2,3]}"#.to_vec());
        assert_eq!(check_digest(&j), SelfDigest::Matches);
        let mut j2 = j.clone();
        j2[5] = b'7';
        assert_eq!(check_digest(&j2), SelfDigest::Differs);
        assert_eq!(check_digest(br#"{"a":1}"#), SelfDigest::Missing);
        let parsed: serde_json::Value = serde_json::from_slice(&j).unwrap();
        assert_eq!(parsed["b"][1], 3);
        assert_eq!(parsed["digest"].as_str().unwrap().len(), 64);
    }

    #[test]
    fn config_changes_name_the_key_and_skip_free_keys() {
        let c = Config::default();
        let sealed: toml::Table = c.to_toml().parse().unwrap();
        let mut d = c.clone();
        d.evaluation.duration = 5.0;
        d.experiment.generations = 7;
        d.experiment.threads = 1;
        let ch = config_changes(&sealed, &d, "config.toml");
        assert_eq!(ch.len(), 1, "{ch:?}");
        assert!(
            ch[0].contains("`evaluation.duration` is 5.0") && ch[0].contains("started with 10.0"),
            "{ch:?}"
        );
        assert!(config_changes(&sealed, &c, "config.toml").is_empty());
    }

    #[test]
    fn a_chain_depends_on_every_link() {
        let a = chain(&chain("", b"x"), b"y");
        assert_ne!(a, chain(&chain("", b"y"), b"x"));
        assert_eq!(a, chain(&chain("", b"x"), b"y"));
    }
}
