//! Oriented-box overlap by the separating-axis theorem (15 axes: 3 face normals of each box
//! and the 9 cross products of their edge directions).

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use super::Module;

/// Boxes closer than this along every axis count as overlapping; boxes that touch face to
/// face (or are apart by less than this) do not. Metres.
pub const OVERLAP_TOLERANCE: f64 = 1e-9;

/// An oriented box: centre, unit axes (the columns of `axes`), half edge lengths.
#[derive(Clone, Debug, PartialEq)]
pub struct Obb {
    pub center: Vector3<f64>,
    pub axes: Matrix3<f64>,
    pub half_size: Vector3<f64>,
}

impl Obb {
    pub fn new(
        center: Vector3<f64>,
        rotation: &UnitQuaternion<f64>,
        half_size: Vector3<f64>,
    ) -> Obb {
        Obb {
            center,
            axes: rotation.to_rotation_matrix().into_inner(),
            half_size,
        }
    }

    /// The box a module occupies in the design posture.
    pub fn of_module(m: &Module) -> Obb {
        Obb::new(m.position, &m.rotation, m.half_size)
    }

    /// Half the box's extent along the unit direction `l`.
    fn radius(&self, l: &Vector3<f64>) -> f64 {
        (0..3)
            .map(|i| self.half_size[i] * self.axes.column(i).dot(l).abs())
            .sum()
    }
}

/// True if the interiors of `a` and `b` intersect by more than [`OVERLAP_TOLERANCE`]:
/// no candidate axis separates them. Degenerate cross-product axes (parallel edges) are
/// skipped; the face normals cover those cases.
pub fn boxes_overlap(a: &Obb, b: &Obb) -> bool {
    let d = b.center - a.center;
    let separated = |l: Vector3<f64>| -> bool {
        let norm = l.norm();
        if norm < 1e-9 {
            return false;
        }
        let l = l / norm;
        d.dot(&l).abs() >= a.radius(&l) + b.radius(&l) - OVERLAP_TOLERANCE
    };
    for i in 0..3 {
        if separated(a.axes.column(i).into_owned()) || separated(b.axes.column(i).into_owned()) {
            return false;
        }
    }
    for i in 0..3 {
        for j in 0..3 {
            if separated(a.axes.column(i).cross(&b.axes.column(j))) {
                return false;
            }
        }
    }
    true
}

/// True if two modules overlap (see [`boxes_overlap`]).
pub fn modules_overlap(a: &Module, b: &Module) -> bool {
    boxes_overlap(&Obb::of_module(a), &Obb::of_module(b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_4;

    fn cube(x: f64, y: f64, z: f64, rot: UnitQuaternion<f64>) -> Obb {
        Obb::new(Vector3::new(x, y, z), &rot, Vector3::new(0.5, 0.5, 0.5))
    }

    #[test]
    fn axis_aligned_cases() {
        let id = UnitQuaternion::identity();
        assert!(boxes_overlap(
            &cube(0.0, 0.0, 0.0, id),
            &cube(0.9, 0.0, 0.0, id)
        ));
        // Touching faces and a gap are not overlaps.
        assert!(!boxes_overlap(
            &cube(0.0, 0.0, 0.0, id),
            &cube(1.0, 0.0, 0.0, id)
        ));
        assert!(!boxes_overlap(
            &cube(0.0, 0.0, 0.0, id),
            &cube(1.01, 0.3, 0.0, id)
        ));
        assert!(boxes_overlap(
            &cube(0.0, 0.0, 0.0, id),
            &cube(0.0, 0.0, 0.0, id)
        ));
    }

    #[test]
    fn rotated_cases() {
        let id = UnitQuaternion::identity();
        let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_4);
        // A cube turned 45° about z reaches √2/2 ≈ 0.707 along x.
        assert!(boxes_overlap(
            &cube(0.0, 0.0, 0.0, id),
            &cube(1.15, 0.0, 0.0, r)
        ));
        assert!(!boxes_overlap(
            &cube(0.0, 0.0, 0.0, id),
            &cube(1.25, 0.0, 0.0, r)
        ));
        // Edge-edge case: A turned 45° about z (an edge along z at x = √2/2), B turned 45°
        // about y (an edge along y at x = c − √2/2). Face normals separate only for
        // c > 1.914; the cross axis z × y = −x separates for c > √2.
        let a = cube(0.0, 0.0, 0.0, r);
        let ry = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_4);
        assert!(!boxes_overlap(&a, &cube(1.6, 0.0, 0.0, ry)));
        assert!(!boxes_overlap(&cube(1.6, 0.0, 0.0, ry), &a));
        assert!(boxes_overlap(&a, &cube(1.3, 0.0, 0.0, ry)));
    }
}
