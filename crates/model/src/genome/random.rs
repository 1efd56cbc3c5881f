//! Random genomes for the initial population (paper §3.3: 80 random robots).

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use super::{
    Edge, Face, Genome, GenomeParams, JointAxis, JointGene, Layer, Mlp, Node, SensorChannel,
    GENOME_FORMAT_VERSION, MAX_HIDDEN_LAYERS, MAX_HIDDEN_NEURONS, MAX_JOINT_RANGE, MAX_RECURSION,
    MAX_SIZE, MIN_HIDDEN_NEURONS, MIN_RECURSION, MIN_SIZE, MLP_INPUTS, MLP_OUTPUTS, SENSOR_SLOTS,
};

/// Uniform integer in the inclusive range `r`, tolerating `r[0] > r[1]` (gives `r[1]`).
pub(crate) fn uniform_usize(rng: &mut impl Rng, r: [usize; 2]) -> usize {
    if r[0] >= r[1] {
        r[1]
    } else {
        rng.random_range(r[0]..=r[1])
    }
}

/// A probability for `random_bool`: clamped to [0, 1], NaN read as 0 (never panics).
pub(crate) fn prob(p: f64) -> f64 {
    if p.is_nan() {
        0.0
    } else {
        p.clamp(0.0, 1.0)
    }
}

pub(crate) fn gaussian(rng: &mut impl Rng, sigma: f64) -> f64 {
    let z: f64 = StandardNormal.sample(rng);
    sigma * z
}

/// Joint half-range bounds from the params, clipped into (0, π/2].
pub(crate) fn joint_range_bounds(params: &GenomeParams) -> (f64, f64) {
    let hi = params.joint_range[1].min(MAX_JOINT_RANGE);
    let lo = params.joint_range[0].clamp(1e-3, hi);
    (lo, hi)
}

impl Genome {
    /// A random genome: `params.nodes` nodes joined to the root by a random spanning tree
    /// (node `i > 0` hangs off a uniform earlier node), plus `params.extra_edges_per_node`
    /// edges per node to uniform targets (self-loops and cycles included). Every node is
    /// reachable, so `gc` keeps them all.
    pub fn random(rng: &mut impl Rng, params: &GenomeParams) -> Genome {
        let n = uniform_usize(rng, [params.nodes[0].max(1), params.nodes[1].max(1)]);
        let nodes: Vec<Node> = (0..n).map(|_| random_node(rng, params)).collect();
        let mut edges = Vec::new();
        // parents[i]: the earlier node whose tree edge reaches node i (parents[0] unused).
        // Edges are emitted grouped by source: tree edges first, then the extra ones.
        let parents: Vec<usize> = (0..n)
            .map(|i| if i == 0 { 0 } else { rng.random_range(0..i) })
            .collect();
        for from in 0..n {
            for (to, &p) in parents.iter().enumerate().skip(1) {
                if p == from {
                    edges.push(random_edge(rng, params, from, to));
                }
            }
            let extra = uniform_usize(rng, params.extra_edges_per_node);
            for _ in 0..extra {
                let to = rng.random_range(0..n);
                edges.push(random_edge(rng, params, from, to));
            }
        }
        Genome {
            format_version: GENOME_FORMAT_VERSION,
            nodes,
            edges,
            global: random_mlp(rng, params),
            freq_range: params.freq_range,
        }
    }
}

/// A random node: uniform sizes, recursion limit, joint axis and range, sensors; random MLP.
pub(crate) fn random_node(rng: &mut impl Rng, params: &GenomeParams) -> Node {
    let size = [0; 3].map(|_| rng.random_range(MIN_SIZE..=MAX_SIZE));
    let rlo = params.recursion_limit[0].clamp(MIN_RECURSION, MAX_RECURSION);
    let rhi = params.recursion_limit[1].clamp(rlo, MAX_RECURSION);
    let (jlo, jhi) = joint_range_bounds(params);
    let axis = JointAxis::ALL[rng.random_range(0..JointAxis::ALL.len())];
    let sensors = [0; SENSOR_SLOTS]
        .map(|_| SensorChannel::ALL[rng.random_range(0..SensorChannel::ALL.len())]);
    Node {
        size,
        recursion_limit: rng.random_range(rlo..=rhi),
        joint: JointGene {
            axis,
            range: rng.random_range(jlo..=jhi),
        },
        sensors,
        controller: random_mlp(rng, params),
    }
}

/// A random edge from `from` to `to`: uniform face, attachment point and rotation; the
/// flags with their configured probabilities.
pub(crate) fn random_edge(
    rng: &mut impl Rng,
    params: &GenomeParams,
    from: usize,
    to: usize,
) -> Edge {
    Edge {
        from,
        to,
        face: Face::ALL[rng.random_range(0..Face::ALL.len())],
        u: rng.random_range(-1.0..=1.0),
        v: rng.random_range(-1.0..=1.0),
        rotation: rng.random_range(0..4),
        reflect: rng.random_bool(prob(params.reflect_prob)),
        terminal_only: rng.random_bool(prob(params.terminal_only_prob)),
    }
}

/// A random 10 → 3 tanh MLP with `params.hidden_layers` hidden layers of
/// `params.hidden_neurons` neurons, weights and biases ~ N(0, `mlp_init_sigma`²).
pub(crate) fn random_mlp(rng: &mut impl Rng, params: &GenomeParams) -> Mlp {
    let hl = uniform_usize(
        rng,
        [
            params.hidden_layers[0].min(MAX_HIDDEN_LAYERS),
            params.hidden_layers[1].min(MAX_HIDDEN_LAYERS),
        ],
    );
    let nlo = params.hidden_neurons[0].clamp(MIN_HIDDEN_NEURONS, MAX_HIDDEN_NEURONS);
    let nhi = params.hidden_neurons[1].clamp(nlo, MAX_HIDDEN_NEURONS);
    let mut widths = vec![MLP_INPUTS];
    for _ in 0..hl {
        widths.push(rng.random_range(nlo..=nhi));
    }
    widths.push(MLP_OUTPUTS);
    let layers = widths
        .windows(2)
        .map(|w| random_layer(rng, w[0], w[1], params.mlp_init_sigma))
        .collect();
    Mlp { layers }
}

pub(crate) fn random_layer(rng: &mut impl Rng, inputs: usize, outputs: usize, sigma: f64) -> Layer {
    Layer {
        inputs,
        outputs,
        weights: (0..inputs * outputs)
            .map(|_| gaussian(rng, sigma))
            .collect(),
        biases: (0..outputs).map(|_| gaussian(rng, sigma)).collect(),
    }
}
