//! Genome files: pretty JSON that round-trips exactly (serde_json with `float_roundtrip`).

use std::path::Path;

use serde::Deserialize;

use super::{Genome, GenomeError, GENOME_FORMAT_VERSION};

/// What a genome file held: one genome, or a list of them.
#[derive(Clone, Debug, PartialEq)]
pub enum GenomeFile {
    One(Genome),
    List(Vec<Genome>),
}

/// Only the version, read first so a file of another format says so instead of failing on
/// some field that changed.
#[derive(Deserialize)]
struct VersionProbe {
    format_version: u32,
}

/// Largest genome file modevo reads (bytes): 256 MiB. A genome is 2–25 kB of JSON (the
/// 20-module tower of tests/golden/ is 22 kB), so a list of 10 000 of the largest fits.
pub const MAX_GENOME_FILE_BYTES: u64 = 256 << 20;

fn read(path: &Path) -> Result<String, GenomeError> {
    modevo_base::read_user_text(path, MAX_GENOME_FILE_BYTES, "a genome file").map_err(|source| {
        GenomeError::Io {
            path: path.to_path_buf(),
            source,
        }
    })
}

fn json_error(e: serde_json::Error) -> GenomeError {
    let mut message = e.to_string();
    // serde_json appends " at line L column C"; the error carries them as fields.
    if let Some(i) = message.rfind(" at line ") {
        message.truncate(i);
    }
    GenomeError::Json {
        path: None,
        line: e.line(),
        column: e.column(),
        message,
    }
}

impl Genome {
    /// Parses and validates a genome from JSON text. A wrong `format_version` is reported
    /// before any other field is looked at.
    pub fn from_json_str(text: &str) -> Result<Genome, GenomeError> {
        let probe: VersionProbe = serde_json::from_str(text).map_err(|e| {
            let mut e = json_error(e);
            if let GenomeError::Json { message, .. } = &mut e {
                *message = message.replace("struct VersionProbe", "a genome object");
            }
            e
        })?;
        if probe.format_version != GENOME_FORMAT_VERSION {
            return Err(GenomeError::Invalid {
                path: None,
                field: "format_version".into(),
                reason: format!(
                    "is {}, this build reads format {GENOME_FORMAT_VERSION} only",
                    probe.format_version
                ),
            });
        }
        let genome: Genome = serde_json::from_str(text).map_err(json_error)?;
        genome.validate()?;
        Ok(genome)
    }

    /// Reads, parses and validates a genome file; errors name the file.
    pub fn load(path: impl AsRef<Path>) -> Result<Genome, GenomeError> {
        let path = path.as_ref();
        let text = read(path)?;
        Genome::from_json_str(&text).map_err(|e| e.in_path(path))
    }

    /// Reads the genomes of a JSON file: a list whose items are genomes or objects with a
    /// `genome` field (a front, a population, `modevo export` lists), or one such item.
    /// Errors name the file, and the item's index for a list.
    pub fn load_file(path: impl AsRef<Path>) -> Result<GenomeFile, GenomeError> {
        let path = path.as_ref();
        let text = read(path)?;
        let value: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| json_error(e).in_path(path))?;
        let parse = |v: &serde_json::Value| {
            Genome::from_json_str(&v.get("genome").unwrap_or(v).to_string())
        };
        match &value {
            serde_json::Value::Array(items) => items
                .iter()
                .enumerate()
                .map(|(k, v)| parse(v).map_err(|e| e.in_item(k).in_path(path)))
                .collect::<Result<_, _>>()
                .map(GenomeFile::List),
            _ => Ok(GenomeFile::One(parse(&value).map_err(|e| e.in_path(path))?)),
        }
    }

    /// The genomes of [`Genome::load_file`], one or many.
    pub fn load_list(path: impl AsRef<Path>) -> Result<Vec<Genome>, GenomeError> {
        Ok(match Genome::load_file(path)? {
            GenomeFile::One(g) => vec![g],
            GenomeFile::List(list) => list,
        })
    }

    /// Pretty-printed JSON; f64 values are written in shortest round-trip form.
    pub fn to_json_pretty(&self) -> String {
        // Serialising plain structs, vectors and enums cannot fail (non-finite floats
        // become `null`, which `validate` and parsing then reject).
        serde_json::to_string_pretty(self).expect("a genome always serialises")
    }

    /// Writes [`Genome::to_json_pretty`] and a newline to `path`.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), GenomeError> {
        let path = path.as_ref();
        let mut text = self.to_json_pretty();
        text.push('\n');
        std::fs::write(path, text).map_err(|source| GenomeError::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}
