//! Variation operators for bounded real vectors: simulated binary crossover (SBX, Deb &
//! Agrawal 1995) and polynomial mutation (Deb & Goyal 1996), in the bounded forms of Deb's
//! reference NSGA-II code.

use rand::Rng;

/// Differences below this are treated as equal parents (no crossover on that variable).
const SBX_EPS: f64 = 1e-14;

/// SBX of parents `a` and `b` with distribution index `eta` (larger: children nearer the
/// parents). Each variable is crossed with probability 1/2; children stay inside `bounds`
/// (`(lower, upper)` per variable) and are swapped with probability 1/2.
/// The caller decides whether to cross at all (the crossover probability).
///
/// Panics if `a`, `b` and `bounds` differ in length.
pub fn sbx(
    a: &[f64],
    b: &[f64],
    eta: f64,
    bounds: &[(f64, f64)],
    rng: &mut impl Rng,
) -> (Vec<f64>, Vec<f64>) {
    assert_eq!(a.len(), b.len(), "parents differ in length");
    assert_eq!(
        a.len(),
        bounds.len(),
        "bounds differ in length from parents"
    );
    let mut c1 = a.to_vec();
    let mut c2 = b.to_vec();
    for i in 0..a.len() {
        if !rng.random_bool(0.5) {
            continue;
        }
        let (lo, hi) = bounds[i];
        let (y1, y2) = if a[i] < b[i] {
            (a[i], b[i])
        } else {
            (b[i], a[i])
        };
        if y2 - y1 <= SBX_EPS {
            continue;
        }
        let u: f64 = rng.random();
        let spread = |beta: f64| {
            let alpha = 2.0 - beta.powf(-(eta + 1.0));
            if u <= 1.0 / alpha {
                (u * alpha).powf(1.0 / (eta + 1.0))
            } else {
                (1.0 / (2.0 - u * alpha)).powf(1.0 / (eta + 1.0))
            }
        };
        let beta_lo = 1.0 + 2.0 * (y1 - lo) / (y2 - y1);
        let beta_hi = 1.0 + 2.0 * (hi - y2) / (y2 - y1);
        let lower = (0.5 * ((y1 + y2) - spread(beta_lo) * (y2 - y1))).clamp(lo, hi);
        let upper = (0.5 * ((y1 + y2) + spread(beta_hi) * (y2 - y1))).clamp(lo, hi);
        if rng.random_bool(0.5) {
            (c1[i], c2[i]) = (upper, lower);
        } else {
            (c1[i], c2[i]) = (lower, upper);
        }
    }
    (c1, c2)
}

/// Polynomial mutation of `x` in place with distribution index `eta`: each variable is
/// perturbed with probability `prob_per_var` (often 1/n) and kept inside `bounds`.
/// Variables whose bounds are equal are left alone.
///
/// Panics if `x` and `bounds` differ in length.
pub fn polynomial_mutation(
    x: &mut [f64],
    eta: f64,
    prob_per_var: f64,
    bounds: &[(f64, f64)],
    rng: &mut impl Rng,
) {
    assert_eq!(
        x.len(),
        bounds.len(),
        "bounds differ in length from the vector"
    );
    let p = prob_per_var.clamp(0.0, 1.0);
    let power = 1.0 / (eta + 1.0);
    for (y, &(lo, hi)) in x.iter_mut().zip(bounds) {
        if !rng.random_bool(p) || hi <= lo {
            continue;
        }
        let width = hi - lo;
        let d1 = (*y - lo) / width;
        let d2 = (hi - *y) / width;
        let u: f64 = rng.random();
        let dq = if u < 0.5 {
            let v = 2.0 * u + (1.0 - 2.0 * u) * (1.0 - d1).powf(eta + 1.0);
            v.powf(power) - 1.0
        } else {
            let v = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * (1.0 - d2).powf(eta + 1.0);
            1.0 - v.powf(power)
        };
        *y = (*y + dq * width).clamp(lo, hi);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn inside(x: &[f64], bounds: &[(f64, f64)]) -> bool {
        x.iter()
            .zip(bounds)
            .all(|(&v, &(lo, hi))| lo <= v && v <= hi)
    }

    #[test]
    fn sbx_children_stay_in_bounds_and_cross_about_half_the_variables() {
        let bounds = vec![(0.0, 1.0); 8];
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut crossed = 0;
        for _ in 0..500 {
            let a: Vec<f64> = (0..8).map(|_| rng.random()).collect();
            let b: Vec<f64> = (0..8).map(|_| rng.random()).collect();
            let (c1, c2) = sbx(&a, &b, 15.0, &bounds, &mut rng);
            assert!(inside(&c1, &bounds) && inside(&c2, &bounds));
            crossed += (0..8)
                .filter(|&i| !(c1[i] == a[i] && c2[i] == b[i]))
                .count();
        }
        // 4000 variables, each crossed with probability 1/2.
        assert!((1800..2200).contains(&crossed), "{crossed} crossed");
    }

    #[test]
    fn sbx_with_large_eta_stays_near_the_parents() {
        // Parents 0.4 and 0.6, far from the bounds: children concentrate around them.
        let bounds = [(0.0, 1.0)];
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..200 {
            let (c1, c2) = sbx(&[0.4], &[0.6], 200.0, &bounds, &mut rng);
            for c in [c1[0], c2[0]] {
                let gap = (c - 0.4).abs().min((c - 0.6).abs());
                assert!(gap < 0.02, "child {c}");
            }
        }
    }

    #[test]
    fn sbx_with_equal_parents_copies_them() {
        let bounds = vec![(-1.0, 1.0); 3];
        let a = vec![0.25, -0.5, 1.0];
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let (c1, c2) = sbx(&a, &a, 15.0, &bounds, &mut rng);
        assert_eq!(c1, a);
        assert_eq!(c2, a);
    }

    #[test]
    fn sbx_is_deterministic_per_seed() {
        let bounds = vec![(0.0, 1.0); 5];
        let a = vec![0.1, 0.2, 0.3, 0.4, 0.5];
        let b = vec![0.9, 0.8, 0.7, 0.6, 0.5];
        let run = |seed| sbx(&a, &b, 15.0, &bounds, &mut ChaCha8Rng::seed_from_u64(seed));
        assert_eq!(run(42), run(42));
    }

    #[test]
    fn mutation_stays_in_bounds_and_respects_probability() {
        let bounds = vec![(0.0, 1.0); 10];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut changed = 0;
        for _ in 0..1000 {
            let x0: Vec<f64> = (0..10).map(|_| rng.random()).collect();
            let mut x = x0.clone();
            polynomial_mutation(&mut x, 20.0, 0.1, &bounds, &mut rng);
            assert!(inside(&x, &bounds));
            changed += x.iter().zip(&x0).filter(|(a, b)| a != b).count();
        }
        // 10 000 variables at probability 0.1: expect about 1000 changes.
        assert!((850..1150).contains(&changed), "{changed} changes");

        let mut x = vec![0.5; 10];
        polynomial_mutation(&mut x, 20.0, 0.0, &bounds, &mut rng);
        assert_eq!(x, vec![0.5; 10]);
    }

    #[test]
    fn mutation_reaches_the_bounds_region_from_the_edge() {
        // From the lower bound, mutation never leaves [lo, hi] and does move up sometimes.
        let bounds = [(0.0, 1.0)];
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut moved = false;
        for _ in 0..100 {
            let mut x = [0.0];
            polynomial_mutation(&mut x, 20.0, 1.0, &bounds, &mut rng);
            assert!(inside(&x, &bounds));
            moved |= x[0] > 0.0;
        }
        assert!(moved);
        // Fixed variable (lo == hi) is untouched.
        let mut x = [2.0];
        polynomial_mutation(&mut x, 20.0, 1.0, &[(2.0, 2.0)], &mut rng);
        assert_eq!(x, [2.0]);
    }
}
