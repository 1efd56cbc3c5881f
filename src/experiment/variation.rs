//! The robot genome's variation operators behind the generic NSGA-II `Variation` trait.

use crate::genome::{crossover, graft, mutate, Genome, GenomeParams};
use crate::moo::Variation;
use rand::Rng;

/// Sims crossover or grafting (chosen per pair) and Sims mutation.
pub struct RobotVariation<'a> {
    pub params: &'a GenomeParams,
    /// Fraction of crossed pairs that are grafted instead of crossed.
    pub graft_fraction: f64,
}

impl Variation for RobotVariation<'_> {
    type Genome = Genome;

    fn crossover(&self, a: &Genome, b: &Genome, rng: &mut impl Rng) -> (Genome, Genome) {
        if rng.random_bool(self.graft_fraction) {
            (graft(a, b, rng, self.params), graft(b, a, rng, self.params))
        } else {
            crossover(a, b, rng)
        }
    }

    fn mutate(&self, g: &mut Genome, rng: &mut impl Rng) {
        mutate(g, rng, self.params);
    }
}
