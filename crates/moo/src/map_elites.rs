//! MAP-Elites (Mouret & Clune 2015) on real vectors: a grid over a behaviour descriptor
//! space, one elite per cell, filled by varying elites. Generic: a [`QdProblem`] maps a
//! vector to (fitness, descriptor, extra data); nothing here knows of robots.
//!
//! Variation is Iso+LineDD (Vassiliades & Mouret 2018): x' = x₁ + σ_iso·𝒩(0, I) +
//! σ_line·𝒩(0, 1)·(x₂ − x₁) for two elites x₁, x₂ drawn uniformly from the filled cells.
//! Candidates come in batches: a batch is drawn from the RNG in sequence, evaluated in
//! parallel on the current rayon pool, then inserted in index order (a candidate replaces
//! the cell's elite only if strictly fitter), so the archive is the same for any thread
//! count, and the whole state ([`MapElites`]) serialises for checkpoints.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A regular grid over a box of descriptor space.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    /// Cells along each dimension.
    pub bins: Vec<usize>,
}

impl Grid {
    /// A grid of `bins` cells along each side of `[lo, hi]^dims`.
    pub fn square(dims: usize, lo: f64, hi: f64, bins: usize) -> Grid {
        Grid {
            lo: vec![lo; dims],
            hi: vec![hi; dims],
            bins: vec![bins; dims],
        }
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.bins.iter().product()
    }

    /// The cell of a descriptor (row-major, first dimension slowest); descriptors outside
    /// the box fall into the border cells. None for a NaN coordinate.
    pub fn cell(&self, descriptor: &[f64]) -> Option<usize> {
        let mut index = 0;
        for (k, &x) in descriptor.iter().enumerate() {
            if x.is_nan() {
                return None;
            }
            let t = (x - self.lo[k]) / (self.hi[k] - self.lo[k]);
            let b = ((t * self.bins[k] as f64).floor().max(0.0) as usize).min(self.bins[k] - 1);
            index = index * self.bins[k] + b;
        }
        Some(index)
    }

    /// The coordinates (bin per dimension) of a cell index.
    pub fn coordinates(&self, cell: usize) -> Vec<usize> {
        let mut c = vec![0; self.bins.len()];
        let mut rest = cell;
        for k in (0..self.bins.len()).rev() {
            c[k] = rest % self.bins[k];
            rest /= self.bins[k];
        }
        c
    }

    /// The centre of a cell in descriptor space.
    pub fn centre(&self, cell: usize) -> Vec<f64> {
        self.coordinates(cell)
            .iter()
            .enumerate()
            .map(|(k, &b)| {
                self.lo[k] + (b as f64 + 0.5) * (self.hi[k] - self.lo[k]) / self.bins[k] as f64
            })
            .collect()
    }
}

/// One elite: its vector, fitness, descriptor and the problem's extra data.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Elite<E> {
    pub x: Vec<f64>,
    pub fitness: f64,
    pub descriptor: Vec<f64>,
    /// Evaluation number (0-based) that found it.
    pub found_at: u64,
    pub extra: E,
}

/// What a problem says of one vector.
pub struct Assessment<E> {
    /// Larger is better; NaN never enters the archive.
    pub fitness: f64,
    pub descriptor: Vec<f64>,
    pub extra: E,
}

/// A quality-diversity problem on real vectors.
pub trait QdProblem: Sync {
    type Extra: Clone + Send;
    /// A vector of the initial batch (`k` = its index in the batch).
    fn sample(&self, k: usize, rng: &mut ChaCha8Rng) -> Vec<f64>;
    /// Evaluates one vector (called in parallel).
    fn assess(&self, x: &[f64]) -> Assessment<Self::Extra>;
}

/// Settings of the search.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapElitesParams {
    /// Candidates per batch (one barrier per batch).
    pub batch: usize,
    /// Candidates of the first batches drawn by [`QdProblem::sample`] instead of by
    /// variation.
    pub initial: usize,
    pub sigma_iso: f64,
    pub sigma_line: f64,
}

impl Default for MapElitesParams {
    fn default() -> Self {
        MapElitesParams {
            batch: 64,
            initial: 128,
            sigma_iso: 0.05,
            sigma_line: 0.2,
        }
    }
}

/// The whole state of a MAP-Elites search (serialisable: a checkpoint).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct MapElites<E> {
    pub grid: Grid,
    pub params: MapElitesParams,
    /// Filled cells, by cell index.
    pub archive: BTreeMap<usize, Elite<E>>,
    pub evaluations: u64,
    pub rng: ChaCha8Rng,
}

impl<E: Clone + Send> MapElites<E> {
    pub fn new(grid: Grid, params: MapElitesParams, rng: ChaCha8Rng) -> Self {
        MapElites {
            grid,
            params,
            archive: BTreeMap::new(),
            evaluations: 0,
            rng,
        }
    }

    /// One batch: draws `params.batch` candidates, evaluates them in parallel, inserts them
    /// in order. Returns how many entered the archive.
    pub fn step<P: QdProblem<Extra = E>>(&mut self, problem: &P) -> usize {
        let candidates: Vec<Vec<f64>> = (0..self.params.batch)
            .map(|k| {
                let n = self.evaluations as usize + k;
                if n < self.params.initial || self.archive.is_empty() {
                    problem.sample(n, &mut self.rng)
                } else {
                    self.vary()
                }
            })
            .collect();
        let assessed: Vec<Assessment<E>> =
            candidates.par_iter().map(|x| problem.assess(x)).collect();
        let mut entered = 0;
        for (x, a) in candidates.into_iter().zip(assessed) {
            let found_at = self.evaluations;
            self.evaluations += 1;
            if self.insert(x, a, found_at) {
                entered += 1;
            }
        }
        entered
    }

    /// Inserts one assessed vector: it takes its cell if the cell is empty or it is strictly
    /// fitter than the cell's elite.
    pub fn insert(&mut self, x: Vec<f64>, a: Assessment<E>, found_at: u64) -> bool {
        if a.fitness.is_nan() {
            return false;
        }
        let Some(cell) = self.grid.cell(&a.descriptor) else {
            return false;
        };
        if self
            .archive
            .get(&cell)
            .is_some_and(|e| e.fitness >= a.fitness)
        {
            return false;
        }
        self.archive.insert(
            cell,
            Elite {
                x,
                fitness: a.fitness,
                descriptor: a.descriptor,
                found_at,
                extra: a.extra,
            },
        );
        true
    }

    /// Iso+LineDD of two elites drawn uniformly (in cell order).
    fn vary(&mut self) -> Vec<f64> {
        let n = self.archive.len();
        let a = self.rng.random_range(0..n);
        let b = self.rng.random_range(0..n);
        let x1 = &self.archive.values().nth(a).expect("a < n").x;
        let x2 = &self.archive.values().nth(b).expect("b < n").x;
        let line: f64 = StandardNormal.sample(&mut self.rng);
        let mut out = Vec::with_capacity(x1.len());
        for (u, v) in x1.iter().zip(x2) {
            let iso: f64 = StandardNormal.sample(&mut self.rng);
            out.push(u + self.params.sigma_iso * iso + self.params.sigma_line * line * (v - u));
        }
        out
    }

    /// Share of the grid's cells that hold an elite.
    pub fn coverage(&self) -> f64 {
        self.archive.len() as f64 / self.grid.cells() as f64
    }

    /// Sum of the elites' fitness (the QD score; fitness should be ≥ 0 for it to mean much).
    pub fn qd_score(&self) -> f64 {
        self.archive.values().map(|e| e.fitness).sum()
    }
}
