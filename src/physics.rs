//! The `[physics]` config section: the paper's physical constants (§2.2, DESIGN §2).
//! Both the MJCF writer and the Rapier backend read these; defaults are the paper's.

use serde::{Deserialize, Serialize};

/// Physical parameters of the world and the robots.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsConfig {
    /// Physics timestep (s).
    pub timestep: f64,
    /// Gravity magnitude (m/s², pointing down −z).
    pub gravity: f64,
    /// Module density (kg/m³): water.
    pub density: f64,
    /// Sliding friction coefficient of module surfaces and the floor.
    pub friction: f64,
    /// Dry friction of every hinge (N·m).
    pub joint_friction: f64,
    /// Viscous damping of every hinge (N·m·s/rad).
    pub joint_damping: f64,
    /// Motor torque limit (N·m).
    pub torque_limit: f64,
    /// Speed at which a motor's torque along the motion falls to zero (rad/s).
    pub max_joint_speed: f64,
    /// Height of the robot's lowest point above the floor when it is dropped (m).
    pub drop_height: f64,
    /// MuJoCo integrator: "Euler" (MuJoCo's default) or "RK4".
    pub integrator: Integrator,
    /// How MuJoCo solves dry friction (hinge `frictionloss`, surface friction): "soft"
    /// (MuJoCo's defaults: joints creep under sub-threshold torques, boxes creep down
    /// slopes) or "stick" (near-hard friction constraints written into the MJCF).
    /// Left out of a written config when "soft", so run folders stay byte-identical.
    #[serde(skip_serializing_if = "FrictionModel::is_soft")]
    pub friction_model: FrictionModel,
}

/// MuJoCo's treatment of dry friction (docs/decisions.md, "Dry friction that sticks").
/// Rapier's joint friction is a hard impulse bound in either case.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FrictionModel {
    /// MuJoCo's default soft constraints (solreffriction 0.02 s, impratio 1): the physics
    /// of every result before issue 13; the emitted MJCF is unchanged.
    #[default]
    Soft,
    /// Friction that sticks, as MuJoCo's noslip solver makes it: `<option cone="elliptic"
    /// noslip_iterations="10">` (noslip removes the residual slip of the soft friction
    /// rows of hinges and contacts; it needs elliptic cones for contacts, MuJoCo 2.2's
    /// pyramidal ones it leaves sliding, and an elliptic cone is Coulomb's circle, where
    /// the pyramid holds only μ/√2 along its diagonals) and per hinge `solreffriction`
    /// with a time constant of 2 timesteps (without it, noslip plus damping brakes a
    /// spinning hinge with a slow exponential tail). Measured (docs/decisions.md): no
    /// creep under half the hinge friction (10⁻¹⁶ rad; soft: 0.066 rad in 1 s), 0.06 mm
    /// of slide in 5 s on a 20° slope in any direction (soft: 9 mm along x, 1.3 m along
    /// a diagonal), kinetic friction unchanged.
    Stick,
}

impl FrictionModel {
    pub fn is_soft(&self) -> bool {
        *self == FrictionModel::Soft
    }

    /// Attributes this model adds to `<option>` (none for soft).
    pub fn option_attrs(self) -> &'static [(&'static str, &'static str)] {
        match self {
            FrictionModel::Soft => &[],
            FrictionModel::Stick => &[("cone", "elliptic"), ("noslip_iterations", "10")],
        }
    }

    /// `solreffriction` time constant (s) of the hinges at this timestep, if this model
    /// sets one.
    pub fn joint_solreffriction(self, timestep: f64) -> Option<f64> {
        match self {
            FrictionModel::Soft => None,
            FrictionModel::Stick => Some(2.0 * timestep),
        }
    }
}

/// MuJoCo integrators accepted by both MuJoCo 2.2 and current MuJoCo.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Integrator {
    Euler,
    RK4,
}

impl Integrator {
    pub fn mjcf_name(self) -> &'static str {
        match self {
            Integrator::Euler => "Euler",
            Integrator::RK4 => "RK4",
        }
    }
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        PhysicsConfig {
            timestep: 0.002,
            gravity: 9.81,
            density: 1000.0,
            friction: 0.5,
            joint_friction: 0.2,
            joint_damping: 0.02,
            torque_limit: 1.75,
            max_joint_speed: 5.0,
            drop_height: 0.01,
            integrator: Integrator::Euler,
            friction_model: FrictionModel::Soft,
        }
    }
}

impl PhysicsConfig {
    /// Checks ranges; the error names the field (`physics.<field>`) and the reason.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let positive = [
            ("timestep", self.timestep),
            ("density", self.density),
            ("torque_limit", self.torque_limit),
            ("max_joint_speed", self.max_joint_speed),
        ];
        for (k, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err((
                    format!("physics.{k}"),
                    format!("must be a positive number, got {v}"),
                ));
            }
        }
        let non_negative = [
            ("gravity", self.gravity),
            ("friction", self.friction),
            ("joint_friction", self.joint_friction),
            ("joint_damping", self.joint_damping),
            ("drop_height", self.drop_height),
        ];
        for (k, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err((
                    format!("physics.{k}"),
                    format!("must be a number ≥ 0, got {v}"),
                ));
            }
        }
        if self.timestep > 0.05 {
            return Err((
                "physics.timestep".into(),
                format!("{} s is too coarse (max 0.05)", self.timestep),
            ));
        }
        Ok(())
    }
}
