//! NSGA-II building blocks: properties of the sort, survival and hypervolume, and
//! end-to-end runs on ZDT1–3.

use modevo::moo::zdt::{Zdt, ZdtProblem};
use modevo::moo::{
    crowding_distance, dominates, fast_non_dominated_sort, hypervolume_2d, run, survive,
    Nsga2Config, Problem, RankCrowding, Sense,
};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn sense() -> impl Strategy<Value = Sense> {
    prop_oneof![Just(Sense::Minimize), Just(Sense::Maximize)]
}

/// Populations of 0..40 points with 1..4 objectives on a coarse grid, so that ties,
/// duplicates and dominance all occur often.
fn population() -> impl Strategy<Value = (Vec<Vec<f64>>, Vec<Sense>)> {
    (1usize..4).prop_flat_map(|m| {
        (
            prop::collection::vec(
                prop::collection::vec((0i32..6).prop_map(f64::from), m),
                0..40,
            ),
            prop::collection::vec(sense(), m),
        )
    })
}

fn points_2d() -> impl Strategy<Value = Vec<[f64; 2]>> {
    prop::collection::vec([-0.5f64..1.5, -0.5f64..1.5], 0..30)
}

proptest! {
    // Integration tests have no lib.rs next to them; keep regressions beside this file.
    #![proptest_config(ProptestConfig {
        failure_persistence: Some(Box::new(
            proptest::test_runner::FileFailurePersistence::WithSource("proptest-regressions"),
        )),
        ..ProptestConfig::default()
    })]

    #[test]
    fn fronts_partition_the_population((pts, senses) in population()) {
        let fronts = fast_non_dominated_sort(&pts, &senses);
        let mut all: Vec<usize> = fronts.iter().flatten().copied().collect();
        all.sort_unstable();
        prop_assert_eq!(all, (0..pts.len()).collect::<Vec<_>>());
        for f in &fronts {
            prop_assert!(!f.is_empty());
            prop_assert!(f.windows(2).all(|w| w[0] < w[1]), "front not ascending");
        }
    }

    #[test]
    fn no_point_is_dominated_by_its_own_or_a_later_front((pts, senses) in population()) {
        let fronts = fast_non_dominated_sort(&pts, &senses);
        for (k, front) in fronts.iter().enumerate() {
            for &p in front {
                for later in &fronts[k..] {
                    for &q in later {
                        prop_assert!(!dominates(&pts[q], &pts[p], &senses));
                    }
                }
            }
        }
    }

    #[test]
    fn every_later_point_is_dominated_by_the_previous_front((pts, senses) in population()) {
        let fronts = fast_non_dominated_sort(&pts, &senses);
        for k in 1..fronts.len() {
            for &p in &fronts[k] {
                prop_assert!(
                    fronts[k - 1].iter().any(|&q| dominates(&pts[q], &pts[p], &senses)),
                    "point {} of front {} has no dominator in front {}", p, k, k - 1
                );
            }
        }
    }

    #[test]
    fn survivors_are_never_worse_ranked_than_the_rejected(
        (pts, senses) in population(),
        frac in 0.0f64..=1.0,
    ) {
        let mu = (frac * pts.len() as f64).round() as usize;
        let kept = survive(&pts, &senses, mu);
        prop_assert_eq!(kept.len(), mu);
        prop_assert!(kept.windows(2).all(|w| w[0] < w[1]));
        let rc = RankCrowding::new(&pts, &senses);
        let worst_kept = kept.iter().map(|&i| rc.rank[i]).max();
        for i in (0..pts.len()).filter(|i| !kept.contains(i)) {
            prop_assert!(Some(rc.rank[i]) >= worst_kept);
        }
    }

    #[test]
    fn crowding_is_non_negative((pts, senses) in population()) {
        for front in fast_non_dominated_sort(&pts, &senses) {
            let d = crowding_distance(&pts, &front, &senses);
            prop_assert_eq!(d.len(), front.len());
            prop_assert!(d.iter().all(|&x| x >= 0.0));
        }
    }

    #[test]
    fn hypervolume_never_drops_when_a_point_is_added(
        pts in points_2d(),
        extra in [-0.5f64..1.5, -0.5f64..1.5],
        senses in [sense(), sense()],
    ) {
        let reference = [0.5, 0.5];
        let before = hypervolume_2d(&pts, &senses, reference);
        let mut more = pts.clone();
        more.push(extra);
        let after = hypervolume_2d(&more, &senses, reference);
        prop_assert!(before >= 0.0);
        prop_assert!(after >= before - 1e-12, "{} < {}", after, before);
    }

    #[test]
    fn hypervolume_ignores_order(
        (pts, shuffled) in points_2d().prop_flat_map(|p| (Just(p.clone()), Just(p).prop_shuffle())),
        senses in [sense(), sense()],
    ) {
        let reference = [0.5, 0.5];
        prop_assert_eq!(
            hypervolume_2d(&pts, &senses, reference),
            hypervolume_2d(&shuffled, &senses, reference)
        );
    }
}

/// Spec settings: 30 variables, SBX η 15 with probability 0.9, polynomial mutation η 20
/// at rate 1/n, population 100, 250 generations. Returns the first-front hypervolume at
/// (1, 1).
fn zdt_hypervolume(zdt: Zdt, seed: u64) -> f64 {
    let problem = ZdtProblem::new(zdt, 30);
    let config = Nsga2Config {
        population: 100,
        generations: 250,
        crossover_prob: 0.9,
        mutation_prob: 1.0,
    };
    let pop = run(&problem, &config, &mut ChaCha8Rng::seed_from_u64(seed));
    let senses = problem.senses();
    let front = &fast_non_dominated_sort(&pop.objectives, &senses)[0];
    let pts: Vec<&Vec<f64>> = front.iter().map(|&i| &pop.objectives[i]).collect();
    let hv = hypervolume_2d(&pts, &senses, [1.0, 1.0]);
    eprintln!(
        "{zdt:?} seed {seed}: {} points in front 0, HV {hv:.5}",
        pts.len()
    );
    hv
}

#[test]
fn nsga2_solves_zdt1() {
    // True front: 2/3; seeds 0..12 reach 0.6591-0.6597.
    assert!(zdt_hypervolume(Zdt::Zdt1, 1) >= 0.65);
}

#[test]
fn nsga2_solves_zdt2() {
    // True front: 1/3; seeds 0..12 reach 0.3258-0.3268.
    assert!(zdt_hypervolume(Zdt::Zdt2, 2) >= 0.32);
}

#[test]
fn nsga2_solves_zdt3() {
    // True front: 1.04443 (f2 dips to -0.7734). Seeds 0..12 reach 1.0397-1.0405, except one
    // run that lost a front piece (0.988); this threshold fails on such a loss.
    assert!(zdt_hypervolume(Zdt::Zdt3, 3) >= 1.03);
}

#[test]
fn nsga2_is_deterministic_per_seed() {
    let problem = ZdtProblem::new(Zdt::Zdt1, 10);
    let config = Nsga2Config {
        population: 20,
        generations: 10,
        crossover_prob: 0.9,
        mutation_prob: 1.0,
    };
    let a = run(&problem, &config, &mut ChaCha8Rng::seed_from_u64(5));
    let b = run(&problem, &config, &mut ChaCha8Rng::seed_from_u64(5));
    assert_eq!(a, b);
}
