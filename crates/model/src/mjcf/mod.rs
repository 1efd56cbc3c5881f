//! MJCF emission: phenotype → MuJoCo XML, written with quick-xml into the scene template
//! of `mjcf_templates/scene.xml` (docs/export.md, "robot.xml": the scene and its names).
//!
//! Naming (stable: controllers, tests and users find things by these names). For module
//! `m<i>` (root `m0`):
//! * body `m<i>`, box geom `m<i>_box`, centre site `m<i>_site`, touch zone site `m<i>_zone`;
//! * for `i > 0` the hinge to its parent `m<i>_hinge`, its motor `m<i>_motor`, and sensors
//!   `m<i>_jpos` (jointpos), `m<i>_jvel` (jointvel), `m<i>_jtrq` (actuatorfrc);
//! * for every module sensors `m<i>_quat` (framequat), `m<i>_vel` (velocimeter),
//!   `m<i>_gyro` (gyro), `m<i>_touch` (touch).
//!
//! The root gets a free joint `root` and is placed so the robot's lowest point is
//! `physics.drop_height` above the floor. Only attributes that both MuJoCo 2.2 and current
//! MuJoCo accept are written; `limited`/`ctrllimited` are always explicit.

pub use modevo_base::num;

use crate::phenotype::Phenotype;
use crate::physics::PhysicsConfig;
use crate::terrain::{Ground, FIELD_BASE, FIELD_FILE};
use nalgebra::{UnitQuaternion, Vector3};
use quick_xml::events::{BytesEnd, BytesStart, BytesText, Event};
use quick_xml::{Reader, Writer};
use std::fmt::Write as _;

/// The scene shell, compiled into the binary so modevo works from any folder.
pub const SCENE_TEMPLATE: &str = include_str!("../../../../mjcf_templates/scene.xml");

/// Errors of MJCF emission (only a broken template can cause one).
#[derive(Debug, thiserror::Error)]
pub enum MjcfError {
    #[error("the scene template is not valid XML: {0}")]
    Template(String),
    #[error("the scene template lacks <{0}>")]
    MissingSection(&'static str),
}

/// Per-module sensor names, in the order they are emitted.
pub fn sensor_names(module: usize, has_joint: bool) -> Vec<String> {
    let mut v = Vec::new();
    if has_joint {
        for s in ["jpos", "jvel", "jtrq"] {
            v.push(format!("m{module}_{s}"));
        }
    }
    for s in ["quat", "vel", "gyro", "touch"] {
        v.push(format!("m{module}_{s}"));
    }
    v
}

fn vec3(v: &Vector3<f64>) -> String {
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}

fn quat(q: &UnitQuaternion<f64>) -> String {
    let q = q.quaternion();
    format!("{} {} {} {}", num(q.w), num(q.i), num(q.j), num(q.k))
}

/// Builds the robot parts of the MJCF: the `<body>` tree, the actuators and the sensors.
struct RobotXml {
    bodies: String,
    actuators: String,
    sensors: String,
}

fn robot_xml(p: &Phenotype, physics: &PhysicsConfig, ground: &Ground) -> RobotXml {
    let lift = Vector3::new(0.0, 0.0, ground.lift(p, physics.drop_height));
    let mut bodies = String::new();
    let mut actuators = String::new();
    let mut sensors = String::new();
    // Depth-first over the tree so bodies nest; modules keep their breadth-first indices.
    fn body(
        p: &Phenotype,
        physics: &PhysicsConfig,
        i: usize,
        lift: &Vector3<f64>,
        indent: usize,
        out: &mut String,
    ) {
        let m = &p.modules[i];
        let pad = "  ".repeat(indent);
        let (pos, rot) = match m.parent {
            None => (m.position + lift, m.rotation),
            Some(pi) => {
                let par = &p.modules[pi];
                let inv = par.rotation.inverse();
                (inv * (m.position - par.position), inv * m.rotation)
            }
        };
        let _ = write!(out, "{pad}<body name=\"m{i}\" pos=\"{}\"", vec3(&pos));
        if rot.angle() > 1e-12 {
            let _ = write!(out, " quat=\"{}\"", quat(&rot));
        }
        out.push_str(">\n");
        let inner = "  ".repeat(indent + 1);
        match m.joint {
            None => {
                let _ = writeln!(out, "{inner}<freejoint name=\"root\"/>");
            }
            Some(j) => {
                let joint = &p.joints[j];
                let inv = m.rotation.inverse();
                let anchor = inv * (joint.anchor - m.position);
                let axis = inv * joint.axis;
                let _ = writeln!(
                    out,
                    "{inner}<joint name=\"m{i}_hinge\" type=\"hinge\" pos=\"{}\" axis=\"{}\" limited=\"true\" range=\"{} {}\"/>",
                    vec3(&anchor),
                    vec3(&axis),
                    num(-joint.range),
                    num(joint.range)
                );
            }
        }
        let volume = 8.0 * m.half_size.x * m.half_size.y * m.half_size.z;
        // The configured density when it is the module's (mass / volume would differ from
        // it in the last bit), else the density that gives the module's mass.
        let density = if volume > 0.0 && (m.mass - physics.density * volume).abs() > 1e-12 * m.mass
        {
            m.mass / volume
        } else {
            physics.density
        };
        let material = if m.parent.is_none() {
            " material=\"root\""
        } else {
            ""
        };
        let _ = writeln!(
            out,
            "{inner}<geom name=\"m{i}_box\" type=\"box\" size=\"{}\" density=\"{}\"{material}/>",
            vec3(&m.half_size),
            num(density)
        );
        let _ = writeln!(out, "{inner}<site name=\"m{i}_site\" size=\"0.005\"/>");
        let zone = m.half_size.add_scalar(0.002);
        let _ = writeln!(
            out,
            "{inner}<site name=\"m{i}_zone\" type=\"box\" size=\"{}\" rgba=\"0 0 0 0\"/>",
            vec3(&zone)
        );
        for &c in &m.children {
            body(p, physics, c, lift, indent + 1, out);
        }
        let _ = writeln!(out, "{pad}</body>");
    }
    if !p.modules.is_empty() {
        body(p, physics, 0, &lift, 2, &mut bodies);
    }
    for (i, m) in p.modules.iter().enumerate() {
        if m.joint.is_some() {
            let _ = writeln!(
                actuators,
                "    <motor name=\"m{i}_motor\" joint=\"m{i}_hinge\"/>"
            );
            let _ = writeln!(
                sensors,
                "    <jointpos name=\"m{i}_jpos\" joint=\"m{i}_hinge\"/>"
            );
            let _ = writeln!(
                sensors,
                "    <jointvel name=\"m{i}_jvel\" joint=\"m{i}_hinge\"/>"
            );
            let _ = writeln!(
                sensors,
                "    <actuatorfrc name=\"m{i}_jtrq\" actuator=\"m{i}_motor\"/>"
            );
        }
        let _ = writeln!(
            sensors,
            "    <framequat name=\"m{i}_quat\" objtype=\"body\" objname=\"m{i}\"/>"
        );
        let _ = writeln!(
            sensors,
            "    <velocimeter name=\"m{i}_vel\" site=\"m{i}_site\"/>"
        );
        let _ = writeln!(sensors, "    <gyro name=\"m{i}_gyro\" site=\"m{i}_site\"/>");
        let _ = writeln!(
            sensors,
            "    <touch name=\"m{i}_touch\" site=\"m{i}_zone\"/>"
        );
    }
    RobotXml {
        bodies,
        actuators,
        sensors,
    }
}

/// Sets (or adds) attribute `key` of `e` to `value`, keeping the others in order.
fn with_attr(e: &BytesStart, key: &str, value: &str) -> BytesStart<'static> {
    let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
    let mut out = BytesStart::new(name);
    let mut found = false;
    for a in e.attributes().flatten() {
        if a.key.as_ref() == key.as_bytes() {
            out.push_attribute((key, value));
            found = true;
        } else {
            let v = a
                .unescape_value()
                .map(|c| c.into_owned())
                .unwrap_or_default();
            out.push_attribute((
                std::str::from_utf8(a.key.as_ref()).unwrap_or(""),
                v.as_str(),
            ));
        }
    }
    if !found {
        out.push_attribute((key, value));
    }
    out
}

/// The config-driven attributes of a template element, given its enclosing element.
fn physics_attrs(
    tag: &str,
    parent: Option<&str>,
    ph: &PhysicsConfig,
) -> Vec<(&'static str, String)> {
    let friction = format!("{} 0.005 0.0001", num(ph.friction));
    match (tag, parent) {
        ("option", _) => {
            let mut v = vec![
                ("timestep", num(ph.timestep)),
                ("gravity", format!("0 0 {}", num(-ph.gravity))),
                ("integrator", ph.integrator.mjcf_name().into()),
            ];
            // Only a non-default friction model adds attributes: "soft" output is unchanged.
            for &(k, val) in ph.friction_model.option_attrs() {
                v.push((k, val.into()));
            }
            v
        }
        ("geom", Some("default")) => {
            let mut v = vec![("density", num(ph.density)), ("friction", friction)];
            // The default class reaches every geom, the floor's too.
            if let Some(tc) = ph.contacts.mujoco_solref(ph.timestep) {
                v.push(("solref", format!("{} 1", num(tc))));
            }
            v
        }
        ("geom", Some("worldbody")) => vec![("friction", friction)],
        ("joint", Some("default")) => {
            let mut v = vec![
                ("damping", num(ph.joint_damping)),
                ("frictionloss", num(ph.joint_friction)),
            ];
            if let Some(tc) = ph.friction_model.joint_solreffriction(ph.timestep) {
                v.push(("solreffriction", format!("{} 1", num(tc))));
            }
            if let Some(tc) = ph.joint_limits.mujoco_solreflimit(ph.timestep) {
                v.push(("solreflimit", format!("{} 1", num(tc))));
            }
            v
        }
        ("motor", Some("default")) => vec![(
            "ctrlrange",
            format!("{} {}", num(-ph.torque_limit), num(ph.torque_limit)),
        )],
        _ => vec![],
    }
}

/// An MJCF document and the files it references by name (a height field's data), which
/// go beside it on disk or into MuJoCo's virtual file system.
#[derive(Clone, Debug, PartialEq)]
pub struct Mjcf {
    pub xml: String,
    /// (file name, contents).
    pub files: Vec<(String, Vec<u8>)>,
}

/// The ground's world geoms (steps, a height field), as MJCF lines.
fn ground_geoms(ground: &Ground) -> String {
    let mut out = String::new();
    match ground {
        Ground::Flat | Ground::Plane { .. } => {}
        Ground::Steps(boxes) => {
            for (k, b) in boxes.iter().enumerate() {
                let (s, c) = (0.5 * b.yaw).sin_cos();
                let _ = writeln!(
                    out,
                    "    <geom name=\"step{}\" type=\"box\" pos=\"{} {} {}\" size=\"{} {} {}\" quat=\"{} 0 0 {}\" rgba=\"{}\"/>",
                    k + 1,
                    num(b.centre[0]),
                    num(b.centre[1]),
                    num(b.centre[2]),
                    num(b.half[0]),
                    num(b.half[1]),
                    num(b.half[2]),
                    num(c),
                    num(s),
                    if k % 2 == 0 { "0.66 0.62 0.55 1" } else { "0.58 0.55 0.49 1" }
                );
            }
        }
        Ground::Field(g) => {
            let _ = writeln!(
                out,
                "    <geom name=\"terrain\" type=\"hfield\" hfield=\"terrain\" pos=\"0 0 {}\" rgba=\"0.62 0.58 0.50 1\"/>",
                num(g.z_min)
            );
        }
    }
    out
}

/// The ground's assets (a height field), as MJCF lines.
fn ground_assets(ground: &Ground) -> String {
    match ground {
        Ground::Field(g) => format!(
            "    <hfield name=\"terrain\" file=\"{FIELD_FILE}\" size=\"{} {} {} {}\"/>\n",
            num(g.half[0]),
            num(g.half[1]),
            num(g.elevation),
            num(FIELD_BASE)
        ),
        _ => String::new(),
    }
}

/// The ground's attributes on the template's `floor` geom (a slope tilts it, a field's
/// skirt lowers it).
fn floor_attrs(ground: &Ground) -> Vec<(&'static str, String)> {
    match ground {
        Ground::Plane { normal: n } => vec![(
            "zaxis",
            format!("{} {} {}", num(n[0]), num(n[1]), num(n[2])),
        )],
        Ground::Field(_) => vec![("pos", format!("0 0 {}", num(ground.floor_z())))],
        _ => vec![],
    }
}

/// Emits the complete MJCF of `p` into the built-in scene template.
pub fn to_mjcf(
    p: &Phenotype,
    physics: &PhysicsConfig,
    model_name: &str,
) -> Result<String, MjcfError> {
    to_mjcf_with_template(p, physics, model_name, SCENE_TEMPLATE)
}

/// As [`to_mjcf`], on `ground`: the document and the files it names.
pub fn to_mjcf_on(
    p: &Phenotype,
    physics: &PhysicsConfig,
    ground: &Ground,
    model_name: &str,
) -> Result<Mjcf, MjcfError> {
    let xml = emit(p, physics, ground, model_name, SCENE_TEMPLATE)?;
    let files = match ground {
        Ground::Field(g) => vec![(FIELD_FILE.to_owned(), g.to_mujoco_bin())],
        _ => vec![],
    };
    Ok(Mjcf { xml, files })
}

/// As [`to_mjcf_on`], with the `locked` joints of [`to_mjcf_locked`].
pub fn to_mjcf_locked_on(
    p: &Phenotype,
    physics: &PhysicsConfig,
    ground: &Ground,
    model_name: &str,
    locks: &[(usize, f64)],
) -> Result<Mjcf, MjcfError> {
    let mut doc = to_mjcf_on(p, physics, ground, model_name)?;
    doc.xml = with_locks(doc.xml, physics, locks);
    Ok(doc)
}

/// As [`to_mjcf`], with joint `j` of every `(j, angle)` welded at `angle` by a joint
/// equality constraint `m<j+1>_lock` (the `locked` damage mode), as stiff as MuJoCo
/// allows at this timestep (solref time constant 2·dt, critically damped).
pub fn to_mjcf_locked(
    p: &Phenotype,
    physics: &PhysicsConfig,
    model_name: &str,
    locks: &[(usize, f64)],
) -> Result<String, MjcfError> {
    Ok(with_locks(to_mjcf(p, physics, model_name)?, physics, locks))
}

fn with_locks(xml: String, physics: &PhysicsConfig, locks: &[(usize, f64)]) -> String {
    let mut eq = String::from("  <equality>\n");
    for &(j, angle) in locks {
        let m = j + 1;
        let _ = writeln!(
            eq,
            "    <joint name=\"m{m}_lock\" joint1=\"m{m}_hinge\" polycoef=\"{} 0 0 0 0\" solref=\"{} 1\"/>",
            num(angle),
            num(2.0 * physics.timestep)
        );
    }
    eq.push_str("  </equality>\n</mujoco>");
    xml.replacen("</mujoco>", &eq, 1)
}

/// As [`to_mjcf`], with another scene template.
pub fn to_mjcf_with_template(
    p: &Phenotype,
    physics: &PhysicsConfig,
    model_name: &str,
    template: &str,
) -> Result<String, MjcfError> {
    emit(p, physics, &Ground::Flat, model_name, template)
}

fn emit(
    p: &Phenotype,
    physics: &PhysicsConfig,
    ground: &Ground,
    model_name: &str,
    template: &str,
) -> Result<String, MjcfError> {
    let mut robot = robot_xml(p, physics, ground);
    robot.bodies.insert_str(0, &ground_geoms(ground));
    let assets = ground_assets(ground);
    let mut asset_seen = assets.is_empty();
    let mut reader = Reader::from_str(template);
    let mut writer = Writer::new(Vec::with_capacity(template.len() + robot.bodies.len() * 2));
    let mut stack: Vec<String> = Vec::new();
    let mut seen = [false; 3];
    let tpl = |e: quick_xml::Error| MjcfError::Template(e.to_string());
    loop {
        let ev = reader.read_event().map_err(tpl)?;
        match ev {
            Event::Eof => break,
            Event::Start(ref e) | Event::Empty(ref e) => {
                let tag = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                let mut el = e.to_owned();
                if tag == "mujoco" {
                    el = with_attr(&el, "model", model_name);
                }
                let parent = stack.last().map(String::as_str);
                for (k, v) in physics_attrs(&tag, parent, physics) {
                    el = with_attr(&el, k, &v);
                }
                let is_floor = tag == "geom"
                    && parent == Some("worldbody")
                    && e.try_get_attribute("name")
                        .ok()
                        .flatten()
                        .is_some_and(|a| a.value.as_ref() == b"floor");
                if is_floor {
                    for (k, v) in floor_attrs(ground) {
                        el = with_attr(&el, k, &v);
                    }
                }
                if matches!(ev, Event::Start(_)) {
                    writer
                        .write_event(Event::Start(el))
                        .map_err(|e| MjcfError::Template(e.to_string()))?;
                    stack.push(tag);
                } else {
                    // An empty <actuator/> or <sensor/> in a template still receives the robot.
                    let section = match tag.as_str() {
                        "worldbody" => Some((0, &robot.bodies)),
                        "actuator" => Some((1, &robot.actuators)),
                        "sensor" => Some((2, &robot.sensors)),
                        _ => None,
                    };
                    match section {
                        Some((k, text)) => {
                            seen[k] = true;
                            writer
                                .write_event(Event::Start(el))
                                .map_err(|e| MjcfError::Template(e.to_string()))?;
                            write_raw(&mut writer, text)?;
                            writer
                                .write_event(Event::End(BytesEnd::new(tag)))
                                .map_err(|e| MjcfError::Template(e.to_string()))?;
                        }
                        None => writer
                            .write_event(Event::Empty(el))
                            .map_err(|e| MjcfError::Template(e.to_string()))?,
                    }
                }
            }
            Event::End(ref e) => {
                let tag = stack.pop().unwrap_or_default();
                let section = match tag.as_str() {
                    "worldbody" => Some((0, &robot.bodies)),
                    "actuator" => Some((1, &robot.actuators)),
                    "sensor" => Some((2, &robot.sensors)),
                    _ => None,
                };
                if let Some((k, text)) = section {
                    seen[k] = true;
                    write_raw(&mut writer, text)?;
                }
                if tag == "asset" && !asset_seen {
                    asset_seen = true;
                    write_raw(&mut writer, &assets)?;
                }
                writer
                    .write_event(Event::End(e.to_owned()))
                    .map_err(|e| MjcfError::Template(e.to_string()))?;
            }
            Event::Comment(_) => {} // the template's comments describe the template, not the robot
            other => writer
                .write_event(other)
                .map_err(|e| MjcfError::Template(e.to_string()))?,
        }
    }
    for (k, name) in ["worldbody", "actuator", "sensor"].into_iter().enumerate() {
        if !seen[k] {
            return Err(MjcfError::MissingSection(name));
        }
    }
    if !asset_seen {
        return Err(MjcfError::MissingSection("asset"));
    }
    let mut xml =
        String::from_utf8(writer.into_inner()).map_err(|e| MjcfError::Template(e.to_string()))?;
    let header =
        "<!-- generated by modevo: one body per module; names m<i>_* (see docs/export.md) -->\n";
    xml.insert_str(0, header);
    // Drop the blank lines left where template comments and whitespace were.
    let mut out = String::with_capacity(xml.len());
    for line in xml.lines().filter(|l| !l.trim().is_empty()) {
        out.push_str(line.trim_end());
        out.push('\n');
    }
    Ok(out)
}

fn write_raw(w: &mut Writer<Vec<u8>>, text: &str) -> Result<(), MjcfError> {
    w.write_event(Event::Text(BytesText::from_escaped(format!("\n{text}  "))))
        .map_err(|e| MjcfError::Template(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::phenotype::{Joint, Module};

    /// Two 8 cm cubes along x with a 1 cm gap, hinged about y.
    pub(crate) fn two_cubes() -> Phenotype {
        let h = Vector3::new(0.04, 0.04, 0.04);
        let cube = |node, parent, pos: Vector3<f64>, joint| Module {
            node,
            parent,
            children: vec![],
            position: pos,
            rotation: UnitQuaternion::identity(),
            half_size: h,
            mass: 1000.0 * 0.08f64.powi(3),
            joint,
            depth: parent.map_or(0, |_| 1),
            reflected: false,
        };
        let mut root = cube(0, None, Vector3::zeros(), None);
        root.children.push(1);
        let child = cube(1, Some(0), Vector3::new(0.09, 0.0, 0.0), Some(0));
        Phenotype {
            modules: vec![root, child],
            joints: vec![Joint {
                parent: 0,
                child: 1,
                anchor: Vector3::new(0.045, 0.0, 0.0),
                axis: Vector3::y(),
                range: 1.0,
            }],
            pruned_overlap: 0,
            pruned_max_modules: 0,
        }
    }

    #[test]
    fn emits_bodies_joint_motor_and_sensors() {
        let xml = to_mjcf(&two_cubes(), &PhysicsConfig::default(), "pair").unwrap();
        assert!(xml.contains("<mujoco model=\"pair\">"), "{xml}");
        assert!(xml.contains("<freejoint name=\"root\"/>"));
        assert!(xml.contains(
            "<joint name=\"m1_hinge\" type=\"hinge\" pos=\"-0.045 0 0\" axis=\"0 1 0\" limited=\"true\" range=\"-1 1\"/>"
        ), "{xml}");
        assert!(xml.contains("<motor name=\"m1_motor\" joint=\"m1_hinge\"/>"));
        assert!(
            xml.contains("<body name=\"m0\" pos=\"0 0 0.05\">"),
            "lifted to 1 cm clearance: {xml}"
        );
        assert!(xml.contains("filterparent=\"disable\""));
        assert_eq!(xml.matches("<touch ").count(), 2);
    }

    #[test]
    fn physics_config_reaches_the_xml() {
        let ph = PhysicsConfig {
            timestep: 0.001,
            torque_limit: 2.5,
            friction: 0.8,
            ..Default::default()
        };
        let xml = to_mjcf(&two_cubes(), &ph, "pair").unwrap();
        assert!(xml.contains("timestep=\"0.001\""));
        assert!(xml.contains("ctrlrange=\"-2.5 2.5\""));
        assert!(xml.contains("friction=\"0.8 0.005 0.0001\""));
    }

    #[test]
    fn stick_friction_reaches_the_xml_and_soft_adds_nothing() {
        let soft = to_mjcf(&two_cubes(), &PhysicsConfig::default(), "pair").unwrap();
        for a in ["cone", "solreffriction", "noslip"] {
            assert!(!soft.contains(a), "{a} in {soft}");
        }
        let ph = PhysicsConfig {
            friction_model: crate::physics::FrictionModel::Stick,
            timestep: 0.001,
            ..Default::default()
        };
        let xml = to_mjcf(&two_cubes(), &ph, "pair").unwrap();
        assert!(
            xml.contains("cone=\"elliptic\" noslip_iterations=\"10\""),
            "{xml}"
        );
        assert!(
            xml.contains("frictionloss=\"0.2\" armature=\"0\" solreffriction=\"0.002 1\""),
            "{xml}"
        );
    }

    #[test]
    fn stiff_contacts_reach_every_geom_and_soft_adds_nothing() {
        let soft = to_mjcf(&two_cubes(), &PhysicsConfig::default(), "pair").unwrap();
        assert!(!soft.contains("solref"), "{soft}");
        let ph = PhysicsConfig {
            contacts: crate::physics::ContactModel::Stiff,
            timestep: 0.0005,
            ..Default::default()
        };
        let xml = to_mjcf(&two_cubes(), &ph, "pair").unwrap();
        // On the default class, which the floor and every module take.
        assert!(
            xml.contains("condim=\"3\" material=\"module\" solref=\"0.002 1\""),
            "{xml}"
        );
        assert_eq!(xml.matches("solref=").count(), 1, "{xml}");
    }

    #[test]
    fn numbers_are_compact() {
        assert_eq!(num(0.09), "0.09");
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(1.0), "1");
        assert_eq!(num(1000.0), "1000");
        assert_eq!(num(2.5e-7), "2.5e-7");
        assert_eq!(num(3e17), "3e17");
    }

    #[test]
    fn numbers_read_back_exactly() {
        let hard = [
            0.09000000000000001,
            -std::f64::consts::FRAC_PI_2,
            0.1 + 0.2,
            1.0 / 3.0,
            f64::MIN_POSITIVE,
            5e-324,
            1e-5,
            1e16 - 2.0,
            1e16,
            f64::MAX,
            -1234.5678e-9,
        ];
        for x in hard {
            let s = num(x);
            assert_eq!(
                s.parse::<f64>().unwrap().to_bits(),
                x.to_bits(),
                "{x:e} → {s}"
            );
        }
    }
}
