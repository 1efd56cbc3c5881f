//! A Gaussian process with a prior mean, written plainly on nalgebra (no GP crate fits
//! this small use): Matérn 5/2 kernel, fixed hyperparameters, exact posterior through a
//! Cholesky factorisation. Intelligent Trial and Error (Cully et al. 2015) models the
//! damaged robot's performance over the repertoire's descriptors with it, the
//! repertoire's expectation as the prior mean, and picks trials by upper confidence bound.

use nalgebra::{DMatrix, DVector};

/// Matérn 5/2 covariance of two points at distance `r`, length scale `rho`, variance 1.
pub fn matern52(r: f64, rho: f64) -> f64 {
    let s = 5f64.sqrt() * r / rho;
    (1.0 + s + s * s / 3.0) * (-s).exp()
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The posterior of a GP f ~ GP(m, σ_f²·k) after noisy observations y = f(x) + 𝒩(0, σ_n²).
#[derive(Clone, Debug)]
pub struct Gp {
    /// Length scale of the Matérn kernel (in descriptor units).
    pub rho: f64,
    /// Signal variance σ_f².
    pub signal: f64,
    /// Observation noise variance σ_n².
    pub noise: f64,
    xs: Vec<Vec<f64>>,
    /// (K + σ_n² I)⁻¹ (y − m(X)).
    alpha: DVector<f64>,
    /// Cholesky factor L of K + σ_n² I.
    chol: Option<nalgebra::Cholesky<f64, nalgebra::Dyn>>,
}

impl Gp {
    pub fn new(rho: f64, signal: f64, noise: f64) -> Gp {
        Gp {
            rho,
            signal,
            noise,
            xs: vec![],
            alpha: DVector::zeros(0),
            chol: None,
        }
    }

    fn k(&self, a: &[f64], b: &[f64]) -> f64 {
        self.signal * matern52(distance(a, b), self.rho)
    }

    /// Conditions on observations: points `xs`, values `ys`, prior means at them `ms`.
    pub fn fit(&mut self, xs: &[Vec<f64>], ys: &[f64], ms: &[f64]) {
        let n = xs.len();
        self.xs = xs.to_vec();
        if n == 0 {
            self.alpha = DVector::zeros(0);
            self.chol = None;
            return;
        }
        let k = DMatrix::from_fn(n, n, |i, j| {
            self.k(&xs[i], &xs[j]) + if i == j { self.noise } else { 0.0 }
        });
        let chol = k
            .cholesky()
            .expect("K + σ_n² I is positive definite for σ_n² > 0");
        let r = DVector::from_iterator(n, ys.iter().zip(ms).map(|(y, m)| y - m));
        self.alpha = chol.solve(&r);
        self.chol = Some(chol);
    }

    /// Posterior mean and variance at `x`, whose prior mean is `m`.
    pub fn predict(&self, x: &[f64], m: f64) -> (f64, f64) {
        let prior_var = self.k(x, x);
        let Some(chol) = &self.chol else {
            return (m, prior_var);
        };
        let kx = DVector::from_iterator(self.xs.len(), self.xs.iter().map(|xi| self.k(xi, x)));
        let mean = m + kx.dot(&self.alpha);
        let v = chol.solve(&kx);
        (mean, (prior_var - kx.dot(&v)).max(0.0))
    }
}

/// Index of the largest upper confidence bound μ + κσ over candidates `(μ, σ²)`; the first
/// one on ties. None for an empty slice.
pub fn ucb_argmax(posterior: &[(f64, f64)], kappa: f64) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, &(mu, var)) in posterior.iter().enumerate() {
        let u = mu + kappa * var.sqrt();
        if best.is_none_or(|(_, b)| u > b) {
            best = Some((i, u));
        }
    }
    best.map(|(i, _)| i)
}
