//! Development: genome → engine-neutral robot (DESIGN §3).
//!
//! The phenotype is a tree of cuboid modules with world poses in the "design" posture (root
//! at the origin, unrotated, before it is dropped on the floor), the hinge joints between
//! them, and one controller instance per module. MuJoCo and Rapier backends and the MJCF
//! writer all build from this one description.

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Development parameters (config `[development]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DevelopConfig {
    /// At most this many modules are grown (default 20).
    pub max_modules: usize,
    /// Gap between the faces of a parent and a child; the hinge sits at its centre (m).
    pub joint_gap: f64,
    /// Density of every module (kg/m³); the paper's modules have the density of water.
    pub density: f64,
}

impl Default for DevelopConfig {
    fn default() -> Self {
        DevelopConfig {
            max_modules: 20,
            joint_gap: 0.01,
            density: 1000.0,
        }
    }
}

/// One cuboid module.
#[derive(Clone, Debug, PartialEq)]
pub struct Module {
    /// Genome node this module is an instance of (its sensors and local MLP).
    pub node: usize,
    /// Parent module index; `None` for the root (index 0).
    pub parent: Option<usize>,
    /// Child module indices, in growth order.
    pub children: Vec<usize>,
    /// Centre in the design posture (world frame, m).
    pub position: Vector3<f64>,
    /// Orientation in the design posture (world frame).
    pub rotation: UnitQuaternion<f64>,
    /// Half edge lengths in the module frame (m).
    pub half_size: Vector3<f64>,
    /// Mass (kg) = density × volume.
    pub mass: f64,
    /// Index into `Phenotype::joints` of the joint to the parent; `None` for the root.
    pub joint: Option<usize>,
    /// Depth in the tree (root 0).
    pub depth: usize,
    /// True if this module is the mirror image produced by a `reflect` edge.
    pub reflected: bool,
}

/// One hinge joint between a parent and a child module.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    pub parent: usize,
    pub child: usize,
    /// Hinge anchor (world frame, design posture).
    pub anchor: Vector3<f64>,
    /// Unit hinge axis (world frame, design posture).
    pub axis: Vector3<f64>,
    /// Symmetric range ±`range` radians.
    pub range: f64,
}

/// The developed robot.
#[derive(Clone, Debug, PartialEq)]
pub struct Phenotype {
    /// Modules in breadth-first order; index 0 is the root.
    pub modules: Vec<Module>,
    /// Joints; `joints[j].child` is the module it moves. Module `m > 0` has joint `m - 1`.
    pub joints: Vec<Joint>,
    /// Children not grown because they would have overlapped an existing module.
    pub pruned_overlap: usize,
    /// Children not grown because `max_modules` was reached.
    pub pruned_max_modules: usize,
}

impl Phenotype {
    pub fn total_mass(&self) -> f64 {
        self.modules.iter().map(|m| m.mass).sum()
    }
}
