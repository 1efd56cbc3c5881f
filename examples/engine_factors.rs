//! Which modelling difference moves Rapier's results away from MuJoCo's? Evaluates the
//! intact run of some robots under one change at a time — to both engines (physics
//! config), or to one engine's own contact/solver model — and prints how each engine's
//! distances move (docs/crossval.md).
//!
//! cargo run --release --example engine_factors -- ROBOTS.json [CONFIG.toml] [MAX_ROBOTS]

// Tables of (label, change) pairs read best inline.
#![allow(clippy::type_complexity)]

use modevo::config::Config;
use modevo::crossval::{median, spearman};
use modevo::eval::{evaluate, Protocol, Robot};
use modevo::genome::Genome;
use modevo::mjcf;
use modevo::phenotype::Phenotype;
use modevo::physics::PhysicsConfig;
use modevo::sim::mujoco::{MujocoBackend, MujocoWorld};
use modevo::sim::rapier::{RapierBackend, RapierSettings};
use modevo::sim::{Backend, SimError};

/// A named change of the physics config (both engines), of Rapier's settings, or of the
/// MJCF MuJoCo gets.
type PhysicsChange = (&'static str, fn(&mut PhysicsConfig));
type RapierChange = (&'static str, fn(&mut RapierSettings));
type MjcfChange = (&'static str, fn(String) -> String);

/// MuJoCo with an edit of the emitted MJCF (e.g. another contact model).
struct EditedMujoco(fn(String) -> String);

impl Backend for EditedMujoco {
    type World = MujocoWorld;
    fn name(&self) -> &'static str {
        "mujoco"
    }
    fn build(&self, body: &Phenotype, physics: &PhysicsConfig) -> Result<MujocoWorld, SimError> {
        let xml = (self.0)(mjcf::to_mjcf(body, physics, "robot")?);
        MujocoWorld::from_mjcf(&xml, "robot", body.modules.len())
    }
}

fn dis<B: Backend>(b: &B, robots: &[Robot], p: &Protocol) -> Vec<f64> {
    evaluate(b, robots, p).iter().map(|e| e.dis).collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let text = std::fs::read_to_string(&args[1]).expect("a JSON list of {genome, …}");
    let list: Vec<serde_json::Value> = serde_json::from_str(&text).expect("a JSON list");
    let config = args
        .get(2)
        .map(|c| Config::load(std::path::Path::new(c)).expect("config"))
        .unwrap_or_default();
    let max: usize = args
        .get(3)
        .and_then(|s| s.parse().ok())
        .unwrap_or(usize::MAX);
    let robots: Vec<Robot> = list
        .iter()
        .take(max)
        .map(|v| {
            let genome = Genome::from_json_str(&v["genome"].to_string()).expect("genome");
            Robot::develop(&genome, &config.develop())
        })
        .collect();
    let mut base = config.protocol();
    base.eval.failure_modes.clear(); // intact runs only
    let default = RapierBackend::default();
    let with = |f: fn(&mut RapierSettings)| {
        let mut b = RapierBackend::default();
        f(&mut b.settings);
        b
    };
    let mj0 = dis(&MujocoBackend, &robots, &base);
    let ra0 = dis(&default, &robots, &base);
    let row = |name: &str, mj: &[f64], ra: &[f64]| {
        let ratio: Vec<f64> = mj.iter().zip(ra).map(|(a, b)| b / a).collect();
        println!(
            "{name:<38} median dis MuJoCo {:.3} Rapier {:.3} | median Rapier/MuJoCo {:.2} | ρ(MuJoCo, base MuJoCo) {:.2} ρ(Rapier, base Rapier) {:.2} ρ(MuJoCo, Rapier) {:.2}",
            median(mj).unwrap_or(f64::NAN),
            median(ra).unwrap_or(f64::NAN),
            median(&ratio).unwrap_or(f64::NAN),
            spearman(mj, &mj0).unwrap_or(f64::NAN),
            spearman(ra, &ra0).unwrap_or(f64::NAN),
            spearman(mj, ra).unwrap_or(f64::NAN),
        );
    };
    println!(
        "{} robots, intact runs of {} s",
        robots.len(),
        base.eval.duration
    );
    row("baseline", &mj0, &ra0);
    // Changes to both engines through the physics config.
    let both: [PhysicsChange; 3] = [
        ("both: no joint dry friction", |p| p.joint_friction = 0.0),
        ("both: no joint damping", |p| p.joint_damping = 0.0),
        ("both: surface friction 1.0", |p| p.friction = 1.0),
    ];
    for (name, f) in both {
        let mut p = base.clone();
        f(&mut p.physics);
        row(
            name,
            &dis(&MujocoBackend, &robots, &p),
            &dis(&default, &robots, &p),
        );
    }
    // One engine's own contact and solver model.
    let rapier: [RapierChange; 4] = [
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
    ];
    for (name, f) in rapier {
        row(name, &mj0, &dis(&with(f), &robots, &base));
    }
    let mujoco: [MjcfChange; 3] = [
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
    ];
    for (name, f) in mujoco {
        row(name, &dis(&EditedMujoco(f), &robots, &base), &ra0);
    }
    // Both floors about as compliant: ~1 mm of sink when a module lands from 1 cm
    // (`friction_models --sink`: MuJoCo solref 0.005 0.83 mm, Rapier 15 Hz 1.09 mm).
    let stiffer: fn(String) -> String =
        |x| x.replace("condim=\"3\"", "condim=\"3\" solref=\"0.005 1\"");
    row(
        "both: ~1 mm landing sink (solref 0.005, 15 Hz)",
        &dis(&EditedMujoco(stiffer), &robots, &base),
        &dis(&with(|s| s.floor_contact_hz = 15.0), &robots, &base),
    );
}
