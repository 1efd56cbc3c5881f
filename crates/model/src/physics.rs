//! The `[physics]` config section: the paper's physical constants (§2.2; docs/config.md,
//! "[physics]"). Both the MJCF writer and the Rapier backend read these; defaults are the
//! paper's.

use serde::{Deserialize, Serialize};

pub use modevo_base::limits::{MAX_TIMESTEP, MIN_TIMESTEP};

/// Physical parameters of the world and the robots.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsConfig {
    /// The engine that simulates (`"mujoco"`: MuJoCo 2.2, the paper's and the default;
    /// `"mujoco-4"`: the current MuJoCo; `"rapier"`), checked when a config is validated.
    /// Left out of a written config when "mujoco", so run folders stay byte-identical.
    #[serde(skip_serializing_if = "is_default_engine")]
    pub engine: String,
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
    /// How stiff the contacts (module–floor, module–module) are in both engines: "soft"
    /// (each engine's defaults: MuJoCo's solref 0.02 s sinks a landing module 3 mm) or
    /// "stiff" (as stiff as each engine's step allows, so both tend to the rigid contact
    /// they both model as the timestep shrinks). Left out of a written config when "soft".
    #[serde(skip_serializing_if = "ContactModel::is_soft")]
    pub contacts: ContactModel,
    /// How stiff MuJoCo's hinge limits are: "soft" (MuJoCo's `solreflimit` 0.02 s: a
    /// hinge driven into its stop overshoots by up to 0.08 rad) or "stiff" (4 timesteps,
    /// as stiff contacts; Rapier's limits are hard either way). Left out of a written
    /// config when "soft".
    #[serde(skip_serializing_if = "LimitModel::is_soft")]
    pub joint_limits: LimitModel,
}

/// The stiffness of MuJoCo's hinge limits (docs/decisions.md, "Joint limits that hold").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LimitModel {
    /// MuJoCo's default `solreflimit="0.02 1"`; the MJCF is unchanged.
    #[default]
    Soft,
    /// `solreflimit` with a time constant of 4 timesteps on every hinge (the stiffness of
    /// stiff contacts): a hinge pushed into its stop by the full 1.75 N·m overshoots by
    /// 0.02 rad instead of 0.08 rad and settles 0.004 rad past it instead of 0.025 rad;
    /// Rapier holds it to 3·10⁻⁵ rad.
    Stiff,
}

impl LimitModel {
    pub fn is_soft(&self) -> bool {
        *self == LimitModel::Soft
    }

    /// MuJoCo hinge `solreflimit` time constant (s) at this timestep, if this model sets
    /// one.
    pub fn mujoco_solreflimit(self, timestep: f64) -> Option<f64> {
        match self {
            LimitModel::Soft => None,
            LimitModel::Stiff => Some(4.0 * timestep),
        }
    }
}

/// The contact stiffness of both engines (docs/decisions.md, "Contacts that converge").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactModel {
    /// Each engine's defaults: MuJoCo's `solref="0.02 1"` (a time constant of 10 steps
    /// of 2 ms, whatever the step), Rapier's 30 Hz between bodies and 60 Hz against the
    /// floor (ζ = 10). The physics of every result before; the MJCF is unchanged.
    #[default]
    Soft,
    /// Each engine's contacts as stiff as its step safely allows: in MuJoCo `solref`
    /// with a time constant of 4 timesteps on every geom (twice the 2 steps MuJoCo
    /// accepts at least: at exactly 2 a cube's contact chatters at a 0.5 ms step and its
    /// kinetic friction on a 30° slope is 21 % weak; at 3–4 steps it is within 1 %), in
    /// Rapier the defaults' stiffness per step (natural frequency × timestep of the
    /// defaults at 2 ms) kept at any step. At 2 ms Rapier is unchanged and MuJoCo's time
    /// constant falls from 0.02 to 0.008 s; as the step shrinks both tend to a rigid
    /// floor, where the two engines model the same physics.
    Stiff,
}

impl ContactModel {
    pub fn is_soft(&self) -> bool {
        *self == ContactModel::Soft
    }

    /// MuJoCo contact `solref` time constant (s) at this timestep, if this model sets one.
    pub fn mujoco_solref(self, timestep: f64) -> Option<f64> {
        match self {
            ContactModel::Soft => None,
            ContactModel::Stiff => Some(4.0 * timestep),
        }
    }

    /// Factor on Rapier's default contact natural frequencies at this timestep.
    pub fn rapier_frequency_scale(self, timestep: f64) -> f64 {
        match self {
            ContactModel::Soft => 1.0,
            ContactModel::Stiff => RAPIER_DEFAULTS_STEP / timestep,
        }
    }
}

/// The step (s) Rapier's default contact frequencies are taken to belong to: modevo's
/// default timestep.
const RAPIER_DEFAULTS_STEP: f64 = 0.002;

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

/// The engine of a config that names none: MuJoCo 2.2.
pub const DEFAULT_ENGINE: &str = "mujoco";

fn is_default_engine(e: &str) -> bool {
    e == DEFAULT_ENGINE
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        PhysicsConfig {
            engine: DEFAULT_ENGINE.to_owned(),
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
            contacts: ContactModel::Soft,
            joint_limits: LimitModel::Soft,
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
        if self.timestep < MIN_TIMESTEP {
            return Err((
                "physics.timestep".into(),
                format!(
                    "{} s is too fine (min {}: a simulated second would take more than 100000 steps)",
                    modevo_base::num(self.timestep),
                    modevo_base::num(MIN_TIMESTEP)
                ),
            ));
        }
        if self.timestep > MAX_TIMESTEP {
            return Err((
                "physics.timestep".into(),
                format!(
                    "{} s is too coarse (max {})",
                    modevo_base::num(self.timestep),
                    modevo_base::num(MAX_TIMESTEP)
                ),
            ));
        }
        Ok(())
    }
}
