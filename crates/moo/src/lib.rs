//! Generic multi-objective optimisation (NSGA-II, Deb et al. 2002). Knows nothing of robots.
//!
//! The building blocks work on any population of objective vectors (`&[impl AsRef<[f64]>]`,
//! e.g. `Vec<Vec<f64>>` or `Vec<[f64; 2]>`) plus one [`Sense`] per objective, so a caller can
//! run its own loop (parallel evaluation, checkpoints) and still get the exact NSGA-II
//! ranking, crowding, tournament and survival:
//!
//! - [`dominates`], [`fast_non_dominated_sort`]: Pareto ranking.
//! - [`crowding_distance`]: spread within one front.
//! - [`RankCrowding`], [`crowded_tournament`]: parent selection.
//! - [`survive`]: elitist (μ+λ) truncation.
//! - [`hypervolume_2d`]: quality indicator for two objectives.
//! - [`run`] with a [`Problem`]: a complete, sequential NSGA-II loop.
//! - [`real`]: SBX and polynomial mutation; [`zdt`]: the ZDT1–3 benchmarks.
//! - [`map_elites`]: MAP-Elites (quality diversity) on real vectors, batched and
//!   checkpointable.
//!
//! Everything is deterministic for a given RNG state: ties are broken by index or by the
//! RNG passed in, never by hash or thread order. Objective values must not be NaN (map a
//! failed evaluation to a worst value first).

mod crowding;
mod dominance;
mod hypervolume;
pub mod map_elites;
mod nsga2;
pub mod real;
mod selection;
pub mod zdt;

pub use crowding::crowding_distance;
pub use dominance::{dominates, fast_non_dominated_sort, ranks_from_fronts};
pub use hypervolume::hypervolume_2d;
pub use nsga2::{
    make_offspring, replace_duplicates, run, Nsga2Config, Population, Problem, Variation,
};
pub use selection::{crowded_compare, crowded_tournament, survive, RankCrowding};

use serde::{Deserialize, Serialize};

/// Whether an objective is to be made small or large.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sense {
    Minimize,
    Maximize,
}

impl Sense {
    /// The value in minimisation form: `x` for `Minimize`, `-x` for `Maximize`.
    pub fn to_min(self, x: f64) -> f64 {
        match self {
            Sense::Minimize => x,
            Sense::Maximize => -x,
        }
    }

    /// Whether `a` is strictly better than `b` under this sense.
    pub fn better(self, a: f64, b: f64) -> bool {
        self.to_min(a) < self.to_min(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sense_flips_sign_for_maximize() {
        assert_eq!(Sense::Minimize.to_min(2.5), 2.5);
        assert_eq!(Sense::Maximize.to_min(2.5), -2.5);
        assert!(Sense::Minimize.better(1.0, 2.0));
        assert!(Sense::Maximize.better(2.0, 1.0));
        assert!(!Sense::Maximize.better(1.0, 1.0));
    }

    #[test]
    fn sense_serialises_snake_case() {
        let s = serde_json::to_string(&[Sense::Minimize, Sense::Maximize]).unwrap();
        assert_eq!(s, r#"["minimize","maximize"]"#);
    }
}
