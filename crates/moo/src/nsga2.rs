//! A complete sequential NSGA-II loop over the building blocks, for benchmarks and tests.
//! Runners with parallel evaluation or checkpoints can reuse [`make_offspring`] and
//! [`survive`] in their own loop.

use rand::Rng;

use super::{crowded_tournament, survive, RankCrowding, Sense};

/// How genomes are recombined and perturbed.
pub trait Variation {
    type Genome: Clone;

    /// Two children of two parents.
    fn crossover(
        &self,
        a: &Self::Genome,
        b: &Self::Genome,
        rng: &mut impl Rng,
    ) -> (Self::Genome, Self::Genome);

    /// Perturbs a genome in place.
    fn mutate(&self, genome: &mut Self::Genome, rng: &mut impl Rng);
}

/// What is optimised: random genomes, their objective vectors, and each objective's sense.
pub trait Problem: Variation {
    /// A random genome for the initial population.
    fn random(&self, rng: &mut impl Rng) -> Self::Genome;

    /// Objective vector of a genome, one value per entry of [`Problem::senses`]. Must be
    /// deterministic and never NaN.
    fn evaluate(&self, genome: &Self::Genome) -> Vec<f64>;

    /// Sense of each objective.
    fn senses(&self) -> Vec<Sense>;
}

/// Parameters of [`run`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Nsga2Config {
    /// Population size μ, also the number of offspring λ per generation.
    pub population: usize,
    /// Generations after the initial population.
    pub generations: usize,
    /// Probability that a pair of parents is crossed rather than copied.
    pub crossover_prob: f64,
    /// Probability that a child is passed to [`Variation::mutate`] (per-gene rates, if
    /// any, live in the operator itself).
    pub mutation_prob: f64,
}

/// Genomes with their objective vectors, index-aligned.
#[derive(Clone, Debug, PartialEq)]
pub struct Population<G> {
    pub genomes: Vec<G>,
    pub objectives: Vec<Vec<f64>>,
}

impl<G> Population<G> {
    /// Number of members.
    pub fn len(&self) -> usize {
        self.genomes.len()
    }

    /// Whether there are no members.
    pub fn is_empty(&self) -> bool {
        self.genomes.is_empty()
    }
}

/// `count` children of `parents`: pairs chosen by [`crowded_tournament`] on `rc`, crossed
/// with probability `crossover_prob`, each child mutated with probability `mutation_prob`.
/// Children come in sibling pairs; an odd `count` drops the last sibling.
pub fn make_offspring<V: Variation>(
    variation: &V,
    parents: &[V::Genome],
    rc: &RankCrowding,
    count: usize,
    crossover_prob: f64,
    mutation_prob: f64,
    rng: &mut impl Rng,
) -> Vec<V::Genome> {
    assert_eq!(
        parents.len(),
        rc.len(),
        "parents and rank/crowding differ in length"
    );
    let mut children = Vec::with_capacity(count + 1);
    while children.len() < count {
        let a = &parents[crowded_tournament(rc, rng)];
        let b = &parents[crowded_tournament(rc, rng)];
        let (mut c1, mut c2) = if rng.random_bool(crossover_prob.clamp(0.0, 1.0)) {
            variation.crossover(a, b, rng)
        } else {
            (a.clone(), b.clone())
        };
        for c in [&mut c1, &mut c2] {
            if rng.random_bool(mutation_prob.clamp(0.0, 1.0)) {
                variation.mutate(c, rng);
            }
        }
        children.push(c1);
        children.push(c2);
    }
    children.truncate(count);
    children
}

/// Duplicate elimination (pymoo's `eliminate_duplicates`): every child whose `key` equals a
/// parent's or an earlier child's is replaced by a fresh one — a parent chosen by
/// [`crowded_tournament`], mutated — until its key is new, at most `tries` times (then the
/// last try is kept). Returns how many children were replaced.
pub fn replace_duplicates<V: Variation, K: Eq + std::hash::Hash>(
    variation: &V,
    parents: &[V::Genome],
    rc: &RankCrowding,
    children: &mut [V::Genome],
    key: impl Fn(&V::Genome) -> K,
    tries: usize,
    rng: &mut impl Rng,
) -> usize {
    let mut seen: std::collections::HashSet<K> = parents.iter().map(&key).collect();
    let mut replaced = 0;
    for child in children.iter_mut() {
        let mut k = key(child);
        if seen.contains(&k) {
            replaced += 1;
            for _ in 0..tries {
                let mut fresh = parents[crowded_tournament(rc, rng)].clone();
                variation.mutate(&mut fresh, rng);
                *child = fresh;
                k = key(child);
                if !seen.contains(&k) {
                    break;
                }
            }
        }
        seen.insert(k);
    }
    replaced
}

/// NSGA-II: a random population, then `generations` rounds of offspring by crowded
/// tournament and variation, and (μ+λ) survival. Returns the final population (survivors
/// in ascending index order of the merged parents+offspring list). Deterministic per RNG.
pub fn run<P: Problem>(
    problem: &P,
    config: &Nsga2Config,
    rng: &mut impl Rng,
) -> Population<P::Genome> {
    let senses = problem.senses();
    let genomes: Vec<P::Genome> = (0..config.population)
        .map(|_| problem.random(rng))
        .collect();
    let objectives = genomes.iter().map(|g| problem.evaluate(g)).collect();
    let mut pop = Population {
        genomes,
        objectives,
    };
    if pop.is_empty() {
        return pop;
    }
    for _ in 0..config.generations {
        let rc = RankCrowding::new(&pop.objectives, &senses);
        let children = make_offspring(
            problem,
            &pop.genomes,
            &rc,
            config.population,
            config.crossover_prob,
            config.mutation_prob,
            rng,
        );
        pop.objectives
            .extend(children.iter().map(|g| problem.evaluate(g)));
        pop.genomes.extend(children);
        let keep = survive(&pop.objectives, &senses, config.population);
        pop = select(pop, &keep);
    }
    pop
}

/// The members at `keep` (ascending, distinct indices).
fn select<G>(pop: Population<G>, keep: &[usize]) -> Population<G> {
    let mut wanted = keep.iter().peekable();
    let mut out = Population {
        genomes: Vec::with_capacity(keep.len()),
        objectives: Vec::with_capacity(keep.len()),
    };
    for (i, (g, o)) in pop.genomes.into_iter().zip(pop.objectives).enumerate() {
        if wanted.peek() == Some(&&i) {
            wanted.next();
            out.genomes.push(g);
            out.objectives.push(o);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{fast_non_dominated_sort, hypervolume_2d};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Schaffer's problem: minimise x² and (x-2)², x in [-10, 10]. Pareto set x in [0, 2].
    struct Schaffer;

    impl Variation for Schaffer {
        type Genome = f64;
        fn crossover(&self, a: &f64, b: &f64, rng: &mut impl Rng) -> (f64, f64) {
            let t: f64 = rng.random();
            (t * a + (1.0 - t) * b, (1.0 - t) * a + t * b)
        }
        fn mutate(&self, x: &mut f64, rng: &mut impl Rng) {
            *x = (*x + rng.random_range(-0.5..0.5)).clamp(-10.0, 10.0);
        }
    }

    impl Problem for Schaffer {
        fn random(&self, rng: &mut impl Rng) -> f64 {
            rng.random_range(-10.0..10.0)
        }
        fn evaluate(&self, x: &f64) -> Vec<f64> {
            vec![x * x, (x - 2.0) * (x - 2.0)]
        }
        fn senses(&self) -> Vec<Sense> {
            vec![Sense::Minimize; 2]
        }
    }

    const CONFIG: Nsga2Config = Nsga2Config {
        population: 20,
        generations: 30,
        crossover_prob: 0.9,
        mutation_prob: 0.5,
    };

    #[test]
    fn schaffer_converges_to_the_pareto_set() {
        let pop = run(&Schaffer, &CONFIG, &mut ChaCha8Rng::seed_from_u64(1));
        assert_eq!(pop.len(), 20);
        assert!(pop.genomes.iter().all(|&x| (-0.05..=2.05).contains(&x)));
        // The continuous front f2 = (√f1 - 2)² has HV 16 - 8/3 ≈ 13.33 at (4,4); 20 points
        // reach a little less (this seed: 12.88).
        let front = &fast_non_dominated_sort(&pop.objectives, &Schaffer.senses())[0];
        let pts: Vec<&Vec<f64>> = front.iter().map(|&i| &pop.objectives[i]).collect();
        let hv = hypervolume_2d(&pts, &Schaffer.senses(), [4.0, 4.0]);
        assert!(hv > 12.5, "hypervolume {hv}");
    }

    #[test]
    fn run_is_deterministic_per_seed() {
        let a = run(&Schaffer, &CONFIG, &mut ChaCha8Rng::seed_from_u64(9));
        let b = run(&Schaffer, &CONFIG, &mut ChaCha8Rng::seed_from_u64(9));
        assert_eq!(a, b);
        let c = run(&Schaffer, &CONFIG, &mut ChaCha8Rng::seed_from_u64(10));
        assert_ne!(a, c);
    }

    #[test]
    fn offspring_count_and_odd_sizes() {
        let parents = vec![0.0, 1.0, 2.0];
        let rc = RankCrowding::new(
            &parents
                .iter()
                .map(|x| Schaffer.evaluate(x))
                .collect::<Vec<_>>(),
            &Schaffer.senses(),
        );
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for count in [0, 1, 4, 7] {
            let kids = make_offspring(&Schaffer, &parents, &rc, count, 1.0, 1.0, &mut rng);
            assert_eq!(kids.len(), count);
        }
        // No crossover, no mutation: children are copies of parents.
        let kids = make_offspring(&Schaffer, &parents, &rc, 10, 0.0, 0.0, &mut rng);
        assert!(kids.iter().all(|k| parents.contains(k)));
    }

    #[test]
    fn select_keeps_the_listed_members() {
        let pop = Population {
            genomes: vec!['a', 'b', 'c', 'd'],
            objectives: vec![vec![0.0], vec![1.0], vec![2.0], vec![3.0]],
        };
        let s = select(pop, &[1, 3]);
        assert_eq!(s.genomes, vec!['b', 'd']);
        assert_eq!(s.objectives, vec![vec![1.0], vec![3.0]]);
    }

    /// Integers on a small grid: mutation moves ±1, so duplicates are frequent.
    struct Grid;

    impl Variation for Grid {
        type Genome = i64;
        fn crossover(&self, a: &i64, b: &i64, _rng: &mut impl Rng) -> (i64, i64) {
            (*b, *a)
        }
        fn mutate(&self, x: &mut i64, rng: &mut impl Rng) {
            *x += if rng.random_bool(0.5) { 1 } else { -1 };
        }
    }

    #[test]
    fn duplicates_are_replaced_by_fresh_variation_until_new() {
        let parents = vec![0i64, 1, 2, 3];
        // All parents on one front: any of them can win a tournament.
        let pts: Vec<[f64; 2]> = parents.iter().map(|&p| [p as f64, p as f64]).collect();
        let rc = RankCrowding::new(&pts, &[Sense::Minimize, Sense::Maximize]);
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        // Fresh variation reaches -1 and 4 only: enough for the two duplicates.
        let mut children = vec![1i64, 7, 7, 9];
        let replaced =
            replace_duplicates(&Grid, &parents, &rc, &mut children, |&x| x, 50, &mut rng);
        assert_eq!(
            replaced, 2,
            "1 is a parent, the second 7 a repeat: {children:?}"
        );
        let mut all: Vec<i64> = parents.iter().chain(&children).copied().collect();
        all.sort_unstable();
        all.dedup();
        assert_eq!(all.len(), parents.len() + children.len(), "{children:?}");
        assert_eq!((children[1], children[3]), (7, 9), "new children are kept");
        // With no tries left a duplicate is kept as it is.
        let mut children = vec![1i64];
        replace_duplicates(&Grid, &parents, &rc, &mut children, |&x| x, 0, &mut rng);
        assert_eq!(children, vec![1]);
    }
}
