//! modevo: co-evolution of the bodies and brains of simulated modular robots that keep
//! walking in the same direction when any one motor fails (Akrour & Djedi, JAMRIS 2019).
//!
//! Data flow (docs/architecture.md): genome → phenotype → MJCF / backends → controller →
//! evaluation protocol → objectives → NSGA-II.

#![deny(unsafe_code)]

pub mod cli;
pub mod config;
pub mod control;
#[cfg(feature = "rapier")]
pub mod crossval;
pub mod eval;
pub mod experiment;
pub mod export;
pub mod genome;
pub mod mjcf;
pub mod moo;
#[allow(unsafe_code)]
pub mod mujoco;
pub mod phenotype;
pub mod physics;
pub mod recovery;
#[cfg(feature = "render")]
pub mod render;
pub mod report;
pub mod sim;
pub mod stats;
pub mod study;
pub mod task;
pub mod terrain;

pub use genome::Genome;
pub use phenotype::Phenotype;
