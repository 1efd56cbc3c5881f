//! modevo: co-evolution of the bodies and brains of simulated modular robots that keep
//! walking in the same direction when any one motor fails (Akrour & Djedi, JAMRIS 2019).
//!
//! This crate is the one dependency a Rust user needs: it re-exports the workspace's layers
//! (docs/architecture.md) under the names of the ideas they hold. Data flow: genome →
//! phenotype → MJCF / engines → controller → evaluation protocol → objectives → NSGA-II.
//!
//! | module | crate |
//! |---|---|
//! | [`base`] | `modevo-base`: number formatting, bounded file reads, error messages |
//! | [`stats`], [`moo`], [`plot`] | `modevo-stats`, `modevo-moo`, `modevo-plot` |
//! | [`mujoco`], [`mujoco4`] | `modevo-mujoco22`, `modevo-mujoco4`: the MuJoCo 2.2 and current-MuJoCo bindings (the only unsafe code) |
//! | [`genome`], [`phenotype`], [`control`], [`mjcf`], [`physics`], [`terrain`] | `modevo-model` |
//! | [`sim`] | `modevo-sim`: World/Backend and the engines |
//! | [`config`], [`eval`], [`task`], [`experiment`], [`study`], [`recovery`], `crossval`, [`export`] | `modevo-evolve` |
//! | [`report`], `render` | `modevo-report` |
//!
//! The command-line tool lives in this package's binary (`src/cli`), not in the library.

pub use modevo_base as base;
pub use modevo_model::{control, genome, mjcf, phenotype, physics, terrain};
pub use modevo_moo as moo;
pub use modevo_mujoco22 as mujoco;
pub use modevo_mujoco4 as mujoco4;
pub use modevo_plot as plot;
pub use modevo_sim as sim;
pub use modevo_stats as stats;

#[cfg(feature = "rapier")]
pub use modevo_evolve::crossval;
pub use modevo_evolve::{bench, config, eval, experiment, export, recovery, study, task};

pub use modevo_report as report;
#[cfg(feature = "render")]
pub use modevo_report::render;

pub use genome::Genome;
pub use phenotype::Phenotype;
