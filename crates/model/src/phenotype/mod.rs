//! Development: genome → engine-neutral robot (docs/genome.md, §2 "Development").
//!
//! The phenotype is a tree of cuboid modules with world poses in the "design" posture (root
//! at the origin, unrotated, before it is dropped on the floor), the hinge joints between
//! them, and one controller instance per module. MuJoCo and Rapier backends and the MJCF
//! writer all build from this one description.

mod develop;
pub mod measures;
mod overlap;

pub use develop::develop;
pub use overlap::{boxes_overlap, modules_overlap, Obb, OVERLAP_TOLERANCE};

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

/// One cuboid module. Module `m > 0` is moved by joint `m - 1` (modules and joints are
/// created together, in breadth-first order); the root has no joint.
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
    /// Index into `Phenotype::joints` of the joint to the parent: `Some(m - 1)` for module
    /// `m > 0`, `None` for the root.
    pub joint: Option<usize>,
    /// Depth in the tree (root 0).
    pub depth: usize,
    /// True if this module is a mirror image produced by a `reflect` edge: the mirrored
    /// child itself and its whole subtree. Precisely, an odd number of mirrorings lie on its
    /// path from the root (the mirror of a mirror is not reflected), so a module and its
    /// mirror image always differ in this flag.
    pub reflected: bool,
}

/// One hinge joint between a parent and a child module. Joint `j` moves module `j + 1`.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    pub parent: usize,
    pub child: usize,
    /// Hinge anchor (world frame, design posture).
    pub anchor: Vector3<f64>,
    /// Unit hinge axis (world frame, design posture): the parent face's `u` or `v` tangent
    /// or its normal (`JointAxis`); for a mirrored module the mirror of the original's
    /// axis as an axial vector, so equal joint angles give mirror-image poses.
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

    /// Indices of module `m` and all its descendants.
    pub fn subtree(&self, m: usize) -> Vec<usize> {
        let mut out = vec![m];
        let mut k = 0;
        while k < out.len() {
            out.extend(self.modules[out[k]].children.iter().copied());
            k += 1;
        }
        out
    }

    /// The body after losing the limbs beyond `joints` (the `limb_loss` damage): without
    /// the subtrees of those joints' child modules.
    pub fn without_limbs_beyond(&self, joints: &[usize]) -> Phenotype {
        let roots: Vec<usize> = joints.iter().map(|&j| self.joints[j].child).collect();
        self.without_subtrees(&roots)
    }

    /// The body without the subtrees rooted at `roots` (the `limb_loss` damage). Modules
    /// keep their breadth-first order and are renumbered, so module m > 0 still has joint
    /// m − 1. The root cannot be removed.
    pub fn without_subtrees(&self, roots: &[usize]) -> Phenotype {
        let mut gone = vec![false; self.modules.len()];
        for &r in roots.iter().filter(|&&r| r != 0) {
            for m in self.subtree(r) {
                gone[m] = true;
            }
        }
        let mut index = vec![usize::MAX; self.modules.len()];
        let mut modules = Vec::new();
        for (i, m) in self.modules.iter().enumerate().filter(|(i, _)| !gone[*i]) {
            index[i] = modules.len();
            modules.push(m.clone());
        }
        let mut joints = Vec::new();
        for (new, m) in modules.iter_mut().enumerate() {
            m.parent = m.parent.map(|p| index[p]);
            m.children = m
                .children
                .iter()
                .filter(|&&c| !gone[c])
                .map(|&c| index[c])
                .collect();
            if let Some(j) = m.joint {
                let mut joint = self.joints[j].clone();
                joint.parent = m.parent.expect("a module with a joint has a parent");
                joint.child = new;
                m.joint = Some(joints.len());
                joints.push(joint);
            }
        }
        Phenotype {
            modules,
            joints,
            pruned_overlap: self.pruned_overlap,
            pruned_max_modules: self.pruned_max_modules,
        }
    }
}

/// Height to lift the design posture so the lowest box corner is `clearance` above z = 0.
pub fn lift_height(p: &Phenotype, clearance: f64) -> f64 {
    let mut min_z = f64::INFINITY;
    for m in &p.modules {
        let r = m.rotation.to_rotation_matrix();
        for corner in 0..8 {
            let sign = |b: usize| if corner & (1 << b) != 0 { 1.0 } else { -1.0 };
            let local = Vector3::new(
                sign(0) * m.half_size.x,
                sign(1) * m.half_size.y,
                sign(2) * m.half_size.z,
            );
            min_z = min_z.min((m.position + r * local).z);
        }
    }
    if min_z.is_finite() {
        clearance - min_z
    } else {
        clearance
    }
}
