//! The robot as modevo models it: the directed-graph genome that encodes body and brain
//! ([`genome`]), the body it develops into ([`phenotype`]), the per-module controllers
//! ([`control`]), the physics settings ([`physics`]), the ground it walks on ([`terrain`])
//! and its MJCF ([`mjcf`]). No simulation engine is named here.

pub mod control;
pub mod genome;
pub mod mjcf;
pub mod phenotype;
pub mod physics;
pub mod terrain;

pub use genome::Genome;
pub use phenotype::Phenotype;
