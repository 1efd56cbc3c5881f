//! Sims-style mutation (Sims 1994 §6; docs/genome.md §4.1).
//!
//! In Sims' order: (1) node parameters, (2) a new random node, (3) edge parameters,
//! including redirection, (4) new and removed edges, then the global controller, and (5)
//! garbage collection of nodes unreachable from the root. Every node/edge parameter mutates
//! with probability `min(1, expected_changes / P)`, P the genome's parameter count, so
//! larger genomes change less per gene and every mutation changes `expected_changes`
//! parameters on average. docs/genome.md lists the steps and rates.

use rand::Rng;

use super::params::MutationParams;
use super::random::{gaussian, joint_range_bounds, prob, random_edge, random_node};
use super::{
    Face, Genome, GenomeParams, JointAxis, Layer, Mlp, SensorChannel, MAX_HIDDEN_LAYERS,
    MAX_HIDDEN_NEURONS, MAX_RECURSION, MAX_SIZE, MIN_HIDDEN_NEURONS, MIN_RECURSION, MIN_SIZE,
    SENSOR_SLOTS,
};

/// Mutable parameters per node: 3 sizes, recursion limit, joint axis, joint range, 7
/// sensor slots, the local MLP (one parameter: when picked, `mutate_mlp` changes it).
pub const NODE_PARAMS: usize = 3 + 1 + 1 + 1 + SENSOR_SLOTS + 1;
/// Mutable parameters per edge: target, face, u, v, rotation, reflect, terminal_only.
pub const EDGE_PARAMS: usize = 7;

/// Mutates `genome` in place and garbage-collects it. The result is valid if the input was.
pub fn mutate(genome: &mut Genome, rng: &mut impl Rng, params: &GenomeParams) {
    let mp = &params.mutation;
    let total = NODE_PARAMS * genome.nodes.len() + EDGE_PARAMS * genome.edges.len() + 1;
    let p = prob(mp.expected_changes / total as f64);

    // 1. Node parameters.
    let (jlo, jhi) = joint_range_bounds(params);
    let rlo = params.recursion_limit[0].clamp(MIN_RECURSION, MAX_RECURSION);
    let rhi = params.recursion_limit[1].clamp(rlo, MAX_RECURSION);
    for node in &mut genome.nodes {
        for s in &mut node.size {
            if rng.random_bool(p) {
                *s = step(rng, *s, MIN_SIZE, MAX_SIZE, mp.scalar_sigma);
            }
        }
        if rng.random_bool(p) {
            node.recursion_limit = step_int(rng, node.recursion_limit, rlo, rhi);
        }
        if rng.random_bool(p) {
            node.joint.axis = redraw(rng, node.joint.axis, &JointAxis::ALL);
        }
        if rng.random_bool(p) {
            node.joint.range = step(rng, node.joint.range, jlo, jhi, mp.scalar_sigma);
        }
        for s in &mut node.sensors {
            if rng.random_bool(p) {
                *s = redraw(rng, *s, &SensorChannel::ALL);
            }
        }
        if rng.random_bool(p) {
            mutate_mlp(&mut node.controller, rng, params);
        }
    }

    // 2. A new random node, attached by a new edge from a random node with room for it.
    if genome.nodes.len() < params.max_nodes && rng.random_bool(prob(mp.add_node_prob)) {
        if let Some(from) = node_with_room(genome, rng, params) {
            let to = genome.nodes.len();
            genome.nodes.push(random_node(rng, params));
            genome.edges.push(random_edge(rng, params, from, to));
        }
    }

    // 3. Edge parameters.
    let n = genome.nodes.len();
    for e in &mut genome.edges {
        if n > 1 && rng.random_bool(p) {
            let t = rng.random_range(0..n - 1);
            e.to = if t >= e.to { t + 1 } else { t };
        }
        if rng.random_bool(p) {
            e.face = redraw(rng, e.face, &Face::ALL);
        }
        if rng.random_bool(p) {
            e.u = step(rng, e.u, -1.0, 1.0, mp.scalar_sigma);
        }
        if rng.random_bool(p) {
            e.v = step(rng, e.v, -1.0, 1.0, mp.scalar_sigma);
        }
        if rng.random_bool(p) {
            e.rotation = redraw(rng, e.rotation, &[0, 1, 2, 3]);
        }
        if rng.random_bool(p) {
            e.reflect = !e.reflect;
        }
        if rng.random_bool(p) {
            e.terminal_only = !e.terminal_only;
        }
    }

    // 4. New and removed edges.
    if rng.random_bool(prob(mp.add_edge_prob)) {
        if let Some(from) = node_with_room(genome, rng, params) {
            let to = rng.random_range(0..genome.nodes.len());
            genome.edges.push(random_edge(rng, params, from, to));
        }
    }
    if !genome.edges.is_empty() && rng.random_bool(prob(mp.remove_edge_prob)) {
        let i = rng.random_range(0..genome.edges.len());
        genome.edges.remove(i);
    }

    if rng.random_bool(p) {
        mutate_mlp(&mut genome.global, rng, params);
    }

    // 5. Garbage collection.
    genome.gc();
}

impl Genome {
    /// A mutated copy (see [`mutate`]).
    pub fn mutated(&self, rng: &mut impl Rng, params: &GenomeParams) -> Genome {
        let mut g = self.clone();
        mutate(&mut g, rng, params);
        g
    }
}

/// A uniform node whose out-degree is below `max_edges_per_node`, if any.
fn node_with_room(genome: &Genome, rng: &mut impl Rng, params: &GenomeParams) -> Option<usize> {
    let mut degree = vec![0usize; genome.nodes.len()];
    for e in &genome.edges {
        degree[e.from] += 1;
    }
    let room: Vec<usize> = (0..degree.len())
        .filter(|&i| degree[i] < params.max_edges_per_node)
        .collect();
    if room.is_empty() {
        None
    } else {
        Some(room[rng.random_range(0..room.len())])
    }
}

/// Gaussian step of σ = `sigma` × (hi − lo), clamped to [lo, hi].
fn step(rng: &mut impl Rng, x: f64, lo: f64, hi: f64, sigma: f64) -> f64 {
    (x + gaussian(rng, sigma * (hi - lo))).clamp(lo, hi)
}

/// ±1, bouncing off the bounds; unchanged if `lo == hi`.
fn step_int(rng: &mut impl Rng, x: u8, lo: u8, hi: u8) -> u8 {
    if lo >= hi {
        return lo;
    }
    if x <= lo {
        lo + 1
    } else if x >= hi {
        hi - 1
    } else if rng.random_bool(0.5) {
        x + 1
    } else {
        x - 1
    }
}

/// A uniform value of `all` other than `x` (enums are redrawn, never kept).
pub(crate) fn redraw<T: Copy + PartialEq>(rng: &mut impl Rng, x: T, all: &[T]) -> T {
    let others: Vec<T> = all.iter().copied().filter(|&y| y != x).collect();
    if others.is_empty() {
        x
    } else {
        others[rng.random_range(0..others.len())]
    }
}

/// One of the structural changes of an MLP, chosen uniformly among those the limits allow.
#[derive(Clone, Copy, Debug)]
enum MlpChange {
    /// Add a neuron to hidden layer `h` (new incoming weights, zero outgoing: same function).
    AddNeuron(usize),
    /// Remove a neuron from hidden layer `h`.
    RemoveNeuron(usize),
    /// Insert a hidden layer before layer `l` with identity weights (≈ same function).
    AddLayer(usize),
    /// Remove hidden layer `h`, composing its two weight matrices linearly.
    RemoveLayer(usize),
}

/// Mutates an MLP: with probability `mlp_structure_prob` one structural change (if any is
/// possible), else weight perturbation.
pub fn mutate_mlp(mlp: &mut Mlp, rng: &mut impl Rng, params: &GenomeParams) {
    let mp = &params.mutation;
    if rng.random_bool(prob(mp.mlp_structure_prob)) {
        let hidden = mlp.hidden_widths();
        let mut options = Vec::new();
        for (h, &w) in hidden.iter().enumerate() {
            if w < MAX_HIDDEN_NEURONS {
                options.push(MlpChange::AddNeuron(h));
            }
            if w > MIN_HIDDEN_NEURONS {
                options.push(MlpChange::RemoveNeuron(h));
            }
            options.push(MlpChange::RemoveLayer(h));
        }
        if hidden.len() < MAX_HIDDEN_LAYERS {
            options.extend((0..mlp.layers.len()).map(MlpChange::AddLayer));
        }
        if !options.is_empty() {
            let change = options[rng.random_range(0..options.len())];
            apply_change(mlp, change, rng, params.mlp_init_sigma);
            return;
        }
    }
    perturb_weights(mlp, rng, mp);
}

fn perturb_weights(mlp: &mut Mlp, rng: &mut impl Rng, mp: &MutationParams) {
    let total = mlp.num_params();
    if total == 0 {
        return;
    }
    let p = prob(mp.weight_prob);
    let mut changed = false;
    for layer in &mut mlp.layers {
        for w in layer.weights.iter_mut().chain(layer.biases.iter_mut()) {
            if rng.random_bool(p) {
                *w += gaussian(rng, mp.weight_sigma);
                changed = true;
            }
        }
    }
    if !changed {
        let mut k = rng.random_range(0..total);
        for layer in &mut mlp.layers {
            let n = layer.weights.len() + layer.biases.len();
            if k < n {
                let w = if k < layer.weights.len() {
                    &mut layer.weights[k]
                } else {
                    &mut layer.biases[k - layer.weights.len()]
                };
                *w += gaussian(rng, mp.weight_sigma);
                break;
            }
            k -= n;
        }
    }
}

fn apply_change(mlp: &mut Mlp, change: MlpChange, rng: &mut impl Rng, init_sigma: f64) {
    match change {
        MlpChange::AddNeuron(h) => {
            let (a, b) = mlp.layers.split_at_mut(h + 1);
            let (layer, next) = (&mut a[h], &mut b[0]);
            layer
                .weights
                .extend((0..layer.inputs).map(|_| gaussian(rng, init_sigma)));
            layer.biases.push(gaussian(rng, init_sigma));
            layer.outputs += 1;
            // New column of zeros: the new neuron does not change the outputs.
            let old_in = next.inputs;
            let mut w = Vec::with_capacity(next.outputs * (old_in + 1));
            for row in next.weights.chunks(old_in) {
                w.extend_from_slice(row);
                w.push(0.0);
            }
            next.weights = w;
            next.inputs += 1;
        }
        MlpChange::RemoveNeuron(h) => {
            let (a, b) = mlp.layers.split_at_mut(h + 1);
            let (layer, next) = (&mut a[h], &mut b[0]);
            let k = rng.random_range(0..layer.outputs);
            layer
                .weights
                .drain(k * layer.inputs..(k + 1) * layer.inputs);
            layer.biases.remove(k);
            layer.outputs -= 1;
            let old_in = next.inputs;
            let mut w = Vec::with_capacity(next.outputs * (old_in - 1));
            for row in next.weights.chunks(old_in) {
                w.extend(
                    row.iter()
                        .enumerate()
                        .filter(|&(i, _)| i != k)
                        .map(|(_, &x)| x),
                );
            }
            next.weights = w;
            next.inputs -= 1;
        }
        MlpChange::AddLayer(l) => {
            let width = mlp.layers[l].inputs;
            let mut layer = Layer::zeros(width, width);
            for i in 0..width {
                layer.weights[i * width + i] = 1.0;
            }
            mlp.layers.insert(l, layer);
        }
        MlpChange::RemoveLayer(h) => {
            let a = mlp.layers.remove(h);
            let b = &mut mlp.layers[h];
            // b ∘ a ≈ (B·A) x + (B·a_bias + b_bias), ignoring a's tanh.
            let mut w = vec![0.0; b.outputs * a.inputs];
            let mut bias = b.biases.clone();
            for o in 0..b.outputs {
                for k in 0..a.outputs {
                    let bw = b.weights[o * b.inputs + k];
                    bias[o] += bw * a.biases[k];
                    for i in 0..a.inputs {
                        w[o * a.inputs + i] += bw * a.weights[k * a.inputs + i];
                    }
                }
            }
            b.inputs = a.inputs;
            b.weights = w;
            b.biases = bias;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn eval(m: &Mlp, x: &[f64]) -> Vec<f64> {
        let mut scratch = vec![0.0; 2 * m.max_width()];
        let mut out = vec![0.0; m.outputs()];
        m.forward(x, &mut scratch, &mut out);
        out
    }

    #[test]
    fn add_neuron_keeps_function() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let params = GenomeParams {
            hidden_layers: [2, 2],
            hidden_neurons: [4, 4],
            ..Default::default()
        };
        let mut m = super::super::random::random_mlp(&mut rng, &params);
        let x: Vec<f64> = (0..10).map(|i| (i as f64 * 0.37).sin()).collect();
        let before = eval(&m, &x);
        apply_change(&mut m, MlpChange::AddNeuron(1), &mut rng, 1.0);
        assert_eq!(m.hidden_widths(), vec![4, 5]);
        assert_eq!(eval(&m, &x), before);
        apply_change(&mut m, MlpChange::RemoveNeuron(0), &mut rng, 1.0);
        assert_eq!(m.hidden_widths(), vec![3, 5]);
        apply_change(&mut m, MlpChange::AddLayer(2), &mut rng, 1.0);
        assert_eq!(m.hidden_widths(), vec![3, 5, 5]);
        apply_change(&mut m, MlpChange::RemoveLayer(0), &mut rng, 1.0);
        assert_eq!(m.hidden_widths(), vec![5, 5]);
        assert_eq!((m.inputs(), m.outputs()), (10, 3));
        for l in &m.layers {
            assert_eq!(l.weights.len(), l.inputs * l.outputs);
        }
    }

    #[test]
    fn redraw_always_changes() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..100 {
            assert_ne!(redraw(&mut rng, Face::PosX, &Face::ALL), Face::PosX);
            assert_ne!(redraw(&mut rng, 2u8, &[0, 1, 2, 3]), 2);
        }
    }
}
