//! Genome invariants and the error that names the offending field.

use std::path::{Path, PathBuf};

use super::{
    Genome, Mlp, GENOME_FORMAT_VERSION, MAX_HIDDEN_LAYERS, MAX_HIDDEN_NEURONS, MAX_JOINT_RANGE,
    MAX_RECURSION, MAX_SIZE, MIN_HIDDEN_NEURONS, MIN_RECURSION, MIN_SIZE, MLP_INPUTS, MLP_OUTPUTS,
};

/// Why a genome could not be read or is not valid. The message names the file (when there
/// is one), the field path (e.g. `nodes[2].size[1]`) or the JSON line and column, and the
/// reason.
#[derive(Debug, thiserror::Error)]
pub enum GenomeError {
    /// A value breaks an invariant.
    #[error("{}invalid genome: `{field}` {reason}", in_file(.path))]
    Invalid {
        path: Option<PathBuf>,
        field: String,
        reason: String,
    },
    /// JSON syntax error or a value of the wrong shape (serde_json's line and column).
    #[error("{}genome JSON error at line {line}, column {column}: {message}", in_file(.path))]
    Json {
        path: Option<PathBuf>,
        line: usize,
        column: usize,
        message: String,
    },
    /// The file could not be read or written.
    #[error("genome file {}: {source}", .path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

fn in_file(path: &Option<PathBuf>) -> String {
    path.as_ref()
        .map_or(String::new(), |p| format!("{}: ", p.display()))
}

impl GenomeError {
    fn invalid(field: impl Into<String>, reason: impl Into<String>) -> GenomeError {
        GenomeError::Invalid {
            path: None,
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// The same error, attributed to the file at `file`.
    pub fn in_path(self, file: &Path) -> GenomeError {
        match self {
            GenomeError::Invalid { field, reason, .. } => GenomeError::Invalid {
                path: Some(file.to_path_buf()),
                field,
                reason,
            },
            GenomeError::Json {
                line,
                column,
                message,
                ..
            } => GenomeError::Json {
                path: Some(file.to_path_buf()),
                line,
                column,
                message,
            },
            e @ GenomeError::Io { .. } => e,
        }
    }

    /// The same error, for item `index` of a list of genomes. A JSON error's line and
    /// column would point into the item, not the file, so it becomes an `Invalid` error of
    /// the item.
    pub fn in_item(self, index: usize) -> GenomeError {
        match self {
            GenomeError::Invalid {
                path,
                field,
                reason,
            } => GenomeError::Invalid {
                path,
                field: format!("[{index}].{field}"),
                reason,
            },
            GenomeError::Json { path, message, .. } => GenomeError::Invalid {
                path,
                field: format!("[{index}]"),
                reason: format!("is not a genome: {message}"),
            },
            e @ GenomeError::Io { .. } => e,
        }
    }

    /// The field path of an `Invalid` error.
    pub fn field(&self) -> Option<&str> {
        match self {
            GenomeError::Invalid { field, .. } => Some(field),
            _ => None,
        }
    }
}

fn in_range(field: String, x: f64, lo: f64, hi: f64) -> Result<(), GenomeError> {
    if x.is_finite() && x >= lo && x <= hi {
        Ok(())
    } else {
        Err(GenomeError::invalid(
            field,
            format!("is {x}, must be in [{lo}, {hi}]"),
        ))
    }
}

impl Genome {
    /// Checks every invariant: format version, at least one node, sizes in [0.05, 0.10] m,
    /// recursion limits 1..=4, joint ranges in (0, π/2], finite numbers, edge endpoints that
    /// exist, (u, v) in [-1, 1]², rotations 0..=3, MLP shapes (10 inputs, 3 outputs, at most
    /// 3 hidden layers of 3..=10 neurons, consistent weight and bias lengths), and a
    /// frequency range 0 < lo ≤ hi. The first violation found is returned.
    pub fn validate(&self) -> Result<(), GenomeError> {
        if self.format_version != GENOME_FORMAT_VERSION {
            return Err(GenomeError::invalid(
                "format_version",
                format!(
                    "is {}, this build reads format {GENOME_FORMAT_VERSION} only",
                    self.format_version
                ),
            ));
        }
        if self.nodes.is_empty() {
            return Err(GenomeError::invalid(
                "nodes",
                "is empty, a genome needs at least the root node",
            ));
        }
        let n = self.nodes.len();
        for (i, node) in self.nodes.iter().enumerate() {
            for (k, &s) in node.size.iter().enumerate() {
                in_range(format!("nodes[{i}].size[{k}]"), s, MIN_SIZE, MAX_SIZE)?;
            }
            if !(MIN_RECURSION..=MAX_RECURSION).contains(&node.recursion_limit) {
                return Err(GenomeError::invalid(
                    format!("nodes[{i}].recursion_limit"),
                    format!(
                        "is {}, must be in {MIN_RECURSION}..={MAX_RECURSION}",
                        node.recursion_limit
                    ),
                ));
            }
            let r = node.joint.range;
            if !(r.is_finite() && r > 0.0 && r <= MAX_JOINT_RANGE) {
                return Err(GenomeError::invalid(
                    format!("nodes[{i}].joint.range"),
                    format!("is {r}, must be in (0, π/2 = {MAX_JOINT_RANGE}]"),
                ));
            }
            check_mlp(&node.controller, &format!("nodes[{i}].controller"))?;
        }
        for (j, e) in self.edges.iter().enumerate() {
            for (name, idx) in [("from", e.from), ("to", e.to)] {
                if idx >= n {
                    return Err(GenomeError::invalid(
                        format!("edges[{j}].{name}"),
                        format!("is {idx}, but there is no such node (the genome has {n})"),
                    ));
                }
            }
            in_range(format!("edges[{j}].u"), e.u, -1.0, 1.0)?;
            in_range(format!("edges[{j}].v"), e.v, -1.0, 1.0)?;
            if e.rotation > 3 {
                return Err(GenomeError::invalid(
                    format!("edges[{j}].rotation"),
                    format!("is {}, must be 0..=3 quarter turns", e.rotation),
                ));
            }
        }
        check_mlp(&self.global, "global")?;
        let [lo, hi] = self.freq_range;
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
            return Err(GenomeError::invalid(
                "freq_range",
                format!("is [{lo}, {hi}], must satisfy 0 < lo <= hi"),
            ));
        }
        Ok(())
    }
}

/// A controller MLP: 10 inputs, 3 outputs, at most 3 hidden layers of 3..=10 neurons,
/// chained widths, `inputs × outputs` weights and `outputs` biases per layer, all finite.
fn check_mlp(mlp: &Mlp, at: &str) -> Result<(), GenomeError> {
    let nl = mlp.layers.len();
    if nl == 0 || nl > MAX_HIDDEN_LAYERS + 1 {
        return Err(GenomeError::invalid(
            format!("{at}.layers"),
            format!(
                "has {nl} layers, must have 1 to {} (0 to {MAX_HIDDEN_LAYERS} hidden)",
                MAX_HIDDEN_LAYERS + 1
            ),
        ));
    }
    for (l, layer) in mlp.layers.iter().enumerate() {
        let f = |name: &str| format!("{at}.layers[{l}].{name}");
        let want_in = if l == 0 {
            MLP_INPUTS
        } else {
            mlp.layers[l - 1].outputs
        };
        if layer.inputs != want_in {
            let why = if l == 0 {
                format!(
                    "is {}, the controller has {MLP_INPUTS} inputs",
                    layer.inputs
                )
            } else {
                format!(
                    "is {}, must equal layers[{}].outputs = {want_in}",
                    layer.inputs,
                    l - 1
                )
            };
            return Err(GenomeError::invalid(f("inputs"), why));
        }
        if l + 1 == nl {
            if layer.outputs != MLP_OUTPUTS {
                return Err(GenomeError::invalid(
                    f("outputs"),
                    format!(
                        "is {}, the controller has {MLP_OUTPUTS} outputs",
                        layer.outputs
                    ),
                ));
            }
        } else if !(MIN_HIDDEN_NEURONS..=MAX_HIDDEN_NEURONS).contains(&layer.outputs) {
            return Err(GenomeError::invalid(
                f("outputs"),
                format!(
                    "is {}, a hidden layer has {MIN_HIDDEN_NEURONS} to {MAX_HIDDEN_NEURONS} neurons",
                    layer.outputs
                ),
            ));
        }
        if layer.weights.len() != layer.inputs * layer.outputs {
            return Err(GenomeError::invalid(
                f("weights"),
                format!(
                    "has {} values, must have inputs × outputs = {}",
                    layer.weights.len(),
                    layer.inputs * layer.outputs
                ),
            ));
        }
        if layer.biases.len() != layer.outputs {
            return Err(GenomeError::invalid(
                f("biases"),
                format!(
                    "has {} values, must have outputs = {}",
                    layer.biases.len(),
                    layer.outputs
                ),
            ));
        }
        if let Some(k) = layer.weights.iter().position(|w| !w.is_finite()) {
            return Err(GenomeError::invalid(
                format!("{}[{k}]", f("weights")),
                "is not finite",
            ));
        }
        if let Some(k) = layer.biases.iter().position(|w| !w.is_finite()) {
            return Err(GenomeError::invalid(
                format!("{}[{k}]", f("biases")),
                "is not finite",
            ));
        }
    }
    Ok(())
}
