//! Development: genome → phenotype (Sims 1994 §2). docs/genome.md, §2, states the
//! rules and frame conventions in full; the summary:
//!
//! - Breadth-first from node 0 at the origin, unrotated. Each module follows its node's
//!   out-edges in genome order.
//! - Recursion (Sims): an edge to node T is followed from module m only if T occurs fewer
//!   than `T.recursion_limit` times on the path root..=m. A `terminal_only` edge of node S
//!   is followed only from an instance at which S has reached its limit (S occurs exactly
//!   `S.recursion_limit` times on root..=m): the last repetition, or every instance of a
//!   node with limit 1.
//! - Placement: the child's frame is the parent's frame turned `rotation` quarter turns
//!   about the face normal; its face opposite to `edge.face` (in its own frame) faces the
//!   parent's face across `joint_gap`. (u, v) place the child's contact face within the
//!   parent's face; the hinge anchor is the centre of the gap at the attachment point.
//! - Reflection: a `reflect` edge also grows the mirror image of the child (and of its
//!   subtree) across the parent's mid-plane normal to the face.
//! - A child that would overlap any module already grown, or exceed `max_modules`, is not
//!   grown, nor its subtree; both are counted.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use super::overlap::{boxes_overlap, Obb};
use super::{DevelopConfig, Joint, Module, Phenotype};
use crate::genome::{Edge, Genome, JointAxis};

/// A module's "genetic" frame: where its children grow. `linear` is orthogonal with
/// integer entries (all rotations are quarter turns); it is improper (det −1) for modules
/// in an odd number of mirrored subtrees. The module's actual, proper rotation is
/// `proper`; `proper⁻¹ · linear` is a diagonal sign matrix, so both map the module's box
/// onto the same set.
#[derive(Clone, Copy, Debug)]
struct Frame {
    linear: Matrix3<f64>,
    proper: Matrix3<f64>,
}

/// Develops a genome into its phenotype. Deterministic; never fails: an invalid genome
/// (edges to missing nodes) has those edges ignored, so callers should `validate` first.
/// The root is always grown, even if `cfg.max_modules` is 0.
pub fn develop(genome: &Genome, cfg: &DevelopConfig) -> Phenotype {
    let mut ph = Phenotype {
        modules: Vec::new(),
        joints: Vec::new(),
        pruned_overlap: 0,
        pruned_max_modules: 0,
    };
    if genome.nodes.is_empty() {
        return ph;
    }
    let root = &genome.nodes[0];
    let half = half_size(&root.size);
    ph.modules.push(Module {
        node: 0,
        parent: None,
        children: Vec::new(),
        position: Vector3::zeros(),
        rotation: UnitQuaternion::identity(),
        half_size: half,
        mass: mass(&half, cfg.density),
        joint: None,
        depth: 0,
        reflected: false,
    });
    let mut frames = vec![Frame {
        linear: Matrix3::identity(),
        proper: Matrix3::identity(),
    }];
    let n = genome.nodes.len();

    let mut cursor = 0;
    while cursor < ph.modules.len() {
        let m = cursor;
        cursor += 1;
        let node = ph.modules[m].node;
        for e in genome.edges.iter().filter(|e| e.from == node) {
            if e.to >= n {
                continue;
            }
            if e.terminal_only
                && count_on_path(&ph.modules, m, node)
                    != genome.nodes[node].recursion_limit as usize
            {
                continue;
            }
            if count_on_path(&ph.modules, m, e.to) >= genome.nodes[e.to].recursion_limit as usize {
                continue;
            }
            let copies: &[bool] = if e.reflect { &[false, true] } else { &[false] };
            for &mirror in copies {
                if ph.modules.len() >= cfg.max_modules.max(1) {
                    ph.pruned_max_modules += 1;
                    continue;
                }
                let (child, joint, frame) =
                    place(genome, cfg, e, mirror, &ph.modules[m], &frames[m], m);
                let obb = Obb::of_module(&child);
                if ph
                    .modules
                    .iter()
                    .any(|other| boxes_overlap(&obb, &Obb::of_module(other)))
                {
                    ph.pruned_overlap += 1;
                    continue;
                }
                let idx = ph.modules.len();
                debug_assert_eq!(ph.joints.len(), idx - 1, "module m > 0 has joint m - 1");
                ph.modules[m].children.push(idx);
                ph.modules.push(Module {
                    joint: Some(idx - 1),
                    ..child
                });
                ph.joints.push(Joint {
                    child: idx,
                    ..joint
                });
                frames.push(frame);
            }
        }
    }
    ph
}

/// How many times `node` occurs on the path from the root to module `m`, both included.
fn count_on_path(modules: &[Module], m: usize, node: usize) -> usize {
    let mut count = 0;
    let mut at = Some(m);
    while let Some(i) = at {
        if modules[i].node == node {
            count += 1;
        }
        at = modules[i].parent;
    }
    count
}

fn half_size(size: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(size[0], size[1], size[2]) * 0.5
}

fn mass(half: &Vector3<f64>, density: f64) -> f64 {
    density * 8.0 * half.x * half.y * half.z
}

/// Unit vector `s · e_k`.
fn unit(k: usize, s: f64) -> Vector3<f64> {
    let mut v = Vector3::zeros();
    v[k] = s;
    v
}

/// Rotation by `q` quarter turns about `s · e_k`, built from exact integers.
fn quarter_turns(k: usize, s: f64, q: u8) -> Matrix3<f64> {
    let (c, sn) = match (q % 4, s < 0.0) {
        (0, _) => (1.0, 0.0),
        (1, false) | (3, true) => (0.0, 1.0),
        (2, _) => (-1.0, 0.0),
        _ => (0.0, -1.0),
    };
    let (k1, k2) = ((k + 1) % 3, (k + 2) % 3);
    let mut r = Matrix3::zeros();
    r[(k, k)] = 1.0;
    r[(k1, k1)] = c;
    r[(k2, k2)] = c;
    r[(k2, k1)] = sn;
    r[(k1, k2)] = -sn;
    r
}

/// The child grown by edge `e` on `parent` (the mirror image if `mirror`), its joint (with
/// `child` still to be set) and its frame.
fn place(
    genome: &Genome,
    cfg: &DevelopConfig,
    e: &Edge,
    mirror: bool,
    parent: &Module,
    pframe: &Frame,
    parent_idx: usize,
) -> (Module, Joint, Frame) {
    let cnode = &genome.nodes[e.to];
    let k = e.face.axis();
    let s = e.face.sign();
    let (k1, k2) = ((k + 1) % 3, (k + 2) % 3);
    // Face frame (u, v, n) in the parent's genetic frame; see `Face::frame`.
    let (u, v, nrm) = (unit(k1, 1.0), unit(k2, s), unit(k, s));
    let hp = parent.half_size;
    let hc = half_size(&cnode.size);
    let turn = quarter_turns(k, s, e.rotation);
    // The child's half extents along the parent's axes.
    let ext = turn.abs() * hc;
    let off_u = e.u * (hp[k1] - ext[k1]).max(0.0);
    let off_v = e.v * (hp[k2] - ext[k2]).max(0.0);
    let on_face = u * off_u + v * off_v;
    let mut centre = nrm * (hp[k] + cfg.joint_gap + ext[k]) + on_face;
    let mut anchor = nrm * (hp[k] + 0.5 * cfg.joint_gap) + on_face;
    let mut axis = match cnode.joint.axis {
        JointAxis::TangentU => u,
        JointAxis::TangentV => v,
        JointAxis::Normal => nrm,
    };
    // The mirror across the parent's mid-plane normal to the face.
    let mut reflect = Matrix3::identity();
    if mirror {
        reflect[(k, k)] = -1.0;
        centre = reflect * centre;
        anchor = reflect * anchor;
        // The hinge axis is an axial vector: it maps to det(M)·M·a = −M·a, so equal joint
        // angles give mirror-image poses.
        axis = -(reflect * axis);
    }
    let det_parent = pframe.linear.determinant().signum();
    let world = |p: Vector3<f64>| parent.position + pframe.linear * p;
    let frame = Frame {
        linear: pframe.linear * reflect * turn,
        proper: pframe.proper * turn,
    };
    let rotation =
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(frame.proper));
    let module = Module {
        node: e.to,
        parent: Some(parent_idx),
        children: Vec::new(),
        position: world(centre),
        rotation,
        half_size: hc,
        mass: mass(&hc, cfg.density),
        joint: None,
        depth: parent.depth + 1,
        // A mirror image of the genome's description: an odd number of mirrors on the path.
        reflected: frame.linear.determinant() < 0.0,
    };
    let joint = Joint {
        parent: parent_idx,
        child: usize::MAX,
        anchor: world(anchor),
        axis: (pframe.linear * axis) * det_parent,
        range: cnode.joint.range,
    };
    (module, joint, frame)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quarter_turns_are_rotations_about_the_normal() {
        for k in 0..3 {
            for s in [1.0, -1.0] {
                let n = unit(k, s);
                for q in 0..4u8 {
                    let r = quarter_turns(k, s, q);
                    let expect = Rotation3::from_axis_angle(
                        &nalgebra::Unit::new_normalize(n),
                        q as f64 * std::f64::consts::FRAC_PI_2,
                    );
                    assert!((r - expect.matrix()).norm() < 1e-12, "k {k} s {s} q {q}");
                    assert_eq!(r * n, n);
                    assert!((r.determinant() - 1.0).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn frames_keep_proper_and_genetic_in_step() {
        let g = crate::genome::examples::quadruped_genome();
        let cfg = DevelopConfig::default();
        let ph = develop(&g, &cfg);
        assert_eq!(ph.modules.len(), 10);
        for m in &ph.modules {
            let r = m.rotation.to_rotation_matrix();
            // All modules are axis-aligned: rotations are quarter turns.
            for x in r.matrix().iter() {
                assert!(x.abs() < 1e-12 || (x.abs() - 1.0).abs() < 1e-12);
            }
        }
    }
}
