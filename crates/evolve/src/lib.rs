//! Evolution: the experiment's configuration ([`config`]), the evaluation protocol
//! ([`eval`]), the objectives as plug-ins ([`task`]), experiments and their run folders
//! ([`experiment`]), studies of several conditions ([`study`]), recovery after damage
//! ([`recovery`]), evaluation in two engines (`crossval`), the export of robots
//! ([`export`]) and the benchmarks of `modevo bench` ([`bench`]).

pub mod bench;
pub mod config;
#[cfg(feature = "rapier")]
pub mod crossval;
pub mod eval;
pub mod experiment;
pub mod export;
pub mod recovery;
pub mod study;
pub mod task;
