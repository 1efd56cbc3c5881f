//! Fixed-body mode (config `[genome] fixed_body`, docs/config.md): every individual of a
//! run has the body of one given genome and only its controller evolves, so the question
//! "does evolving the morphology make robots resilient?" can be asked against runs that
//! co-evolve both.
//!
//! **Controller genes** (docs/genome.md §4.4): per node the 7 sensor slots and the local
//! MLP, and the global MLP. **Body genes**: the number of nodes and their order, each
//! node's size, recursion limit and joint gene, and every edge. `freq_range` is neither
//! (it is never mutated; random controllers take the config's). The operators here leave
//! every body gene as it was, so whatever they make develops into the parents' body.

use rand::Rng;

use super::mutate::{mutate_mlp, redraw};
use super::random::{prob, random_mlp};
use super::{Genome, GenomeParams, SensorChannel, SENSOR_SLOTS};

/// Controller parameters of a node for the mutation rate: 7 sensor slots and the local MLP
/// (one parameter: when picked, `mutate_mlp` changes it).
pub const NODE_CONTROLLER_PARAMS: usize = SENSOR_SLOTS + 1;

impl Genome {
    /// `self`'s body with random controllers: every node's sensor slots uniform over the
    /// channels and its local MLP random, then a random global MLP (the bounds of random
    /// genomes: `params.hidden_layers`, `hidden_neurons`, `mlp_init_sigma`), and
    /// `params.freq_range`. Nothing of `self`'s controllers is kept.
    pub fn with_random_controllers(&self, rng: &mut impl Rng, params: &GenomeParams) -> Genome {
        let mut g = self.clone();
        for node in &mut g.nodes {
            node.sensors = [0; SENSOR_SLOTS]
                .map(|_| SensorChannel::ALL[rng.random_range(0..SensorChannel::ALL.len())]);
            node.controller = random_mlp(rng, params);
        }
        g.global = random_mlp(rng, params);
        g.freq_range = params.freq_range;
        g
    }

    /// A member of a run's random initial population: [`Genome::random`], or with
    /// `params.fixed_body` loaded, that body with random controllers
    /// ([`Genome::with_random_controllers`]).
    pub fn random_initial(rng: &mut impl Rng, params: &GenomeParams) -> Genome {
        match &params.fixed_body_genome {
            Some(body) => body.with_random_controllers(rng, params),
            None => Genome::random(rng, params),
        }
    }

    /// True if both genomes have the same body genes (node count, sizes, recursion limits,
    /// joints, edges), whatever their controllers: then they develop into the same body.
    pub fn same_body(&self, other: &Genome) -> bool {
        self.edges == other.edges
            && self.nodes.len() == other.nodes.len()
            && self.nodes.iter().zip(&other.nodes).all(|(a, b)| {
                a.size == b.size && a.recursion_limit == b.recursion_limit && a.joint == b.joint
            })
    }
}

/// Mutation of the controller genes only (fixed-body mode). Each of the genome's
/// P = 8·nodes + 1 controller parameters (per node 7 sensor slots and the local MLP, then
/// the global MLP) mutates with probability min(1, `expected_changes` / P), as in
/// [`super::mutate`]: a sensor slot is redrawn among the other channels, an MLP goes
/// through [`mutate_mlp`] (`mlp_structure_prob`, `weight_prob`, `weight_sigma`). Body
/// genes are not touched and nothing is garbage-collected.
pub fn mutate_controllers(genome: &mut Genome, rng: &mut impl Rng, params: &GenomeParams) {
    let total = NODE_CONTROLLER_PARAMS * genome.nodes.len() + 1;
    let p = prob(params.mutation.expected_changes / total as f64);
    for node in &mut genome.nodes {
        for s in &mut node.sensors {
            if rng.random_bool(p) {
                *s = redraw(rng, *s, &SensorChannel::ALL);
            }
        }
        if rng.random_bool(p) {
            mutate_mlp(&mut node.controller, rng, params);
        }
    }
    if rng.random_bool(p) {
        mutate_mlp(&mut genome.global, rng, params);
    }
}

/// Crossover of the controller genes only (fixed-body mode): the parents' controllers are
/// lined up as units — the global MLP, then each node's sensors and local MLP in node
/// order (n + 1 units) — and, as in Sims crossover, 1 or 2 points (only 1 for two units)
/// are drawn in 1..=n. Child 1 takes units from `a` before the first point, from `b`
/// between the points and from `a` after the second; child 2 the other way round. Each
/// child keeps the body genes of the parent it starts with; the parents must have the same
/// number of nodes (fixed-body runs share one body), else the children are copies.
pub fn crossover_controllers(a: &Genome, b: &Genome, rng: &mut impl Rng) -> (Genome, Genome) {
    if a.nodes.len() != b.nodes.len() {
        return (a.clone(), b.clone());
    }
    let units = a.nodes.len() + 1;
    let k = if units >= 3 {
        rng.random_range(1..=2)
    } else {
        1
    };
    let mut points = Vec::with_capacity(k);
    while points.len() < k {
        let c = rng.random_range(1..units);
        if !points.contains(&c) {
            points.push(c);
        }
    }
    let from_second = |unit: usize| points.iter().filter(|&&c| c <= unit).count() % 2 == 1;
    let child = |first: &Genome, second: &Genome| {
        let mut g = first.clone();
        if from_second(0) {
            g.global = second.global.clone();
        }
        for (i, node) in g.nodes.iter_mut().enumerate() {
            if from_second(i + 1) {
                node.sensors = second.nodes[i].sensors;
                node.controller = second.nodes[i].controller.clone();
            }
        }
        g
    };
    (child(a, b), child(b, a))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::genome::examples::quadruped_genome;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn controller_operators_keep_the_body_and_change_controllers() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let params = GenomeParams::default();
        let body = quadruped_genome();
        let mut a = body.with_random_controllers(&mut rng, &params);
        let mut b = body.with_random_controllers(&mut rng, &params);
        assert!(a.same_body(&body) && b.same_body(&body));
        assert_ne!(a, b);
        let (mut mutated, mut crossed) = (0, 0);
        for _ in 0..200 {
            let before = a.clone();
            mutate_controllers(&mut a, &mut rng, &params);
            a.validate().unwrap();
            assert!(a.same_body(&body));
            mutated += usize::from(a != before);
            let (c, d) = crossover_controllers(&a, &b, &mut rng);
            for x in [&c, &d] {
                x.validate().unwrap();
                assert!(x.same_body(&body));
            }
            crossed += usize::from(c != a && c != b);
            b = d;
        }
        assert!(
            mutated > 100,
            "{mutated} of 200 mutations changed the genome"
        );
        assert!(
            crossed > 50,
            "{crossed} of 200 crossovers mixed the parents"
        );
    }

    #[test]
    fn same_body_sees_body_genes_only() {
        let body = quadruped_genome();
        let mut g = body.clone();
        g.nodes[1].controller.layers[0].biases[0] += 1.0;
        g.nodes[1].sensors[0] = SensorChannel::Touch;
        g.global.layers[0].biases[1] = 2.0;
        assert!(g.same_body(&body));
        for change in 0..4 {
            let mut h = body.clone();
            match change {
                0 => h.nodes[1].size[0] = 0.06,
                1 => h.nodes[1].joint.range = 0.3,
                2 => h.edges[0].u = 0.5,
                _ => h.nodes.truncate(1),
            }
            assert!(!h.same_body(&body), "change {change}");
        }
    }
}
