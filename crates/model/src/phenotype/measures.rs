//! Morphological measures of a developed body: one row of numbers per robot, so that
//! claims such as "resilient robots are snake-like, alike across runs" become a number per
//! condition. docs/morphology.md is the reference for every measure.
//!
//! # Relation to Revolve2
//!
//! Revolve2's `MorphologicalMeasures` (revolve2.standards.morphological_measures, after
//! Miras et al. 2018, "Search Space Analysis of Evolvable Robot Morphologies") measures
//! bodies whose modules sit on a unit grid, each with a fixed number of attachment slots,
//! and of three types (core, brick, active hinge). modevo's modules are free-size cuboids;
//! children attach anywhere on any face, several to a face, and every non-root module
//! carries a hinge about its parent face's `u` or `v` tangent or its normal. So:
//!
//! - **Followed**: `limbs_proportion` (Revolve2 `limbs`: modules with one neighbour over
//!   the most a body of that size could have), `extensiveness` (Revolve2 `length_of_limbs`:
//!   modules with exactly two neighbours over the most possible), `coverage` (module volume
//!   over bounding-box volume) and `symmetry` (the best of three mirror planes through the
//!   root, counting only modules off the plane, as Revolve2 does; 0 when every module lies
//!   on the plane).
//! - **Differs**: with no slot limit the maxima are those of free trees (a star maximises
//!   the leaves: n − 1), not Revolve2's grid formulas; the root counts like any module
//!   (Revolve2 leaves the core out of its neighbour counts), so the measures depend on the
//!   tree only, not on which module is the root. Grid cells become real geometry: the
//!   bounding box is in metres, coverage uses module volumes, and a mirror match needs a
//!   module at the mirrored centre (within [`MATCH_TOLERANCE`]) with the same world extents
//!   (Revolve2 compares module types in grid cells). Revolve2's `branching` counts modules
//!   with every slot filled, which has no meaning without slots; `branch_points` (modules
//!   with three or more neighbours) replaces it. Revolve2's 2-D `proportion` becomes the
//!   3-D ratios `mid_over_long` and `short_over_long`.
//! - **New**: `longest_chain` and `snake_likeness` (the tree's diameter), the joint-axis
//!   measures (`axis_directions`, `joint_axis_diversity`, `twist_fraction`), `max_depth`,
//!   `bbox_height` and `total_mass`.
//!
//! Everything is measured in the design posture (root at the origin, unrotated; world z
//! up). All module rotations are quarter turns, so world axes are the natural frame.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::Phenotype;

/// Two module centres (or extents) closer than this (m, per coordinate) are the same for
/// `symmetry`; also the distance within which a centre counts as lying on a mirror plane.
/// Development computes mirror images exactly, so any small value works.
pub const MATCH_TOLERANCE: f64 = 1e-6;

/// The morphological measures of one body. Field order is the CSV column order
/// ([`Morphology::FIELDS`]). The "degree" of a module is its number of neighbours in the
/// module tree: its children plus its parent (the root has none). Every ratio lies in
/// [0, 1]; an empty body (no modules) measures 0 everywhere.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Morphology {
    /// Number of modules.
    pub modules: usize,
    /// Number of hinge joints (modules − 1 for a developed body).
    pub joints: usize,
    /// Ends of the body: modules of degree 1 (the tips of limbs). A chain of n ≥ 2 modules
    /// has 2, a star of k arms k, the example quadruped 4 (its shins); a single module 0.
    pub limbs: usize,
    /// Modules of degree ≥ 3, where the body branches. 0 exactly for a chain.
    pub branch_points: usize,
    /// Largest module depth below the root (root 0): root-to-leaf path length in joints.
    pub max_depth: usize,
    /// Modules on the longest path of the module tree, leaf to leaf (the tree's diameter
    /// plus one), whichever module is the root. 1 for a single module.
    pub longest_chain: usize,
    /// `longest_chain / modules`, in (0, 1]: 1 exactly for a chain (a snake, straight or
    /// coiled), near 2/modules for a star. Topological: says nothing about straightness
    /// (see the bounding-box proportions for that).
    pub snake_likeness: f64,
    /// `limbs` over the most a tree of that many modules can have (2 for 2 modules, n − 1
    /// for n ≥ 3: a star); 0 for a single module. Revolve2's `limbs`.
    pub limbs_proportion: f64,
    /// Modules of degree exactly 2 over the most possible, n − 2 (a chain); 0 for n ≤ 2.
    /// Revolve2's `length_of_limbs`: long limbs rather than many short ones.
    pub extensiveness: f64,
    /// Longest edge of the world-axis-aligned bounding box of all modules (m).
    pub bbox_long: f64,
    /// Middle edge of the bounding box (m).
    pub bbox_mid: f64,
    /// Shortest edge of the bounding box (m).
    pub bbox_short: f64,
    /// Vertical (world z) edge of the bounding box in the design posture (m).
    pub bbox_height: f64,
    /// `bbox_mid / bbox_long` in [0, 1]: small for a long, thin body.
    pub mid_over_long: f64,
    /// `bbox_short / bbox_long` in [0, 1]: 1 for a cube-like body, small for a flat or
    /// thin one.
    pub short_over_long: f64,
    /// Summed module volume over the bounding box's volume, in (0, 1] (modules do not
    /// overlap): 1 for a single module, small for a sprawling body. Revolve2's `coverage`.
    pub coverage: f64,
    /// Summed module mass (kg).
    pub total_mass: f64,
    /// How many of the three world directions x, y, z some hinge axis lies along (0–3).
    pub axis_directions: usize,
    /// Normalised Shannon entropy of the hinge axes' world directions up to sign:
    /// `−Σ p_d ln p_d / ln 3` over d ∈ {x, y, z}, p_d the fraction of joints whose axis is
    /// (nearest to) ±d. 0 when all hinges are parallel (or there are none), 1 for equal
    /// thirds; two directions in equal halves give ln 2 / ln 3 ≈ 0.63.
    pub joint_axis_diversity: f64,
    /// Fraction of joints that twist: the hinge axis is the normal of the parent face the
    /// child hangs on (`JointAxis::Normal`), so the child turns about the link rather than
    /// bending it. 0 when there are no joints.
    pub twist_fraction: f64,
    /// Mirror symmetry across the plane x = 0 through the root centre (mirror x → −x):
    /// of the modules off the plane, the fraction whose mirror image is also a module (same
    /// mirrored centre, same world extents). 0 when every module lies on the plane.
    pub symmetry_x: f64,
    /// As `symmetry_x` for the plane y = 0 (left/right for a body walking along x).
    pub symmetry_y: f64,
    /// As `symmetry_x` for the plane z = 0 (top/bottom).
    pub symmetry_z: f64,
    /// `max(symmetry_x, symmetry_y, symmetry_z)`, Revolve2's `symmetry`. A straight snake
    /// grown from its end scores 0 (each plane has every module on it or none mirrored).
    pub symmetry: f64,
}

impl Morphology {
    /// Field names, in declaration, serialisation and CSV column order.
    pub const FIELDS: [&'static str; 24] = [
        "modules",
        "joints",
        "limbs",
        "branch_points",
        "max_depth",
        "longest_chain",
        "snake_likeness",
        "limbs_proportion",
        "extensiveness",
        "bbox_long",
        "bbox_mid",
        "bbox_short",
        "bbox_height",
        "mid_over_long",
        "short_over_long",
        "coverage",
        "total_mass",
        "axis_directions",
        "joint_axis_diversity",
        "twist_fraction",
        "symmetry_x",
        "symmetry_y",
        "symmetry_z",
        "symmetry",
    ];

    /// All values as f64 (counts converted), in [`Morphology::FIELDS`] order: for
    /// statistics over robots.
    pub fn values(&self) -> [f64; 24] {
        [
            self.modules as f64,
            self.joints as f64,
            self.limbs as f64,
            self.branch_points as f64,
            self.max_depth as f64,
            self.longest_chain as f64,
            self.snake_likeness,
            self.limbs_proportion,
            self.extensiveness,
            self.bbox_long,
            self.bbox_mid,
            self.bbox_short,
            self.bbox_height,
            self.mid_over_long,
            self.short_over_long,
            self.coverage,
            self.total_mass,
            self.axis_directions as f64,
            self.joint_axis_diversity,
            self.twist_fraction,
            self.symmetry_x,
            self.symmetry_y,
            self.symmetry_z,
            self.symmetry,
        ]
    }

    /// `(name, value)` pairs in column order.
    pub fn named_values(&self) -> impl Iterator<Item = (&'static str, f64)> {
        Self::FIELDS.into_iter().zip(self.values())
    }

    /// The CSV header line (no newline): the field names joined by commas.
    pub fn csv_header() -> String {
        Self::FIELDS.join(",")
    }

    /// One CSV line (no newline) matching [`Morphology::csv_header`]: counts as integers,
    /// ratios and lengths in shortest round-trip form.
    pub fn csv_row(&self) -> String {
        self.named_values()
            .map(|(_, v)| format!("{v}"))
            .collect::<Vec<_>>()
            .join(",")
    }
}

/// Measures a body (see [`Morphology`]). Never fails; an empty body measures 0.
pub fn measure(body: &Phenotype) -> Morphology {
    let n = body.modules.len();
    if n == 0 {
        return empty();
    }
    let neighbours = adjacency(body);
    let degree: Vec<usize> = neighbours.iter().map(Vec::len).collect();
    let limbs = degree.iter().filter(|&&d| d == 1).count();
    let branch_points = degree.iter().filter(|&&d| d >= 3).count();
    let interior = degree.iter().filter(|&&d| d == 2).count();

    // Depths by breadth-first search from the root, and the diameter by the classic double
    // search: the module farthest from the root ends a longest path.
    let from_root = distances(&neighbours, 0);
    let max_depth = from_root.iter().copied().max().unwrap_or(0);
    let far = argmax(&from_root);
    let longest_chain = distances(&neighbours, far).into_iter().max().unwrap_or(0) + 1;

    let max_leaves = match n {
        1 => 0,
        2 => 2,
        _ => n - 1,
    };

    // World-frame half extents of each module: |R| · h (exact for quarter turns, and the
    // tight axis-aligned box of the rotated box in general).
    let extents: Vec<Vector3<f64>> = body
        .modules
        .iter()
        .map(|m| abs(&m.rotation.to_rotation_matrix().into_inner()) * m.half_size)
        .collect();
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for (m, e) in body.modules.iter().zip(&extents) {
        lo = lo.inf(&(m.position - e));
        hi = hi.sup(&(m.position + e));
    }
    let size = hi - lo;
    let mut sorted = [size.x, size.y, size.z];
    sorted.sort_by(|a, b| b.total_cmp(a));
    let [long, mid, short] = sorted;
    let volume: f64 = body
        .modules
        .iter()
        .map(|m| 8.0 * m.half_size.x * m.half_size.y * m.half_size.z)
        .sum();
    let box_volume = size.x * size.y * size.z;

    let (axis_directions, joint_axis_diversity) = axis_spread(body);
    let twists = body
        .joints
        .iter()
        .filter(|j| is_twist(body, j.parent, j.anchor, j.axis))
        .count();

    let symmetry_axes: Vec<f64> = (0..3).map(|k| mirror_symmetry(body, &extents, k)).collect();

    Morphology {
        modules: n,
        joints: body.joints.len(),
        limbs,
        branch_points,
        max_depth,
        longest_chain,
        snake_likeness: longest_chain as f64 / n as f64,
        limbs_proportion: ratio(limbs as f64, max_leaves as f64),
        extensiveness: ratio(interior as f64, n.saturating_sub(2) as f64),
        bbox_long: long,
        bbox_mid: mid,
        bbox_short: short,
        bbox_height: size.z,
        mid_over_long: ratio(mid, long),
        short_over_long: ratio(short, long),
        coverage: ratio(volume, box_volume).min(1.0),
        total_mass: body.total_mass(),
        axis_directions,
        joint_axis_diversity,
        twist_fraction: ratio(twists as f64, body.joints.len() as f64),
        symmetry_x: symmetry_axes[0],
        symmetry_y: symmetry_axes[1],
        symmetry_z: symmetry_axes[2],
        symmetry: symmetry_axes.iter().copied().fold(0.0, f64::max),
    }
}

fn empty() -> Morphology {
    Morphology {
        modules: 0,
        joints: 0,
        limbs: 0,
        branch_points: 0,
        max_depth: 0,
        longest_chain: 0,
        snake_likeness: 0.0,
        limbs_proportion: 0.0,
        extensiveness: 0.0,
        bbox_long: 0.0,
        bbox_mid: 0.0,
        bbox_short: 0.0,
        bbox_height: 0.0,
        mid_over_long: 0.0,
        short_over_long: 0.0,
        coverage: 0.0,
        total_mass: 0.0,
        axis_directions: 0,
        joint_axis_diversity: 0.0,
        twist_fraction: 0.0,
        symmetry_x: 0.0,
        symmetry_y: 0.0,
        symmetry_z: 0.0,
        symmetry: 0.0,
    }
}

/// `a / b`, or 0 when `b` is not positive.
fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 {
        a / b
    } else {
        0.0
    }
}

fn abs(m: &Matrix3<f64>) -> Matrix3<f64> {
    m.map(f64::abs)
}

/// Undirected neighbour lists of the module tree, from the parent links (children lists
/// are not trusted to agree).
fn adjacency(body: &Phenotype) -> Vec<Vec<usize>> {
    let mut out = vec![Vec::new(); body.modules.len()];
    for (i, m) in body.modules.iter().enumerate() {
        if let Some(p) = m.parent.filter(|&p| p < out.len() && p != i) {
            out[i].push(p);
            out[p].push(i);
        }
    }
    out
}

/// Path lengths (in joints) from `start` to every module; unreachable ones count 0.
fn distances(neighbours: &[Vec<usize>], start: usize) -> Vec<usize> {
    let mut dist = vec![usize::MAX; neighbours.len()];
    dist[start] = 0;
    let mut queue = std::collections::VecDeque::from([start]);
    while let Some(a) = queue.pop_front() {
        for &b in &neighbours[a] {
            if dist[b] == usize::MAX {
                dist[b] = dist[a] + 1;
                queue.push_back(b);
            }
        }
    }
    dist.into_iter()
        .map(|d| if d == usize::MAX { 0 } else { d })
        .collect()
}

/// Index of the first largest value.
fn argmax(v: &[usize]) -> usize {
    let mut best = 0;
    for (i, &x) in v.iter().enumerate() {
        if x > v[best] {
            best = i;
        }
    }
    best
}

/// The world direction (x 0, y 1, z 2) a vector is nearest to, up to sign.
fn principal(v: &Vector3<f64>) -> usize {
    v.iamax()
}

/// (number of world directions used by hinge axes, normalised entropy of their use).
fn axis_spread(body: &Phenotype) -> (usize, f64) {
    let mut counts = [0usize; 3];
    for j in &body.joints {
        counts[principal(&j.axis)] += 1;
    }
    let total: usize = counts.iter().sum();
    let used = counts.iter().filter(|&&c| c > 0).count();
    if used <= 1 {
        return (used, 0.0); // also avoids −0 from −1 · ln 1
    }
    let h: f64 = counts
        .iter()
        .filter(|&&c| c > 0)
        .map(|&c| {
            let p = c as f64 / total as f64;
            -p * p.ln()
        })
        .sum();
    (used, (h / 3f64.ln()).clamp(0.0, 1.0))
}

/// Whether a joint's axis is the outward normal of the parent face its anchor lies on.
/// The anchor sits half a joint gap outside that face and within the face's extent along
/// the other two axes, so the face's axis (in the parent frame) is the one along which the
/// anchor lies farthest beyond the parent's half size.
fn is_twist(body: &Phenotype, parent: usize, anchor: Vector3<f64>, axis: Vector3<f64>) -> bool {
    let Some(p) = body.modules.get(parent) else {
        return false;
    };
    let r = p.rotation.to_rotation_matrix().into_inner();
    let local = r.transpose() * (anchor - p.position);
    let beyond = local.abs() - p.half_size;
    let k = beyond.imax();
    let normal = r.column(k).into_owned();
    axis.normalize().dot(&normal).abs() > 0.5
}

/// Revolve2-style mirror symmetry across the plane through the root centre normal to world
/// axis `k`: matched off-plane modules over off-plane modules (0 if none is off the plane).
fn mirror_symmetry(body: &Phenotype, extents: &[Vector3<f64>], k: usize) -> f64 {
    let c = body.modules[0].position[k];
    let close =
        |a: &Vector3<f64>, b: &Vector3<f64>| (a - b).iter().all(|d| d.abs() <= MATCH_TOLERANCE);
    let mut off = 0usize;
    let mut matched = 0usize;
    for (m, e) in body.modules.iter().zip(extents) {
        if (m.position[k] - c).abs() <= MATCH_TOLERANCE {
            continue;
        }
        off += 1;
        let mut image = m.position;
        image[k] = 2.0 * c - image[k];
        if body
            .modules
            .iter()
            .zip(extents)
            .any(|(o, oe)| close(&o.position, &image) && close(oe, e))
        {
            matched += 1;
        }
    }
    ratio(matched as f64, off as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::genome::examples::{quadruped_genome, snake_genome};
    use crate::genome::{Edge, Face, Genome, GenomeParams, JointAxis, Node};
    use crate::phenotype::{develop, DevelopConfig};
    use nalgebra::UnitQuaternion;
    use rand::SeedableRng;

    const EPS: f64 = 1e-9;

    fn grow(g: &Genome) -> Phenotype {
        develop(g, &DevelopConfig::default())
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < EPS
    }

    /// Ranges and internal consistency every body must satisfy.
    fn check_ranges(m: &Morphology, what: &str) {
        for (name, v) in m.named_values() {
            assert!(v.is_finite() && v >= 0.0, "{what}: {name} = {v}");
        }
        for v in [
            m.snake_likeness,
            m.limbs_proportion,
            m.extensiveness,
            m.mid_over_long,
            m.short_over_long,
            m.coverage,
            m.joint_axis_diversity,
            m.twist_fraction,
            m.symmetry_x,
            m.symmetry_y,
            m.symmetry_z,
            m.symmetry,
        ] {
            assert!((0.0..=1.0).contains(&v), "{what}: ratio {v} in {m:?}");
        }
        if m.modules > 0 {
            assert!(m.snake_likeness > 0.0, "{what}");
            assert!(m.coverage > 0.0, "{what}");
            assert_eq!(m.joints, m.modules - 1, "{what}");
            assert!((1..=m.modules).contains(&m.longest_chain), "{what}");
            assert!(m.max_depth < m.longest_chain, "{what}");
            assert!(m.longest_chain <= 2 * m.max_depth + 1, "{what}");
            assert!(m.limbs + m.branch_points <= m.modules, "{what}");
            assert!(
                m.bbox_long >= m.bbox_mid && m.bbox_mid >= m.bbox_short,
                "{what}"
            );
            assert!(m.bbox_height <= m.bbox_long + EPS && m.bbox_height >= m.bbox_short - EPS);
            assert!(
                m.axis_directions <= 3 && m.axis_directions <= m.joints,
                "{what}"
            );
            let sym = m.symmetry_x.max(m.symmetry_y).max(m.symmetry_z);
            assert_eq!(m.symmetry, sym, "{what}");
            // In a tree, leaves = 2 + Σ over branch points of (degree − 2) ≥ 2 + branches.
            if m.modules >= 2 {
                assert!(m.limbs >= 2 + m.branch_points, "{what}: {m:?}");
            }
            if m.branch_points == 0 {
                assert_eq!(m.longest_chain, m.modules, "{what}: no branch ⇒ a chain");
            }
        }
    }

    #[test]
    fn a_straight_snake_is_perfectly_snake_like() {
        let m = measure(&grow(&snake_genome()));
        check_ranges(&m, "snake");
        assert_eq!((m.modules, m.joints), (5, 4));
        assert_eq!((m.limbs, m.branch_points), (2, 0));
        assert_eq!((m.longest_chain, m.max_depth), (5, 4));
        assert_eq!(m.snake_likeness, 1.0);
        assert_eq!(m.extensiveness, 1.0);
        assert_eq!(m.limbs_proportion, 0.5); // 2 ends of at most 4
                                             // 5 × 0.10 m plus 4 gaps of 0.01 m along x; 0.05 m across.
        assert!(close(m.bbox_long, 0.54), "{m:?}");
        assert!(close(m.bbox_mid, 0.05) && close(m.bbox_short, 0.05));
        assert!(close(m.bbox_height, 0.05));
        assert!(close(m.mid_over_long, 0.05 / 0.54));
        assert!(close(m.coverage, 0.5 / 0.54));
        assert!(close(m.total_mass, 5.0 * 0.10 * 0.05 * 0.05 * 1000.0));
        // All hinges about world y (pitch).
        assert_eq!(m.axis_directions, 1);
        assert_eq!(m.joint_axis_diversity, 0.0);
        assert_eq!(m.twist_fraction, 0.0);
        // Grown from one end: nothing mirrors across x = 0, and every module lies on the
        // y = 0 and z = 0 planes, which then count 0 (as in Revolve2).
        assert_eq!((m.symmetry_x, m.symmetry_y, m.symmetry_z), (0.0, 0.0, 0.0));
    }

    #[test]
    fn a_snake_grown_both_ways_from_its_middle_is_symmetric() {
        let size = [0.10, 0.05, 0.05];
        let g = Genome::from_parts(
            vec![
                Node::simple(size, 1, JointAxis::TangentU),
                Node::simple(size, 3, JointAxis::TangentV),
            ],
            vec![
                Edge {
                    reflect: true,
                    ..Edge::new(0, 1, Face::PosX)
                },
                Edge::new(1, 1, Face::PosX),
            ],
        );
        let body = grow(&g);
        let m = measure(&body);
        check_ranges(&m, "two-way snake");
        assert_eq!(m.modules, 7, "{m:?}");
        assert_eq!((m.longest_chain, m.max_depth), (7, 3));
        assert_eq!(m.snake_likeness, 1.0);
        assert_eq!((m.limbs, m.branch_points), (2, 0));
        assert_eq!(m.symmetry_x, 1.0);
        assert_eq!(m.symmetry, 1.0);
        assert!(close(m.bbox_long, 7.0 * 0.10 + 6.0 * 0.01));
    }

    #[test]
    fn a_single_module_is_well_defined() {
        let g = Genome::from_parts(
            vec![Node::simple([0.2, 0.1, 0.05], 1, JointAxis::TangentU)],
            vec![],
        );
        let m = measure(&grow(&g));
        check_ranges(&m, "single");
        assert_eq!(
            (m.modules, m.joints, m.limbs, m.branch_points),
            (1, 0, 0, 0)
        );
        assert_eq!((m.longest_chain, m.max_depth), (1, 0));
        assert_eq!(m.snake_likeness, 1.0);
        assert_eq!((m.limbs_proportion, m.extensiveness), (0.0, 0.0));
        assert!(close(m.bbox_long, 0.2) && close(m.bbox_mid, 0.1) && close(m.bbox_short, 0.05));
        assert!(close(m.bbox_height, 0.05));
        assert!(close(m.mid_over_long, 0.5) && close(m.short_over_long, 0.25));
        assert!(close(m.coverage, 1.0));
        assert_eq!((m.axis_directions, m.joint_axis_diversity), (0, 0.0));
        assert_eq!(m.twist_fraction, 0.0);
        assert_eq!(m.symmetry, 0.0);
    }

    #[test]
    fn an_empty_body_measures_zero() {
        let body = Phenotype {
            modules: vec![],
            joints: vec![],
            pruned_overlap: 0,
            pruned_max_modules: 0,
        };
        let m = measure(&body);
        assert!(m.values().iter().all(|&v| v == 0.0), "{m:?}");
        assert_eq!(
            measure(&grow(&Genome::from_parts(vec![], vec![]))).values(),
            m.values()
        );
    }

    #[test]
    fn a_star_has_many_limbs_and_is_not_snake_like() {
        let root = Node::simple([0.10, 0.10, 0.05], 1, JointAxis::TangentU);
        let arm = Node::simple([0.05, 0.05, 0.05], 1, JointAxis::TangentU);
        let faces = [Face::PosX, Face::NegX, Face::PosY, Face::NegY];
        let g = Genome::from_parts(
            vec![root, arm],
            faces.iter().map(|&f| Edge::new(0, 1, f)).collect(),
        );
        let m = measure(&grow(&g));
        check_ranges(&m, "star");
        assert_eq!((m.modules, m.limbs, m.branch_points), (5, 4, 1));
        assert_eq!((m.longest_chain, m.max_depth), (3, 1));
        assert!(close(m.snake_likeness, 0.6));
        assert_eq!(m.limbs_proportion, 1.0); // a star: the most leaves possible
        assert_eq!(m.extensiveness, 0.0);
        // The ±x arms mirror each other across x = 0, the ±y arms across y = 0.
        assert_eq!((m.symmetry_x, m.symmetry_y), (1.0, 1.0));
        assert_eq!(m.symmetry_z, 0.0); // every module centre lies on z = 0
                                       // Arms hinge about their face's u tangent: world y on the ±x faces, z on the ±y.
        assert_eq!(m.axis_directions, 2);
        assert!(close(m.joint_axis_diversity, 2f64.ln() / 3f64.ln()));
        // Square footprint: 0.10 + 2 × (0.01 + 0.05) = 0.22 along both x and y.
        assert!(close(m.bbox_long, 0.22) && close(m.bbox_mid, 0.22));
        assert!(close(m.mid_over_long, 1.0));
    }

    #[test]
    fn the_quadruped_is_bilaterally_symmetric_with_four_limbs() {
        let body = grow(&quadruped_genome());
        let m = measure(&body);
        check_ranges(&m, "quadruped");
        assert_eq!((m.modules, m.joints), (10, 9));
        assert_eq!((m.limbs, m.branch_points), (4, 2)); // shins; front and rear bodies
                                                        // shin–thigh–front–rear–thigh–shin.
        assert_eq!(m.longest_chain, 6);
        assert!(close(m.snake_likeness, 0.6));
        assert!(close(m.extensiveness, 4.0 / 8.0)); // the four thighs
        assert_eq!(m.symmetry_y, 1.0);
        assert_eq!(m.symmetry, 1.0);
        assert!(m.symmetry_x < 1.0); // the rear body has no front counterpart
                                     // Thighs hinge about z, shins and the rear body about y; nothing twists.
        assert_eq!(m.axis_directions, 2);
        let (pz, py) = (4.0 / 9.0f64, 5.0 / 9.0f64);
        let h = -(pz * pz.ln() + py * py.ln()) / 3f64.ln();
        assert!(close(m.joint_axis_diversity, h));
        assert_eq!(m.twist_fraction, 0.0);
        // Less snake-like than the snake, more limbs.
        let s = measure(&grow(&snake_genome()));
        assert!(m.snake_likeness < s.snake_likeness && m.limbs > s.limbs);

        // Losing one leg (thigh and shin) breaks the left/right symmetry.
        let thigh = (1..body.modules.len())
            .find(|&i| body.modules[i].parent == Some(0) && body.modules[i].node == 1)
            .unwrap();
        let lame = measure(&body.without_subtrees(&[thigh]));
        check_ranges(&lame, "three legs");
        assert_eq!((lame.modules, lame.limbs, lame.branch_points), (8, 3, 1));
        assert!(close(lame.symmetry_y, 4.0 / 6.0), "{lame:?}");
    }

    #[test]
    fn joint_axes_spread_and_twists() {
        // A chain whose three hinges lie along three directions, one of them a twist.
        let size = [0.08, 0.06, 0.05];
        let g = Genome::from_parts(
            vec![
                Node::simple(size, 1, JointAxis::TangentU),
                Node::simple(size, 1, JointAxis::TangentU),
                Node::simple(size, 1, JointAxis::TangentV),
                Node::simple(size, 1, JointAxis::Normal),
            ],
            vec![
                Edge::new(0, 1, Face::PosX),
                Edge::new(1, 2, Face::PosX),
                Edge::new(2, 3, Face::PosX),
            ],
        );
        let m = measure(&grow(&g));
        check_ranges(&m, "mixed axes");
        assert_eq!(m.snake_likeness, 1.0);
        assert_eq!(m.axis_directions, 3);
        assert!(close(m.joint_axis_diversity, 1.0));
        assert!(close(m.twist_fraction, 1.0 / 3.0));

        // All twists: every hinge along the snake's own axis.
        let g = Genome::from_parts(
            vec![
                Node::simple(size, 1, JointAxis::Normal),
                Node::simple(size, 5, JointAxis::Normal),
            ],
            vec![Edge::new(0, 1, Face::PosY), Edge::new(1, 1, Face::PosY)],
        );
        let m = measure(&grow(&g));
        check_ranges(&m, "twister");
        assert_eq!(m.twist_fraction, 1.0);
        assert_eq!((m.axis_directions, m.joint_axis_diversity), (1, 0.0));
    }

    #[test]
    fn a_lopsided_body_is_not_symmetric() {
        let g = Genome::from_parts(
            vec![
                Node::simple([0.10, 0.10, 0.10], 1, JointAxis::TangentU),
                Node::simple([0.05, 0.05, 0.05], 1, JointAxis::TangentU),
                Node::simple([0.08, 0.04, 0.06], 1, JointAxis::TangentU),
            ],
            vec![
                Edge::new(0, 1, Face::PosX),
                Edge::new(0, 2, Face::NegY),
                Edge::new(0, 1, Face::PosZ),
            ],
        );
        let m = measure(&grow(&g));
        check_ranges(&m, "lopsided");
        assert_eq!(m.modules, 4);
        assert_eq!((m.symmetry_x, m.symmetry_y, m.symmetry_z), (0.0, 0.0, 0.0));
    }

    #[test]
    fn fields_match_serialisation_and_csv() {
        let m = measure(&grow(&quadruped_genome()));
        let json = serde_json::to_value(&m).unwrap();
        let keys: Vec<&str> = json
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        let mut want = Morphology::FIELDS.to_vec();
        let mut got = keys.clone();
        want.sort_unstable();
        got.sort_unstable();
        assert_eq!(got, want);
        for (name, v) in m.named_values() {
            assert_eq!(json[name].as_f64().unwrap(), v, "{name}");
        }
        let header = Morphology::csv_header();
        let row = m.csv_row();
        assert_eq!(header.split(',').collect::<Vec<_>>(), Morphology::FIELDS);
        let cells: Vec<f64> = row.split(',').map(|c| c.parse().unwrap()).collect();
        assert_eq!(cells, m.values().to_vec());
        assert!(
            row.starts_with("10,9,4,2,"),
            "counts print as integers: {row}"
        );
        let back: Morphology = serde_json::from_value(json).unwrap();
        assert_eq!(back, m);
    }

    /// The body turned a quarter turn about world z through the root centre.
    fn turned(body: &Phenotype) -> Phenotype {
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
        let mut b = body.clone();
        for m in &mut b.modules {
            m.position = q * m.position;
            m.rotation = q * m.rotation;
        }
        for j in &mut b.joints {
            j.anchor = q * j.anchor;
            j.axis = q * j.axis;
        }
        b
    }

    /// Brute-force diameter: the longest of all pairwise tree paths, in modules.
    fn brute_longest_chain(body: &Phenotype) -> usize {
        let nb = adjacency(body);
        (0..body.modules.len())
            .map(|s| distances(&nb, s).into_iter().max().unwrap() + 1)
            .max()
            .unwrap()
    }

    #[test]
    fn random_bodies_measure_in_range_and_consistently() {
        let params = GenomeParams::default();
        let (mut branched, mut symmetric) = (0, 0);
        for seed in 0..60u64 {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let body = grow(&Genome::random(&mut rng, &params));
            let m = measure(&body);
            let what = format!("seed {seed}");
            check_ranges(&m, &what);
            assert_eq!(m.longest_chain, brute_longest_chain(&body), "{what}");
            let degree = adjacency(&body);
            let leaves = degree.iter().filter(|d| d.len() == 1).count();
            assert_eq!(m.limbs, leaves, "{what}");
            branched += usize::from(m.branch_points > 0);
            symmetric += usize::from(m.symmetry > 0.0);
            // A quarter turn about the vertical changes no measure except which of the x and
            // y planes is symmetric.
            let t = measure(&turned(&body));
            for (name, a, b) in Morphology::FIELDS
                .iter()
                .zip(m.values())
                .zip(t.values())
                .map(|((n, a), b)| (n, a, b))
            {
                let (a, b) = match *name {
                    "symmetry_x" => (a, t.symmetry_y),
                    "symmetry_y" => (a, t.symmetry_x),
                    _ => (a, b),
                };
                assert!((a - b).abs() < 1e-9, "{what}: {name} {a} vs {b}");
            }
        }
        // The sample is not all chains, nor all asymmetric (28 and 19 of the 60 when written).
        assert!(branched >= 10 && symmetric >= 5, "{branched} {symmetric}");
    }

    #[test]
    fn golden_robots_measure_in_range() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/golden");
        let mut seen = 0;
        for name in ["walker", "tower", "quick_front"] {
            let path = dir.join(format!("{name}_genome.json"));
            for (k, g) in Genome::load_list(&path).unwrap().iter().enumerate() {
                let body = grow(g);
                let m = measure(&body);
                check_ranges(&m, &format!("{name}[{k}]"));
                assert!(!m.csv_row().contains("-0"), "{}", m.csv_row());
                assert_eq!(m.modules, body.modules.len());
                assert!(close(m.total_mass, body.total_mass()));
                seen += 1;
            }
        }
        assert!(seen >= 3);
    }
}
