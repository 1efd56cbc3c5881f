//! Bounds and rates of the variation operators (config `[genome]`, `[genome.mutation]`).

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::{
    Genome, GenomeFile, MAX_HIDDEN_LAYERS, MAX_HIDDEN_NEURONS, MAX_JOINT_RANGE, MAX_RECURSION,
    MIN_HIDDEN_NEURONS, MIN_RECURSION,
};

/// Bounds of random genomes and caps that keep variation from bloating them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GenomeParams {
    /// Number of nodes of a random genome, inclusive range (default 1–5).
    pub nodes: [usize; 2],
    /// Extra out-edges per node of a random genome beyond the spanning tree that connects
    /// every node to the root, inclusive range (default 0–2). Their targets are uniform over
    /// all nodes, so self-loops and cycles appear.
    pub extra_edges_per_node: [usize; 2],
    /// Mutation and grafting never make a genome with more nodes than this (default 10).
    pub max_nodes: usize,
    /// Mutation never gives a node more out-edges than this (default 4).
    pub max_edges_per_node: usize,
    /// Recursion limits of random nodes, inclusive, within 1..=4 (default 1–4).
    pub recursion_limit: [u8; 2],
    /// Joint half-ranges of random nodes and the clamp for mutations (rad; default
    /// 0.1–π/2).
    pub joint_range: [f64; 2],
    /// Probability that a random edge has `reflect` set (default 0.25).
    pub reflect_prob: f64,
    /// Probability that a random edge is `terminal_only` (default 0.2).
    pub terminal_only_prob: f64,
    /// Oscillation frequency range written into every new genome (Hz; default 0.25–2).
    pub freq_range: [f64; 2],
    /// Hidden layers of random MLPs, inclusive, within 0..=3 (default 0–3).
    pub hidden_layers: [usize; 2],
    /// Neurons per hidden layer of random MLPs, inclusive, within 3..=10 (default 3–10).
    pub hidden_neurons: [usize; 2],
    /// Standard deviation of random MLP weights and biases (default 1).
    pub mlp_init_sigma: f64,
    /// Fixed-body mode (docs/config.md, `crates/model/src/genome/fixed_body.rs`): the genome file whose
    /// body every individual of a run has; only the controller genes evolve. A relative
    /// path is taken from the config file's folder. Absent (the default): bodies evolve.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fixed_body: Option<PathBuf>,
    /// The genome `fixed_body` names, as [`GenomeParams::load_fixed_body`] read it
    /// (`Config::load` and `Config::from_toml` do). Never written to TOML.
    #[serde(skip)]
    pub fixed_body_genome: Option<Arc<Genome>>,
    pub mutation: MutationParams,
}

/// The copy of the fixed body in a run folder, which the folder's `config.toml` names.
pub const FIXED_BODY_FILE: &str = "fixed_body.json";

impl Default for GenomeParams {
    fn default() -> Self {
        GenomeParams {
            nodes: [1, 5],
            extra_edges_per_node: [0, 2],
            max_nodes: 10,
            max_edges_per_node: 4,
            recursion_limit: [1, 4],
            joint_range: [0.1, std::f64::consts::FRAC_PI_2],
            reflect_prob: 0.25,
            terminal_only_prob: 0.2,
            freq_range: [0.25, 2.0],
            hidden_layers: [0, 3],
            hidden_neurons: [3, 10],
            mlp_init_sigma: 1.0,
            fixed_body: None,
            fixed_body_genome: None,
            mutation: MutationParams::default(),
        }
    }
}

/// Rates of Sims-style mutation (Sims 1994 §6). See docs/genome.md §4.1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MutationParams {
    /// Expected number of node/edge parameter changes per mutation: each of the genome's
    /// P parameters (14 per node, 7 per edge, 1 for the global MLP) mutates with
    /// probability min(1, this / P) (default 1.5).
    pub expected_changes: f64,
    /// Gaussian step of a scalar gene as a fraction of its range (default 0.1).
    pub scalar_sigma: f64,
    /// Probability of adding a random node, attached by a new edge (default 0.1).
    pub add_node_prob: f64,
    /// Probability of adding a random edge (default 0.1).
    pub add_edge_prob: f64,
    /// Probability of removing a random edge (default 0.1).
    pub remove_edge_prob: f64,
    /// When an MLP mutates: probability that its structure changes (add/remove a neuron or
    /// a hidden layer) rather than its weights (default 0.2).
    pub mlp_structure_prob: f64,
    /// When MLP weights mutate: probability of each weight or bias being perturbed; at
    /// least one always is (default 0.1).
    pub weight_prob: f64,
    /// Standard deviation of a weight perturbation (default 0.2, a fifth of the init σ).
    pub weight_sigma: f64,
}

impl Default for MutationParams {
    fn default() -> Self {
        MutationParams {
            expected_changes: 1.5,
            scalar_sigma: 0.1,
            add_node_prob: 0.1,
            add_edge_prob: 0.1,
            remove_edge_prob: 0.1,
            mlp_structure_prob: 0.2,
            weight_prob: 0.1,
            weight_sigma: 0.2,
        }
    }
}

impl GenomeParams {
    /// Reads the genome `fixed_body` names into `fixed_body_genome` (clears it when
    /// `fixed_body` is absent). A relative path is taken from `base` (the config file's
    /// folder; `None`: the current directory). The file holds one genome, or one object
    /// with a `genome` field (a line of `fronts.jsonl`, an item of `final_front.json`).
    /// On error returns the key (`fixed_body`) and the reason, which names the file.
    pub fn load_fixed_body(&mut self, base: Option<&Path>) -> Result<(), (String, String)> {
        self.fixed_body_genome = None;
        let Some(given) = &self.fixed_body else {
            return Ok(());
        };
        let bad = |r: String| Err(("fixed_body".to_owned(), r));
        if given.as_os_str().is_empty() {
            return bad("is empty: it must be the path of a genome file".into());
        }
        let path = match base {
            Some(b) if given.is_relative() => b.join(given),
            _ => given.clone(),
        };
        let shown = format!("is {:?}", given.display().to_string());
        match Genome::load_file(&path) {
            Ok(GenomeFile::One(g)) => {
                self.fixed_body_genome = Some(Arc::new(g));
                Ok(())
            }
            Ok(GenomeFile::List(list)) => bad(format!(
                "{shown}: {} holds a list of {} genomes, the body must be one genome (e.g. a \
                 run's robots/front_NN/genome.json)",
                path.display(),
                list.len()
            )),
            Err(e) => bad(format!("{shown}: {e}")),
        }
    }

    /// Checks the bounds; on error returns the key (relative to `[genome]`, e.g.
    /// `mutation.add_node_prob`) and the reason.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let bad = |k: &str, r: String| Err((k.to_owned(), r));
        let range = |k: &str, r: [usize; 2], lo: usize, hi: usize| {
            if r[0] < lo || r[0] > r[1] || r[1] > hi {
                bad(
                    k,
                    format!("is {r:?}, must be [lo, hi] with {lo} <= lo <= hi <= {hi}"),
                )
            } else {
                Ok(())
            }
        };
        if self.max_nodes == 0 {
            return bad("max_nodes", "must be at least 1".into());
        }
        range("nodes", self.nodes, 1, self.max_nodes)?;
        range(
            "extra_edges_per_node",
            self.extra_edges_per_node,
            0,
            usize::MAX,
        )?;
        if self.max_edges_per_node == 0 {
            return bad("max_edges_per_node", "must be at least 1".into());
        }
        let rl = self.recursion_limit.map(usize::from);
        range(
            "recursion_limit",
            rl,
            MIN_RECURSION.into(),
            MAX_RECURSION.into(),
        )?;
        range("hidden_layers", self.hidden_layers, 0, MAX_HIDDEN_LAYERS)?;
        range(
            "hidden_neurons",
            self.hidden_neurons,
            MIN_HIDDEN_NEURONS,
            MAX_HIDDEN_NEURONS,
        )?;
        let [jlo, jhi] = self.joint_range;
        if !(jlo.is_finite()
            && jhi.is_finite()
            && jlo > 0.0
            && jlo <= jhi
            && jhi <= MAX_JOINT_RANGE)
        {
            return bad(
                "joint_range",
                format!("is [{jlo}, {jhi}], must satisfy 0 < lo <= hi <= π/2"),
            );
        }
        let [flo, fhi] = self.freq_range;
        if !(flo.is_finite() && fhi.is_finite() && flo > 0.0 && flo <= fhi) {
            return bad(
                "freq_range",
                format!("is [{flo}, {fhi}], must satisfy 0 < lo <= hi"),
            );
        }
        let m = &self.mutation;
        let probs = [
            ("reflect_prob", self.reflect_prob),
            ("terminal_only_prob", self.terminal_only_prob),
            ("mutation.add_node_prob", m.add_node_prob),
            ("mutation.add_edge_prob", m.add_edge_prob),
            ("mutation.remove_edge_prob", m.remove_edge_prob),
            ("mutation.mlp_structure_prob", m.mlp_structure_prob),
            ("mutation.weight_prob", m.weight_prob),
        ];
        for (k, p) in probs {
            if !(0.0..=1.0).contains(&p) {
                return bad(k, format!("is {p}, must be a probability in [0, 1]"));
            }
        }
        let nonneg = [
            ("mlp_init_sigma", self.mlp_init_sigma),
            ("mutation.scalar_sigma", m.scalar_sigma),
            ("mutation.weight_sigma", m.weight_sigma),
        ];
        for (k, x) in nonneg {
            if !(x.is_finite() && x >= 0.0) {
                return bad(k, format!("is {x}, must be a number >= 0"));
            }
        }
        if !(m.expected_changes.is_finite() && m.expected_changes > 0.0) {
            return bad(
                "mutation.expected_changes",
                format!("is {}, must be a positive number", m.expected_changes),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        assert_eq!(GenomeParams::default().validate(), Ok(()));
        let p = GenomeParams {
            nodes: [0, 3],
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().0, "nodes");
        let p = GenomeParams {
            recursion_limit: [1, 5],
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().0, "recursion_limit");
        let mut p = GenomeParams::default();
        p.mutation.add_edge_prob = 1.5;
        assert_eq!(p.validate().unwrap_err().0, "mutation.add_edge_prob");
        let toml_like: GenomeParams = serde_json::from_str(r#"{"nodes": [2, 4]}"#).unwrap();
        assert_eq!(toml_like.nodes, [2, 4]);
        assert!(serde_json::from_str::<GenomeParams>(r#"{"node": [2, 4]}"#).is_err());
    }
}
