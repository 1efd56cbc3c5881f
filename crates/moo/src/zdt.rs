//! The ZDT1–3 two-objective benchmarks (Zitzler, Deb & Thiele 2000), both objectives
//! minimised, variables in [0, 1]. Used to check the NSGA-II building blocks end to end.

use rand::Rng;

use super::real::{polynomial_mutation, sbx};
use super::{Problem, Sense, Variation};

/// Which ZDT function.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Zdt {
    /// Convex front f2 = 1 - √f1.
    Zdt1,
    /// Concave front f2 = 1 - f1².
    Zdt2,
    /// Five disconnected pieces of f2 = 1 - √f1 - f1 sin(10π f1); f2 goes below 0.
    Zdt3,
}

impl Zdt {
    /// Objectives (f1, f2) of `x` (at least one variable, all in [0, 1]).
    pub fn evaluate(self, x: &[f64]) -> [f64; 2] {
        assert!(!x.is_empty(), "ZDT needs at least one variable");
        let f1 = x[0];
        let g = if x.len() == 1 {
            1.0
        } else {
            1.0 + 9.0 * x[1..].iter().sum::<f64>() / (x.len() - 1) as f64
        };
        [f1, g * self.h(f1, g)]
    }

    /// Points (f1, f2) on the optimal curve (g = 1) at `samples` evenly spaced f1 in
    /// [0, 1]. For ZDT3 this includes the curve's dominated stretches; the hypervolume
    /// ignores them.
    pub fn true_front(self, samples: usize) -> Vec<[f64; 2]> {
        let last = samples.saturating_sub(1).max(1) as f64;
        (0..samples)
            .map(|i| {
                let f1 = i as f64 / last;
                [f1, self.h(f1, 1.0)]
            })
            .collect()
    }

    /// f2 / g as a function of f1 and g.
    fn h(self, f1: f64, g: f64) -> f64 {
        let r = f1 / g;
        match self {
            Zdt::Zdt1 => 1.0 - r.sqrt(),
            Zdt::Zdt2 => 1.0 - r * r,
            Zdt::Zdt3 => 1.0 - r.sqrt() - r * (10.0 * std::f64::consts::PI * f1).sin(),
        }
    }
}

/// A ZDT function as a [`Problem`] over `Vec<f64>`, varied by SBX and polynomial mutation.
#[derive(Clone, Debug, PartialEq)]
pub struct ZdtProblem {
    pub zdt: Zdt,
    /// SBX distribution index.
    pub sbx_eta: f64,
    /// Polynomial mutation distribution index.
    pub mutation_eta: f64,
    /// Probability that polynomial mutation touches a variable.
    pub mutation_prob_per_var: f64,
    bounds: Vec<(f64, f64)>,
}

impl ZdtProblem {
    /// `n_vars` variables with the usual settings: SBX η 15, mutation η 20, rate 1/n.
    pub fn new(zdt: Zdt, n_vars: usize) -> Self {
        assert!(n_vars > 0, "ZDT needs at least one variable");
        Self {
            zdt,
            sbx_eta: 15.0,
            mutation_eta: 20.0,
            mutation_prob_per_var: 1.0 / n_vars as f64,
            bounds: vec![(0.0, 1.0); n_vars],
        }
    }

    /// Number of decision variables.
    pub fn n_vars(&self) -> usize {
        self.bounds.len()
    }
}

impl Variation for ZdtProblem {
    type Genome = Vec<f64>;

    fn crossover(&self, a: &Vec<f64>, b: &Vec<f64>, rng: &mut impl Rng) -> (Vec<f64>, Vec<f64>) {
        sbx(a, b, self.sbx_eta, &self.bounds, rng)
    }

    fn mutate(&self, x: &mut Vec<f64>, rng: &mut impl Rng) {
        polynomial_mutation(
            x,
            self.mutation_eta,
            self.mutation_prob_per_var,
            &self.bounds,
            rng,
        );
    }
}

impl Problem for ZdtProblem {
    fn random(&self, rng: &mut impl Rng) -> Vec<f64> {
        (0..self.n_vars()).map(|_| rng.random()).collect()
    }

    fn evaluate(&self, x: &Vec<f64>) -> Vec<f64> {
        self.zdt.evaluate(x).to_vec()
    }

    fn senses(&self) -> Vec<Sense> {
        vec![Sense::Minimize; 2]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hypervolume_2d;

    #[test]
    fn values_by_hand() {
        // x = (0.25, 0, 0): g = 1. ZDT1 f2 = 1 - 0.5; ZDT2 f2 = 1 - 1/16;
        // ZDT3 f2 = 1 - 0.5 - 0.25 sin(2.5π) = 0.5 - 0.25 = 0.25.
        let x = [0.25, 0.0, 0.0];
        assert_eq!(Zdt::Zdt1.evaluate(&x), [0.25, 0.5]);
        assert_eq!(Zdt::Zdt2.evaluate(&x), [0.25, 0.9375]);
        let f = Zdt::Zdt3.evaluate(&x);
        assert!((f[1] - 0.25).abs() < 1e-12);
        // x = (1, 1, 1): g = 10. ZDT1 f2 = 10 (1 - √0.1).
        let f = Zdt::Zdt1.evaluate(&[1.0, 1.0, 1.0]);
        assert!((f[1] - 10.0 * (1.0 - 0.1f64.sqrt())).abs() < 1e-12);
    }

    #[test]
    fn true_fronts_have_the_known_hypervolume() {
        // Exact: ZDT1 ∫(1 - (1-√t)) = 2/3, ZDT2 ∫t² ... = 1/3. ZDT3 by fine integration of
        // 1 - running min of f2: 1.04443 (its front dips to f2 ≈ -0.7734).
        let s = [Sense::Minimize; 2];
        let hv = |z: Zdt| hypervolume_2d(&z.true_front(100_001), &s, [1.0, 1.0]);
        assert!((hv(Zdt::Zdt1) - 2.0 / 3.0).abs() < 1e-4);
        assert!((hv(Zdt::Zdt2) - 1.0 / 3.0).abs() < 1e-4);
        assert!((hv(Zdt::Zdt3) - 1.04443).abs() < 1e-4);
    }

    #[test]
    fn problem_uses_the_usual_settings() {
        let p = ZdtProblem::new(Zdt::Zdt1, 30);
        assert_eq!(p.n_vars(), 30);
        assert_eq!(p.mutation_prob_per_var, 1.0 / 30.0);
        assert_eq!(p.evaluate(&vec![0.0; 30]), vec![0.0, 1.0]);
    }
}
