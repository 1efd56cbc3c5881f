//! Whether a compiled MuJoCo model's settings can be physical: the checks both MuJoCo
//! bindings (crates/mujoco22, crates/mujoco4) make after compiling a model, so that both
//! engines refuse the same models with the same sentence. Each binding reads the numbers
//! out of its own `mjModel` into a [`Settings`]; the rules are here, once.

/// The settings of a compiled model that the checks read.
pub struct Settings<'a> {
    pub timestep: f64,
    pub gravity: [f64; 3],
    pub wind: [f64; 3],
    pub magnetic: [f64; 3],
    pub density: f64,
    pub viscosity: f64,
    pub tolerance: f64,
    pub noslip_tolerance: f64,
    pub impratio: f64,
    /// Per degree of freedom: its joint, dry friction, armature and damping.
    pub dof_joint: &'a [i32],
    pub dof_frictionloss: &'a [f64],
    pub dof_armature: &'a [f64],
    pub dof_damping: &'a [f64],
    /// Per joint.
    pub joint_stiffness: &'a [f64],
    /// Three per geom.
    pub geom_friction: &'a [f64],
    /// Per body.
    pub body_mass: &'a [f64],
}

/// What a sentence calls an element (`joint "m1_hinge"`, `geom 3`).
pub enum Element {
    Joint,
    Geom,
    Body,
}

/// The first setting that cannot be physical, as a sentence naming it and its value; None
/// if every one is: the options (timestep > 0; gravity, wind, magnetic field finite; medium
/// density and viscosity, the tolerances ≥ 0, impratio positive), and per joint and geom
/// the dry friction, armature, stiffness and surface friction (finite; friction and
/// armature ≥ 0) and the body masses (finite, ≥ 0). Joint damping must be finite but may
/// be negative (tests use it to provoke a blow-up). `name(kind, i)` is element i's name in
/// the model, if it has one.
pub fn unphysical(s: &Settings, name: impl Fn(Element, usize) -> Option<String>) -> Option<String> {
    let bad =
        |what: String, v: f64, rule: &str| Some(format!("{what} = {v} is not physical: {rule}"));
    let called = |kind: Element, word: &str, i: usize| match name(kind, i) {
        Some(n) if !n.is_empty() => format!("{word} {n:?}"),
        _ => format!("{word} {i}"),
    };
    if !(s.timestep.is_finite() && s.timestep > 0.0) {
        return bad(
            "option timestep".into(),
            s.timestep,
            "it must be a positive number of seconds",
        );
    }
    for (what, v) in [
        ("gravity", s.gravity),
        ("wind", s.wind),
        ("magnetic", s.magnetic),
    ] {
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return bad(format!("option {what}"), *x, "it must be finite");
        }
    }
    for (what, v) in [
        ("density", s.density),
        ("viscosity", s.viscosity),
        ("tolerance", s.tolerance),
        ("noslip_tolerance", s.noslip_tolerance),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return bad(format!("option {what}"), v, "it must be a number ≥ 0");
        }
    }
    if !(s.impratio.is_finite() && s.impratio > 0.0) {
        return bad(
            "option impratio".into(),
            s.impratio,
            "it must be a positive number",
        );
    }
    let joint = |d: usize| called(Element::Joint, "joint", s.dof_joint[d].max(0) as usize);
    for d in 0..s.dof_joint.len() {
        let (fl, arm, damp) = (s.dof_frictionloss[d], s.dof_armature[d], s.dof_damping[d]);
        if !(fl.is_finite() && fl >= 0.0) {
            return bad(
                format!("{} frictionloss", joint(d)),
                fl,
                "dry friction must be a number ≥ 0",
            );
        }
        if !(arm.is_finite() && arm >= 0.0) {
            return bad(
                format!("{} armature", joint(d)),
                arm,
                "it must be a number ≥ 0",
            );
        }
        if !damp.is_finite() {
            return bad(format!("{} damping", joint(d)), damp, "it must be finite");
        }
    }
    for (j, k) in s.joint_stiffness.iter().enumerate() {
        if !k.is_finite() {
            return bad(
                format!("{} stiffness", called(Element::Joint, "joint", j)),
                *k,
                "it must be finite",
            );
        }
    }
    for (g, f) in s.geom_friction.chunks(3).enumerate() {
        if let Some(x) = f.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
            return bad(
                format!("{} friction", called(Element::Geom, "geom", g)),
                *x,
                "friction coefficients must be numbers ≥ 0",
            );
        }
    }
    for (b, x) in s.body_mass.iter().enumerate() {
        if !(x.is_finite() && *x >= 0.0) {
            return bad(
                format!("{} mass", called(Element::Body, "body", b)),
                *x,
                "it must be a number ≥ 0",
            );
        }
    }
    None
}
