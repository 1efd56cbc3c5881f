//! The engine a simulation runs in, as a value chosen at run time: the `--engine` flag of
//! the CLI, `engine=` in Python, and the code above this crate, which names no concrete
//! backend. [`Engine::backend`] gives an [`EngineBackend`], itself a [`Backend`] whose
//! worlds dispatch each call to the chosen engine's world (one `match` per call, next to
//! a physics step of tens of microseconds), so the protocol is written once, generic over
//! [`Backend`], and runs unchanged in every engine.

use crate::mujoco::{MujocoBackend, MujocoSnapshot, MujocoWorld};
use crate::mujoco4;
#[cfg(feature = "rapier")]
use crate::rapier::{RapierBackend, RapierSnapshot, RapierWorld};
use crate::{Backend, SimError, World};
use modevo_model::control::ModuleReading;
use modevo_model::phenotype::Phenotype;
use modevo_model::physics::PhysicsConfig;
use modevo_model::terrain::Ground;

/// A physics engine modevo can simulate in. Only the engines this build includes exist
/// (Rapier is the cargo feature `rapier`), so a chosen engine always has a backend.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Engine {
    /// MuJoCo 2.2 (Debian's libmujoco-dev): the paper's engine and modevo's default,
    /// named `mujoco` (or `mujoco-2.2`).
    #[default]
    Mujoco,
    /// The current MuJoCo (the pinned `mujoco` wheel's library, crates/mujoco4), named
    /// `mujoco-4`.
    Mujoco4,
    /// Rapier (rapier3d-f64), the independent engine results are cross-checked in.
    #[cfg(feature = "rapier")]
    Rapier,
}

/// The names of every engine modevo has, built into this binary or not.
pub const ENGINE_NAMES: [&str; 3] = ["mujoco", "mujoco-4", "rapier"];

/// Other names an engine is known by: (alias, name).
const ALIASES: [(&str, &str); 1] = [("mujoco-2.2", "mujoco")];

impl Engine {
    /// Every engine of this build, in the order they are listed to users.
    #[cfg(feature = "rapier")]
    pub const ALL: &'static [Engine] = &[Engine::Mujoco, Engine::Mujoco4, Engine::Rapier];
    /// Every engine of this build, in the order they are listed to users.
    #[cfg(not(feature = "rapier"))]
    pub const ALL: &'static [Engine] = &[Engine::Mujoco, Engine::Mujoco4];

    /// The name configs, flags, run folders and reports use ("mujoco", "mujoco-4",
    /// "rapier").
    pub fn name(self) -> &'static str {
        match self {
            Engine::Mujoco => "mujoco",
            Engine::Mujoco4 => "mujoco-4",
            #[cfg(feature = "rapier")]
            Engine::Rapier => "rapier",
        }
    }

    /// The exact version of the engine's library ("2.2.2", "4.2.0", Rapier's crate
    /// version), or why it cannot be loaded (the current MuJoCo's library is opened at run
    /// time).
    pub fn version(self) -> Result<String, SimError> {
        match self {
            Engine::Mujoco => Ok(crate::mujoco::version_string()),
            Engine::Mujoco4 => Ok(mujoco4::version_string()?),
            #[cfg(feature = "rapier")]
            Engine::Rapier => Ok(env!("MODEVO_RAPIER_VERSION").to_owned()),
        }
    }

    /// The engine's backend with modevo's default settings.
    pub fn backend(self) -> EngineBackend {
        match self {
            Engine::Mujoco => EngineBackend::Mujoco(MujocoBackend),
            Engine::Mujoco4 => EngineBackend::Mujoco4(mujoco4::MujocoBackend),
            #[cfg(feature = "rapier")]
            Engine::Rapier => EngineBackend::Rapier(RapierBackend::default()),
        }
    }
}

impl std::fmt::Display for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not an engine of this build.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum UnknownEngine {
    #[error("unknown engine {0:?}: choose \"mujoco\" (MuJoCo 2.2, also \"mujoco-2.2\"), \"mujoco-4\" (the current MuJoCo) or \"rapier\"")]
    Unknown(String),
    #[error("this modevo was built without the {0} engine (cargo feature `{0}`)")]
    NotBuilt(String),
}

impl std::str::FromStr for Engine {
    type Err = UnknownEngine;
    fn from_str(s: &str) -> Result<Engine, UnknownEngine> {
        let s = ALIASES.iter().find(|(a, _)| *a == s).map_or(s, |(_, n)| *n);
        match Engine::ALL.iter().find(|e| e.name() == s) {
            Some(&e) => Ok(e),
            None if ENGINE_NAMES.contains(&s) => Err(UnknownEngine::NotBuilt(s.to_owned())),
            None => Err(UnknownEngine::Unknown(s.to_owned())),
        }
    }
}

/// The backend of an engine chosen at run time ([`Engine::backend`]).
#[derive(Clone, Debug)]
pub enum EngineBackend {
    Mujoco(MujocoBackend),
    Mujoco4(mujoco4::MujocoBackend),
    #[cfg(feature = "rapier")]
    Rapier(RapierBackend),
}

impl EngineBackend {
    /// Which engine this is.
    pub fn engine(&self) -> Engine {
        match self {
            EngineBackend::Mujoco(_) => Engine::Mujoco,
            EngineBackend::Mujoco4(_) => Engine::Mujoco4,
            #[cfg(feature = "rapier")]
            EngineBackend::Rapier(_) => Engine::Rapier,
        }
    }
}

/// A world of an [`EngineBackend`].
pub enum EngineWorld {
    Mujoco(MujocoWorld),
    Mujoco4(mujoco4::MujocoWorld),
    /// Boxed: a Rapier world is kilobytes, a MuJoCo world a few pointers.
    #[cfg(feature = "rapier")]
    Rapier(Box<RapierWorld>),
}

/// A snapshot of an [`EngineWorld`].
pub enum EngineSnapshot {
    Mujoco(MujocoSnapshot),
    Mujoco4(mujoco4::MujocoSnapshot),
    #[cfg(feature = "rapier")]
    Rapier(Box<RapierSnapshot>),
}

/// `$body` with `$w` bound to the world of whichever engine `$world` holds.
macro_rules! each {
    ($world:expr, $w:ident => $body:expr) => {
        match $world {
            EngineWorld::Mujoco($w) => $body,
            EngineWorld::Mujoco4($w) => $body,
            #[cfg(feature = "rapier")]
            EngineWorld::Rapier($w) => $body,
        }
    };
}

fn other_engine() -> SimError {
    SimError::Unsupported {
        engine: "this",
        what: "a snapshot of another engine",
    }
}

impl World for EngineWorld {
    type Snapshot = EngineSnapshot;

    fn timestep(&self) -> f64 {
        each!(self, w => w.timestep())
    }
    fn time(&self) -> f64 {
        each!(self, w => w.time())
    }
    fn modules(&self) -> usize {
        each!(self, w => w.modules())
    }
    fn joints(&self) -> usize {
        each!(self, w => w.joints())
    }
    fn reset(&mut self) {
        each!(self, w => w.reset())
    }
    fn snapshot(&self) -> Result<EngineSnapshot, SimError> {
        Ok(match self {
            EngineWorld::Mujoco(w) => EngineSnapshot::Mujoco(w.snapshot()?),
            EngineWorld::Mujoco4(w) => EngineSnapshot::Mujoco4(w.snapshot()?),
            #[cfg(feature = "rapier")]
            EngineWorld::Rapier(w) => EngineSnapshot::Rapier(Box::new(w.snapshot()?)),
        })
    }
    fn fork(snap: &EngineSnapshot) -> Result<Self, SimError> {
        Ok(match snap {
            EngineSnapshot::Mujoco(s) => EngineWorld::Mujoco(MujocoWorld::fork(s)?),
            EngineSnapshot::Mujoco4(s) => EngineWorld::Mujoco4(mujoco4::MujocoWorld::fork(s)?),
            #[cfg(feature = "rapier")]
            EngineSnapshot::Rapier(s) => EngineWorld::Rapier(Box::new(RapierWorld::fork(s)?)),
        })
    }
    fn restore(&mut self, snap: &EngineSnapshot) {
        match (self, snap) {
            (EngineWorld::Mujoco(w), EngineSnapshot::Mujoco(s)) => w.restore(s),
            (EngineWorld::Mujoco4(w), EngineSnapshot::Mujoco4(s)) => w.restore(s),
            #[cfg(feature = "rapier")]
            (EngineWorld::Rapier(w), EngineSnapshot::Rapier(s)) => w.restore(s),
            _ => panic!("a world was restored from a snapshot of another engine"),
        }
    }
    fn read_sensors(&self, out: &mut [ModuleReading]) {
        each!(self, w => w.read_sensors(out))
    }
    fn joint_speeds(&self, out: &mut [f64]) {
        each!(self, w => w.joint_speeds(out))
    }
    fn add_joint_speeds(&mut self, dv: &[f64]) {
        each!(self, w => w.add_joint_speeds(dv))
    }
    fn joint_inverse_inertias(&mut self, out: &mut [f64]) {
        each!(self, w => w.joint_inverse_inertias(out))
    }
    fn set_torques(&mut self, torques: &[f64]) {
        each!(self, w => w.set_torques(torques))
    }
    fn step(&mut self) -> Result<(), SimError> {
        each!(self, w => w.step())
    }
    fn com(&self) -> [f64; 3] {
        each!(self, w => w.com())
    }
    fn module_poses(&self, out: &mut [crate::Pose]) {
        each!(self, w => w.module_poses(out))
    }
    fn unstable(&self) -> bool {
        each!(self, w => w.unstable())
    }
    fn transfer_from(&mut self, snap: &EngineSnapshot) -> Result<(), SimError> {
        match (self, snap) {
            (EngineWorld::Mujoco(w), EngineSnapshot::Mujoco(s)) => w.transfer_from(s),
            (EngineWorld::Mujoco4(w), EngineSnapshot::Mujoco4(s)) => w.transfer_from(s),
            #[cfg(feature = "rapier")]
            (EngineWorld::Rapier(w), EngineSnapshot::Rapier(s)) => w.transfer_from(s),
            _ => Err(other_engine()),
        }
    }
}

impl Backend for EngineBackend {
    type World = EngineWorld;

    fn name(&self) -> &'static str {
        self.engine().name()
    }
    fn build_on(
        &self,
        body: &Phenotype,
        physics: &PhysicsConfig,
        ground: &Ground,
    ) -> Result<EngineWorld, SimError> {
        Ok(match self {
            EngineBackend::Mujoco(b) => EngineWorld::Mujoco(b.build_on(body, physics, ground)?),
            EngineBackend::Mujoco4(b) => EngineWorld::Mujoco4(b.build_on(body, physics, ground)?),
            #[cfg(feature = "rapier")]
            EngineBackend::Rapier(b) => {
                EngineWorld::Rapier(Box::new(b.build_on(body, physics, ground)?))
            }
        })
    }
    fn locks_joints(&self) -> bool {
        match self {
            EngineBackend::Mujoco(b) => b.locks_joints(),
            EngineBackend::Mujoco4(b) => b.locks_joints(),
            #[cfg(feature = "rapier")]
            EngineBackend::Rapier(b) => b.locks_joints(),
        }
    }
    fn build_locked_on(
        &self,
        body: &Phenotype,
        physics: &PhysicsConfig,
        ground: &Ground,
        locks: &[(usize, f64)],
    ) -> Result<EngineWorld, SimError> {
        Ok(match self {
            EngineBackend::Mujoco(b) => {
                EngineWorld::Mujoco(b.build_locked_on(body, physics, ground, locks)?)
            }
            EngineBackend::Mujoco4(b) => {
                EngineWorld::Mujoco4(b.build_locked_on(body, physics, ground, locks)?)
            }
            #[cfg(feature = "rapier")]
            EngineBackend::Rapier(b) => {
                EngineWorld::Rapier(Box::new(b.build_locked_on(body, physics, ground, locks)?))
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_unknown_names_list_the_choices() {
        for &e in Engine::ALL {
            assert_eq!(e.name().parse::<Engine>().unwrap(), e);
            assert_eq!(e.to_string(), e.name());
        }
        assert_eq!(
            "bullet".parse::<Engine>().unwrap_err().to_string(),
            "unknown engine \"bullet\": choose \"mujoco\" (MuJoCo 2.2, also \"mujoco-2.2\"), \"mujoco-4\" (the current MuJoCo) or \"rapier\""
        );
        assert_eq!(Engine::default(), Engine::Mujoco);
        assert_eq!("mujoco-2.2".parse::<Engine>().unwrap(), Engine::Mujoco);
    }

    #[test]
    fn the_chosen_backend_is_that_engine() {
        for &e in Engine::ALL {
            let b = e.backend();
            assert_eq!(b.engine(), e);
            assert_eq!(b.name(), e.name());
        }
    }
}
