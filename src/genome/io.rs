//! Genome files: pretty JSON that round-trips exactly (serde_json with `float_roundtrip`).

use std::path::Path;

use serde::Deserialize;

use super::{Genome, GenomeError, GENOME_FORMAT_VERSION};

/// Only the version, read first so a file of another format says so instead of failing on
/// some field that changed.
#[derive(Deserialize)]
struct VersionProbe {
    format_version: u32,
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
        let probe: VersionProbe = serde_json::from_str(text).map_err(json_error)?;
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
        let text = std::fs::read_to_string(path).map_err(|source| GenomeError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Genome::from_json_str(&text).map_err(|e| e.in_path(path))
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
