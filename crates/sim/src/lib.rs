//! Simulation backends behind one small trait, so the controller and the evaluation
//! protocol are written once for MuJoCo and Rapier.

pub mod engine;
pub mod mujoco;
pub mod mujoco4;
#[cfg(feature = "rapier")]
pub mod rapier;
pub mod scene;

use modevo_model::control::ModuleReading;
use modevo_model::phenotype::Phenotype;
use modevo_model::physics::PhysicsConfig;
use modevo_model::terrain::Ground;

pub use engine::{Engine, EngineBackend, EngineWorld, UnknownEngine, ENGINE_NAMES};

/// Errors building or stepping a world. An instability is not an error: see
/// [`World::unstable`].
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Mujoco(#[from] modevo_mujoco22::MujocoError),
    #[error(transparent)]
    Mujoco4(#[from] modevo_mujoco4::MujocoError),
    #[error("MJCF emission failed: {0}")]
    Mjcf(#[from] modevo_model::mjcf::MjcfError),
    #[error("Rapier: {0}")]
    Rapier(String),
    #[error("the {engine} backend does not support {what}")]
    Unsupported {
        engine: &'static str,
        what: &'static str,
    },
}

/// A simulated robot on the floor. Joint `j` is `Phenotype::joints[j]` (it moves module
/// `j + 1`); module `m` is `Phenotype::modules[m]`.
pub trait World: Send + Sized {
    /// A frozen state that many threads can branch from.
    type Snapshot: Send + Sync;

    /// Physics timestep (s).
    fn timestep(&self) -> f64;
    /// Simulated time (s).
    fn time(&self) -> f64;
    fn modules(&self) -> usize;
    fn joints(&self) -> usize;
    /// Back to the dropped posture at time 0.
    fn reset(&mut self);
    fn snapshot(&self) -> Result<Self::Snapshot, SimError>;
    /// A new world continuing from `snap` (any thread may fork the same snapshot).
    fn fork(snap: &Self::Snapshot) -> Result<Self, SimError>;
    /// Continues from `snap` in place.
    fn restore(&mut self, snap: &Self::Snapshot);
    /// Reads every module's sensors.
    fn read_sensors(&self, out: &mut [ModuleReading]);
    /// Current speed of every joint (rad/s), for the speed–torque curve.
    fn joint_speeds(&self, out: &mut [f64]);
    /// Adds `dv[j]` to the speed of joint j (rad/s), for perturbed replicates of a run
    /// (`evaluation.replicates`); `dv` may be shorter than the joint count.
    fn add_joint_speeds(&mut self, dv: &[f64]);
    /// Effective inverse inertia of every joint, (M⁻¹)_jj (1/(kg·m²)): how fast the joint
    /// alone accelerates under a unit torque, the whole robot's coupling included.
    fn joint_inverse_inertias(&mut self, out: &mut [f64]);
    /// Motor torques for the next step, one per joint (N·m, already limited).
    fn set_torques(&mut self, torques: &[f64]);
    fn step(&mut self) -> Result<(), SimError>;
    /// Whole-robot centre of mass (world frame, m).
    fn com(&self) -> [f64; 3];
    /// Where every module is: its centre and orientation in the world frame, module `m`
    /// in `out[m]` (what the 3-D viewer and renders draw).
    fn module_poses(&self, out: &mut [Pose]);
    /// True once the simulation has blown up (engine warnings, NaN, escaped bodies).
    fn unstable(&self) -> bool;
    /// Takes over the state of `snap`, a snapshot of the same robot in a world with the
    /// same degrees of freedom (e.g. one with some joints locked).
    fn transfer_from(&mut self, _snap: &Self::Snapshot) -> Result<(), SimError> {
        Err(SimError::Unsupported {
            engine: "this",
            what: "state transfer (locked joints)",
        })
    }
}

/// Builds worlds of one engine from phenotypes.
pub trait Backend: Sync {
    type World: World;
    /// Engine name for reports ("mujoco", "rapier").
    fn name(&self) -> &'static str;
    /// The robot `body` dropped on `ground` (config `[environment]`).
    fn build_on(
        &self,
        body: &Phenotype,
        physics: &PhysicsConfig,
        ground: &Ground,
    ) -> Result<Self::World, SimError>;
    /// The robot `body` dropped on the flat floor.
    fn build(&self, body: &Phenotype, physics: &PhysicsConfig) -> Result<Self::World, SimError> {
        self.build_on(body, physics, &Ground::Flat)
    }
    /// Whether `build_locked` is implemented (the `locked` failure mode).
    fn locks_joints(&self) -> bool {
        false
    }
    /// As `build_on`, with joint `j` of each `(j, angle)` welded at `angle` (rad).
    fn build_locked_on(
        &self,
        _body: &Phenotype,
        _physics: &PhysicsConfig,
        _ground: &Ground,
        _locks: &[(usize, f64)],
    ) -> Result<Self::World, SimError> {
        Err(SimError::Unsupported {
            engine: self.name(),
            what: "locked joints",
        })
    }
    /// As `build`, with joint `j` of each `(j, angle)` welded at `angle` (rad).
    fn build_locked(
        &self,
        body: &Phenotype,
        physics: &PhysicsConfig,
        locks: &[(usize, f64)],
    ) -> Result<Self::World, SimError> {
        self.build_locked_on(body, physics, &Ground::Flat, locks)
    }
}

/// A module's place in the world: its centre (m) and orientation (unit quaternion w, x,
/// y, z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub position: [f64; 3],
    pub quat: [f64; 4],
}

impl Default for Pose {
    fn default() -> Pose {
        Pose {
            position: [0.0; 3],
            quat: [1.0, 0.0, 0.0, 0.0],
        }
    }
}

/// A world whose centre of mass leaves this box (m) is unstable.
pub const SANE_EXTENT: f64 = 100.0;

/// Gravity direction in a body frame from the body's world orientation (w, x, y, z):
/// Rᵀ·(0, 0, −1).
#[inline]
pub fn gravity_in_frame(q: [f64; 4]) -> [f64; 3] {
    let [w, x, y, z] = q;
    let n = (w * w + x * x + y * y + z * z).sqrt().max(1e-12);
    let (w, x, y, z) = (w / n, x / n, y / n, z / n);
    // Third row of R (world z in body coordinates), negated.
    [
        -(2.0 * (x * z - w * y)),
        -(2.0 * (y * z + w * x)),
        -(1.0 - 2.0 * (x * x + y * y)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gravity_direction_in_rotated_frames() {
        let close = |a: [f64; 3], b: [f64; 3]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
        assert!(close(
            gravity_in_frame([1.0, 0.0, 0.0, 0.0]),
            [0.0, 0.0, -1.0]
        ));
        // Rolled +90° about x: body y points up, so gravity is −y in the body frame.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!(close(gravity_in_frame([h, h, 0.0, 0.0]), [0.0, -1.0, 0.0]));
        // Pitched +90° about y: body x points down, so gravity is +x.
        assert!(close(gravity_in_frame([h, 0.0, h, 0.0]), [1.0, 0.0, 0.0]));
    }
}
