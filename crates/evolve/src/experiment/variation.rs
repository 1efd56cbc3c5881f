//! The robot genome's variation operators behind the generic NSGA-II `Variation` trait.

use modevo_model::genome::{
    crossover, crossover_controllers, graft, mutate, mutate_controllers, Genome, GenomeParams,
};
use modevo_moo::Variation;
use rand::Rng;

/// Sims crossover or grafting (chosen per pair) and Sims mutation; in fixed-body mode
/// (`params.fixed_body_genome` loaded) crossover and mutation of the controller genes only
/// (`genome::fixed_body`), and `graft_fraction` is not used.
pub struct RobotVariation<'a> {
    pub params: &'a GenomeParams,
    /// Fraction of crossed pairs that are grafted instead of crossed.
    pub graft_fraction: f64,
}

impl RobotVariation<'_> {
    fn fixed_body(&self) -> bool {
        self.params.fixed_body_genome.is_some()
    }
}

impl Variation for RobotVariation<'_> {
    type Genome = Genome;

    fn crossover(&self, a: &Genome, b: &Genome, rng: &mut impl Rng) -> (Genome, Genome) {
        if self.fixed_body() {
            crossover_controllers(a, b, rng)
        } else if rng.random_bool(self.graft_fraction) {
            (graft(a, b, rng, self.params), graft(b, a, rng, self.params))
        } else {
            crossover(a, b, rng)
        }
    }

    fn mutate(&self, g: &mut Genome, rng: &mut impl Rng) {
        if self.fixed_body() {
            mutate_controllers(g, rng, self.params);
        } else {
            mutate(g, rng, self.params);
        }
    }
}
