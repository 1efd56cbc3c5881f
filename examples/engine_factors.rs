//! Which modelling difference moves Rapier's results away from MuJoCo's? Evaluates the
//! intact run of some robots under one change at a time — to both engines (physics
//! config, the timestep included), or to one engine's own contact/solver model — and
//! prints how each engine's distances move (docs/notes/crossval.md). With `--failures` every
//! robot gets the config's whole protocol and each row adds the rank agreement of the
//! worst failure progress; `--only TEXT[,TEXT…]` keeps the rows whose name contains one
//! of the TEXTs (the baseline always runs); `--dump FILE` writes every row's per-robot
//! (dis, worst failure progress) in both engines as JSON, for comparisons between rows
//! (e.g. one step against a finer one).
//!
//! cargo run --release --example engine_factors -- ROBOTS.json [CONFIG.toml] [MAX_ROBOTS]
//!     [--failures] [--only TEXT[,TEXT…]] [--dump FILE]

// Tables of (label, change) pairs read best inline.
#![allow(clippy::type_complexity)]

mod common;

#[path = "common/edited_mujoco.rs"]
mod edited_mujoco;
use edited_mujoco::Edited;
use modevo::crossval::EngineResult;
use modevo::crossval::{median, spearman};
use modevo::eval::{evaluate, Protocol, Robot};
use modevo::physics::{ContactModel, FrictionModel, PhysicsConfig};
use modevo::sim::mujoco::MujocoBackend;
use modevo::sim::rapier::{RapierBackend, RapierSettings};
use modevo::sim::Backend;

/// A named change of the physics config (both engines), of Rapier's settings, of the
/// MJCF MuJoCo gets, or of all three.
type PhysicsChange = (&'static str, fn(&mut PhysicsConfig));
type RapierChange = (&'static str, fn(&mut RapierSettings));
type MjcfChange = (&'static str, fn(String) -> String);
type CombinedChange = (
    &'static str,
    fn(&mut PhysicsConfig),
    fn(String) -> String,
    fn(&mut RapierSettings),
);

/// Each robot's (dis, worst failure progress) in one engine.
fn results<B: Backend>(b: &B, robots: &[Robot], p: &Protocol) -> Vec<(f64, f64)> {
    evaluate(b, robots, p)
        .iter()
        .map(|e| {
            let r = EngineResult::of(e, p.eval.aggregate);
            (r.dis, r.worst_progress)
        })
        .collect()
}

fn rho(a: &[(f64, f64)], b: &[(f64, f64)], pick: fn(&(f64, f64)) -> f64) -> f64 {
    let (x, y): (Vec<f64>, Vec<f64>) = (a.iter().map(pick).collect(), b.iter().map(pick).collect());
    spearman(&x, &y).unwrap_or(f64::NAN)
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let failures = take_flag(&mut args, "--failures");
    let only = take_value(&mut args, "--only");
    let dump = take_value(&mut args, "--dump");
    let Some(robots_path) = args.first() else {
        eprintln!("usage: engine_factors ROBOTS.json [CONFIG.toml] [MAX_ROBOTS] [--failures] [--only TEXT[,TEXT…]] [--dump FILE]");
        std::process::exit(2);
    };
    let config = common::config(args.get(1));
    let max: usize = args
        .get(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(usize::MAX);
    let robots = common::robots(robots_path, &config, max, false);
    let mut base = config.protocol();
    if !failures {
        base.eval.failure_modes.clear(); // intact runs only
    }
    let wanted = |name: &str| {
        only.as_deref()
            .is_none_or(|o| o.split(',').any(|part| name.contains(part)))
    };
    let default = RapierBackend::default();
    let with = |f: fn(&mut RapierSettings)| {
        let mut b = RapierBackend::default();
        f(&mut b.settings);
        b
    };
    let mj0 = results(&MujocoBackend, &robots, &base);
    let ra0 = results(&default, &robots, &base);
    let dis = |r: &(f64, f64)| r.0;
    let worst = |r: &(f64, f64)| r.1;
    let dumped = std::cell::RefCell::new(Vec::new());
    let row = |name: &str, mj: &[(f64, f64)], ra: &[(f64, f64)]| {
        dumped
            .borrow_mut()
            .push(serde_json::json!({"name": name, "mujoco": mj, "rapier": ra}));
        let ratio: Vec<f64> = mj.iter().zip(ra).map(|(a, b)| b.0 / a.0).collect();
        let d = |r: &[(f64, f64)]| median(&r.iter().map(dis).collect::<Vec<_>>());
        let mut line = format!(
            "{name:<46} median dis MuJoCo {:.3} Rapier {:.3} | median Rapier/MuJoCo {:.2} | ρ(MuJoCo, base MuJoCo) {:.2} ρ(Rapier, base Rapier) {:.2} ρ(MuJoCo, Rapier) {:.2}",
            d(mj).unwrap_or(f64::NAN),
            d(ra).unwrap_or(f64::NAN),
            median(&ratio).unwrap_or(f64::NAN),
            rho(mj, &mj0, dis),
            rho(ra, &ra0, dis),
            rho(mj, ra, dis),
        );
        if failures {
            line += &format!(
                " | worst progress: ρ(MuJoCo, base) {:.2} ρ(Rapier, base) {:.2} ρ(MuJoCo, Rapier) {:.2}",
                rho(mj, &mj0, worst),
                rho(ra, &ra0, worst),
                rho(mj, ra, worst),
            );
        }
        println!("{line}");
    };
    println!(
        "{} robots, {} of {} s",
        robots.len(),
        if failures {
            "intact and failure runs"
        } else {
            "intact runs"
        },
        base.eval.duration
    );
    row("baseline", &mj0, &ra0);
    // Changes to both engines through the physics config. A finer timestep leaves the
    // controller alone (it ticks at `control.rate`, whatever the step): if both engines
    // discretise the same physics, their results converge as the step shrinks.
    let both: [PhysicsChange; 8] = [
        ("both: no joint dry friction", |p| p.joint_friction = 0.0),
        ("both: no joint damping", |p| p.joint_damping = 0.0),
        ("both: surface friction 1.0", |p| p.friction = 1.0),
        ("both: timestep 1 ms (default 2 ms)", |p| p.timestep = 0.001),
        ("both: timestep 0.5 ms", |p| p.timestep = 0.0005),
        ("both: stiff contacts, 2 ms", |p| {
            p.contacts = ContactModel::Stiff
        }),
        ("both: stiff contacts, 1 ms", |p| {
            p.contacts = ContactModel::Stiff;
            p.timestep = 0.001
        }),
        ("both: stiff contacts, 0.5 ms", |p| {
            p.contacts = ContactModel::Stiff;
            p.timestep = 0.0005
        }),
    ];
    for (name, f) in both.into_iter().filter(|(n, _)| wanted(n)) {
        let mut p = base.clone();
        f(&mut p.physics);
        row(
            name,
            &results(&MujocoBackend, &robots, &p),
            &results(&default, &robots, &p),
        );
    }
    // One engine's own contact and solver model.
    let rapier: [RapierChange; 5] = [
        ("rapier: Coulomb model (multibody: no-op)", |s| {
            s.coulomb_friction = true
        }),
        ("rapier: floor contacts 15 Hz (softer)", |s| {
            s.floor_contact_hz = 15.0
        }),
        ("rapier: contact recycling on", |s| {
            s.contact_recycling = true
        }),
        ("rapier: 8 solver iterations", |s| s.solver_iterations = 8),
        ("rapier: 16 solver iterations", |s| s.solver_iterations = 16),
    ];
    for (name, f) in rapier.into_iter().filter(|(n, _)| wanted(n)) {
        row(name, &mj0, &results(&with(f), &robots, &base));
    }
    let mujoco: [MjcfChange; 9] = [
        // "stick" already uses the elliptic cone: then the change is back to pyramidal.
        ("mujoco: the other friction cone", |x| {
            if x.contains("cone=\"elliptic\"") {
                x.replace("cone=\"elliptic\"", "cone=\"pyramidal\"")
            } else {
                x.replace("<option ", "<option cone=\"elliptic\" ")
            }
        }),
        ("mujoco: stiffer contacts (solref 0.005)", |x| {
            x.replace("condim=\"3\"", "condim=\"3\" solref=\"0.005 1\"")
        }),
        ("mujoco: torsional friction (condim 4)", |x| {
            x.replace("condim=\"3\"", "condim=\"4\"")
        }),
        // MuJoCo's joint limits are soft by default (solreflimit 0.02 s, like its floor):
        // a hinge driven into its stop goes past it (docs/decisions.md, "Joint limits that
        // hold"; `[physics] joint_limits = "stiff"` is the first row). At 2 ms steps.
        ("mujoco: stiff joint limits (solreflimit 4 dt)", |x| {
            x.replace("<joint type=", "<joint solreflimit=\"0.008 1\" type=")
        }),
        ("mujoco: stiff joint limits (solreflimit 2 dt)", |x| {
            x.replace("<joint type=", "<joint solreflimit=\"0.004 1\" type=")
        }),
        // MuJoCo 2.2's Euler step solves the constraints (contacts, dry friction, noslip)
        // with M, then the velocities with M + h·diag(joint damping): the constraint
        // forces no longer hold what they were solved for. RK4 has no implicit damping.
        ("mujoco: RK4 integrator (no implicit damping)", |x| {
            x.replace("integrator=\"Euler\"", "integrator=\"RK4\"")
        }),
        // The same damping made explicit: on a fixed tendon per hinge (2.2's Euler treats
        // only joint damping implicitly), so the constraint solver sees it.
        ("mujoco: explicit hinge damping (tendons)", explicit_damping),
        // friction_model = "stick" holds the hinges' dry friction with a time constant of
        // 2 timesteps (the stiffest MuJoCo integrates) and noslip; stiff contacts and
        // limits use 4, since a contact at 2 chatters.
        ("mujoco: hinge dry friction at 4 dt (solreffriction)", |x| {
            x.replace("solreffriction=\"0.004 1\"", "solreffriction=\"0.008 1\"")
        }),
        ("mujoco: no noslip", |x| {
            x.replace("noslip_iterations=\"10\"", "noslip_iterations=\"0\"")
        }),
    ];
    for (name, f) in mujoco.into_iter().filter(|(n, _)| wanted(n)) {
        row(name, &results(&Edited(f), &robots, &base), &ra0);
    }
    // Changes to both engines at once: physics, MuJoCo's MJCF and Rapier's settings
    // (stiffer contacts in both are the `contacts = "stiff"` rows above).
    let combined: [CombinedChange; 5] = [
        // Both floors about as compliant: ~1 mm of sink when a module lands from 1 cm
        // (`friction_models --sink`: MuJoCo solref 0.005 0.83 mm, Rapier 15 Hz 1.09 mm).
        (
            "both: ~1 mm landing sink (solref 0.005, 15 Hz)",
            |_| {},
            |x| x.replace("condim=\"3\"", "condim=\"3\" solref=\"0.005 1\""),
            |s| s.floor_contact_hz = 15.0,
        ),
        // `contacts = "stiff"` and `friction_model = "stick"` scale their stiffness with
        // the step, so the "timestep" rows change the model as well as its
        // discretisation. These hold the model at what it is at 2 ms (MuJoCo solref
        // 0.008 s, solreffriction 0.004 s; Rapier's default contact frequencies) and
        // only refine the step: a convergence test of the model the results come from.
        // At 2 ms the row is the baseline exactly (the same MJCF, the same settings).
        (
            "both: the 2 ms model at 2 ms",
            |p| hold_2ms_model(p, 0.002),
            held_2ms_mjcf,
            |_| {},
        ),
        (
            "both: the 2 ms model at 1 ms",
            |p| hold_2ms_model(p, 0.001),
            held_2ms_mjcf,
            |_| {},
        ),
        (
            "both: the 2 ms model at 0.5 ms",
            |p| hold_2ms_model(p, 0.0005),
            held_2ms_mjcf,
            |_| {},
        ),
        (
            "both: the 2 ms model at 0.25 ms",
            |p| hold_2ms_model(p, 0.00025),
            held_2ms_mjcf,
            |_| {},
        ),
    ];
    for (name, physics, mjcf, rapier) in combined.into_iter().filter(|(n, ..)| wanted(n)) {
        let mut p = base.clone();
        physics(&mut p.physics);
        row(
            name,
            &results(&Edited(mjcf), &robots, &p),
            &results(&with(rapier), &robots, &p),
        );
    }
    if let Some(path) = dump {
        let json = serde_json::to_string_pretty(&dumped.into_inner()).expect("JSON");
        common::or_exit(std::fs::write(&path, json).map_err(|e| format!("{path}: {e}")));
    }
}

/// The physics side of the "2 ms model" rows: a finer step, and Rapier's contacts at its
/// default frequencies (what `contacts = "stiff"` gives at 2 ms); MuJoCo's contact
/// stiffness comes back in `held_2ms_mjcf`.
fn hold_2ms_model(p: &mut PhysicsConfig, timestep: f64) {
    assert_eq!(
        p.contacts,
        ContactModel::Stiff,
        "the 2 ms model rows need contacts = \"stiff\""
    );
    p.contacts = ContactModel::Soft;
    p.timestep = timestep;
}

/// MuJoCo's side of the "2 ms model" rows: the contact and joint-friction time constants
/// that `contacts = "stiff"` and `friction_model = "stick"` give at 2 ms.
fn held_2ms_mjcf(xml: String) -> String {
    let held = 0.002;
    let xml = xml.replacen(
        "condim=\"3\" material=\"module\"",
        &format!(
            "condim=\"3\" material=\"module\" solref=\"{} 1\"",
            ContactModel::Stiff.mujoco_solref(held).unwrap()
        ),
        1,
    );
    // Without "stick" there is no solreffriction to hold, and `set_attr` leaves it so.
    let tc = FrictionModel::Stick.joint_solreffriction(held).unwrap();
    set_attr(&xml, "solreffriction", &format!("{tc} 1"))
}

/// `xml` with the value of the first `name="…"` attribute replaced by `value`.
fn set_attr(xml: &str, name: &str, value: &str) -> String {
    let key = format!(" {name}=\"");
    let Some(at) = xml.find(&key) else {
        return xml.to_string();
    };
    let start = at + key.len();
    let end = start + xml[start..].find('"').expect("closing quote");
    format!("{}{value}{}", &xml[..start], &xml[end..])
}

/// Moves every hinge's viscous damping from the joint default onto a fixed tendon of that
/// hinge alone (same −c·ω), which MuJoCo 2.2's Euler integrates explicitly.
fn explicit_damping(xml: String) -> String {
    let key = " damping=\"";
    let Some(at) = xml.find("<joint type=\"hinge\"") else {
        return xml;
    };
    let start = at + xml[at..].find(key).expect("a joint default damping") + key.len();
    let end = start + xml[start..].find('"').expect("closing quote");
    let c = xml[start..end].to_string();
    let out = format!("{}0{}", &xml[..start], &xml[end..]);
    let hinges: Vec<String> = out
        .match_indices("<joint name=\"")
        .map(|(i, m)| {
            let rest = &out[i + m.len()..];
            rest[..rest.find('"').unwrap()].to_string()
        })
        .collect();
    let mut tendons = String::from("  <tendon>\n");
    for h in &hinges {
        tendons += &format!(
            "    <fixed name=\"{h}_damping\" damping=\"{c}\"><joint joint=\"{h}\" coef=\"1\"/></fixed>\n"
        );
    }
    tendons += "  </tendon>\n  <actuator>";
    out.replacen("<actuator>", &tendons, 1)
}

/// Removes `flag` from `args`; whether it was there.
fn take_flag(args: &mut Vec<String>, flag: &str) -> bool {
    let before = args.len();
    args.retain(|a| a != flag);
    args.len() != before
}

/// Removes `flag VALUE` from `args`; the value, if given.
fn take_value(args: &mut Vec<String>, flag: &str) -> Option<String> {
    let i = args.iter().position(|a| a == flag)?;
    let value = args.get(i + 1).cloned();
    args.drain(i..(i + 2).min(args.len()));
    value
}
