//! Which MuJoCo mechanism makes dry friction stick? Measures candidate MJCF edits against
//! analytic physics (not against Rapier): a hinge under half its dry friction (creep), a
//! hinge above it (steady speed (τ − τ_f)/c), a spinning hinge braking under dry friction
//! and damping (stopping time), a box on a 20° slope (μ = 0.5 > tan 20°: should stay) and
//! on a 30° slope (should slide at g(sin θ − μ cos θ)); then the cost per step of each
//! candidate on robots, interleaved (docs/notes/physics_models.md, "Dry friction that
//! sticks").
//!
//! cargo run --release --example friction_models -- [ROBOT_GENOME.json ...] [--rounds N]
//! cargo run --release --example friction_models -- --crossval ROBOTS.json [CONFIG.toml]
//! cargo run --release --example friction_models -- --sink   (the floor's compliance, both engines)
//!
//! The 20-module robots of docs/notes/physics_models.md are `modevo random --seed 3 --count 40`'s
//! genome_009 and genome_015. Costs: the 5-module snake of benches/models stepped 20 000
//! times with no control, and 5 s intact runs of each robot (settle included), soft and
//! candidate alternating; the machine may be shared, so only ratios of neighbours count.

// Tables of (label, change) pairs read best inline.
#![allow(clippy::type_complexity)]

mod common;

#[path = "common/edited_mujoco.rs"]
mod edited_mujoco;
use edited_mujoco::Edited;
use modevo::eval::{evaluate, Protocol, Robot};
use modevo::genome::Genome;
use modevo::mjcf;
use modevo::mujoco::{Data, Model};
use modevo::phenotype::{develop, DevelopConfig, Joint, Module, Phenotype};
use modevo::physics::PhysicsConfig;
use modevo::sim::mujoco::{MujocoBackend, MujocoWorld};
use modevo::sim::{Backend, World};
use nalgebra::{UnitQuaternion, Vector3};
use std::sync::Arc;
use std::time::Instant;

const H: f64 = 0.04;
const GAP: f64 = 0.01;

type Edit = Box<dyn Fn(String) -> String + Send + Sync>;

fn cube(i: usize, n: usize, pos: Vector3<f64>) -> Module {
    Module {
        node: i,
        parent: i.checked_sub(1),
        children: if i + 1 < n { vec![i + 1] } else { vec![] },
        position: pos,
        rotation: UnitQuaternion::identity(),
        half_size: Vector3::new(H, H, H),
        mass: 1000.0 * (2.0 * H).powi(3),
        joint: i.checked_sub(1),
        depth: i,
        reflected: false,
    }
}

/// The hanging pair of tests/physics.rs: cube 1 below cube 0, hinge about y.
fn hanging_pair() -> Phenotype {
    Phenotype {
        modules: vec![
            cube(0, 2, Vector3::zeros()),
            cube(1, 2, Vector3::new(0.0, 0.0, -(2.0 * H + GAP))),
        ],
        joints: vec![Joint {
            parent: 0,
            child: 1,
            anchor: Vector3::new(0.0, 0.0, -(H + GAP / 2.0)),
            axis: Vector3::y(),
            range: std::f64::consts::FRAC_PI_2,
        }],
        pruned_overlap: 0,
        pruned_max_modules: 0,
    }
}

fn pivot_inertia() -> f64 {
    let m = 1000.0 * (2.0 * H).powi(3);
    let d = H + GAP / 2.0;
    m * (2.0 * H).powi(2) / 6.0 + m * d * d
}

fn rig(edit: &dyn Fn(String) -> String, physics: &PhysicsConfig) -> MujocoWorld {
    let xml = mjcf::to_mjcf(&hanging_pair(), physics, "rig").unwrap();
    let xml = edit(xml.replace("<freejoint name=\"root\"/>", ""));
    let mut w = MujocoWorld::from_mjcf(&xml, "rig", 2).unwrap();
    w.reset();
    w
}

fn run_torque(w: &mut MujocoWorld, torque: f64, seconds: f64) {
    let t = vec![torque; w.joints()];
    for _ in 0..(seconds / w.timestep()).round() as usize {
        w.set_torques(&t);
        w.step().unwrap();
    }
}

fn no_gravity(damping: f64) -> PhysicsConfig {
    PhysicsConfig {
        gravity: 0.0,
        joint_damping: damping,
        ..PhysicsConfig::default()
    }
}

/// Angle after 1 s under 0.1 N·m (half the 0.2 N·m dry friction).
fn creep(edit: &dyn Fn(String) -> String, damping: f64) -> f64 {
    let mut w = rig(edit, &no_gravity(damping));
    run_torque(&mut w, 0.1, 1.0);
    w.data().qpos()[0]
}

/// Steady hinge speed under 0.3 N·m with damping 0.1 vs (τ − τ_f)/c = 1 rad/s, after
/// 0.15 s (9.5 time constants I/c; the hinge has turned 0.13 rad, before the cubes touch
/// at ~0.25 rad): relative error.
fn steady_speed(edit: &dyn Fn(String) -> String) -> f64 {
    let mut w = rig(edit, &no_gravity(0.1));
    run_torque(&mut w, 0.3, 0.15);
    let v = w.data().qvel()[0];
    (v - 1.0) / 1.0
}

/// A hinge spun at 5 rad/s with no torque: stopping time vs the analytic
/// (I/c) ln(1 + c ω0 / τ_f) (relative error), and the speed left after twice that time.
fn braking(edit: &dyn Fn(String) -> String) -> (f64, f64) {
    let mut w = rig(edit, &no_gravity(0.02));
    w.data_mut().qvel_mut()[0] = 5.0;
    let (i, c, tf) = (pivot_inertia(), 0.02, 0.2);
    let expected = i / c * (1.0 + c * 5.0 / tf).ln();
    let dt = w.timestep();
    let mut stop = f64::NAN;
    let mut left = f64::NAN;
    let n = (10.0 * expected / dt).round() as usize;
    for k in 1..=n {
        run_torque(&mut w, 0.0, dt);
        if k == (2.0 * expected / dt).round() as usize {
            left = w.data().qvel()[0];
        }
        if stop.is_nan() && w.data().qvel()[0] <= 1e-3 {
            stop = k as f64 * dt;
        }
    }
    ((stop - expected) / expected, left)
}

/// One cube, no joint.
fn lone_cube() -> Phenotype {
    let mut m = cube(0, 1, Vector3::zeros());
    m.joint = None;
    Phenotype {
        modules: vec![m],
        joints: vec![],
        pruned_overlap: 0,
        pruned_max_modules: 0,
    }
}

/// A lone cube settled on the floor, then gravity tilted by `deg` about y (the floor
/// becomes a slope). Returns (x after 0.5 s, x after 5.5 s, acceleration along −x over
/// 0.2–0.7 s), x along the slope's downhill direction.
fn slope(edit: &dyn Fn(String) -> String, deg: f64) -> (f64, f64, f64) {
    slope_az(edit, deg, 0.0)
}

/// As `slope`, downhill at `az` degrees from +x about z; distances along downhill.
fn slope_az(edit: &dyn Fn(String) -> String, deg: f64, az: f64) -> (f64, f64, f64) {
    let body = lone_cube();
    let physics = PhysicsConfig::default();
    let flat = edit(mjcf::to_mjcf(&body, &physics, "box").unwrap());
    let t = deg.to_radians();
    let g = physics.gravity;
    let tilted = flat.replacen(
        "gravity=\"0 0 -9.81\"",
        &format!(
            "gravity=\"{} {} {}\"",
            g * t.sin() * az.to_radians().cos(),
            g * t.sin() * az.to_radians().sin(),
            -g * t.cos()
        ),
        1,
    );
    assert_ne!(flat, tilted);
    let mut w = MujocoWorld::from_mjcf(&flat, "box", 1).unwrap();
    w.reset();
    run_torque(&mut w, 0.0, 0.5);
    let snap = w.snapshot().unwrap();
    let mut s = MujocoWorld::from_mjcf(&tilted, "box", 1).unwrap();
    s.transfer_from(&snap).unwrap();
    let (ca, sa) = (az.to_radians().cos(), az.to_radians().sin());
    let along = |c: [f64; 3]| c[0] * ca + c[1] * sa;
    let x0 = along(s.com());
    let mut xs = vec![0.0];
    let dt = s.timestep();
    for _ in 0..(5.0 / dt).round() as usize {
        run_torque(&mut s, 0.0, dt);
        xs.push(along(s.com()) - x0);
    }
    // x = x(0.2) + v (t − 0.2) + a (t − 0.2)² / 2 through three points 0.2, 0.45, 0.7 s.
    let at = |t: f64| xs[(t / dt).round() as usize];
    let (a0, a1, a2) = (at(0.2), at(0.45), at(0.7));
    // Downhill is +x (gravity's x component is g sin θ).
    let h = 0.25;
    let acc = (a2 - 2.0 * a1 + a0) / (h * h);
    (at(0.5), *xs.last().unwrap(), acc)
}

/// A lone cube dropped from the config's drop height onto the floor: (deepest sink, sink
/// at rest after 2 s), in m below its nominal height H — the floor's compliance.
fn sink<B: Backend>(backend: &B) -> (f64, f64) {
    sink_with(backend, &PhysicsConfig::default())
}

fn sink_with<B: Backend>(backend: &B, physics: &PhysicsConfig) -> (f64, f64) {
    let mut w = backend.build(&lone_cube(), physics).unwrap();
    w.reset();
    let steps = (2.0 / w.timestep()).round() as usize;
    let mut lowest = f64::INFINITY;
    for _ in 0..steps {
        w.step().unwrap();
        lowest = lowest.min(w.com()[2]);
    }
    (H - lowest, H - w.com()[2])
}

/// `--sink`: the floor's compliance in each engine and the contact changes of
/// docs/notes/crossval.md ("The study"): how deep a module sinks into the floor.
fn sinks() {
    use modevo::sim::rapier::RapierBackend;
    let show = |name: &str, (peak, rest): (f64, f64)| {
        println!(
            "{name:<44} deepest {:>7.3} mm, at rest {:>7.3} mm",
            1e3 * peak,
            1e3 * rest
        )
    };
    show("MuJoCo default (solref 0.02 1)", sink(&MujocoBackend));
    for tc in ["0.01", "0.005", "0.004"] {
        let e =
            move |x: String| x.replace("condim=\"3\"", &format!("condim=\"3\" solref=\"{tc} 1\""));
        show(&format!("MuJoCo contacts solref {tc} 1"), sink(&Edited(&e)));
    }
    for hz in [60.0, 30.0, 15.0, 8.0] {
        let mut b = RapierBackend::default();
        b.settings.floor_contact_hz = hz;
        show(&format!("Rapier floor contacts {hz} Hz (ζ = 10)"), sink(&b));
    }
    // `[physics] contacts = "stiff"`: each engine as stiff as its step allows.
    for dt in [0.002, 0.001, 0.0005] {
        let p = PhysicsConfig {
            contacts: modevo::physics::ContactModel::Stiff,
            timestep: dt,
            ..PhysicsConfig::default()
        };
        let ms = 1e3 * dt;
        show(
            &format!("MuJoCo stiff contacts, {ms} ms"),
            sink_with(&MujocoBackend, &p),
        );
        show(
            &format!("Rapier stiff contacts, {ms} ms"),
            sink_with(&RapierBackend::default(), &p),
        );
    }
}

/// A straight chain of `n` cubes along x (hinges about z, so it lies flat), settled, then
/// on a slope of `deg` towards azimuth `az`: slide of the centre of mass in 5 s (m).
fn chain_slope(edit: &dyn Fn(String) -> String, n: usize, deg: f64, az: f64) -> f64 {
    let modules = (0..n)
        .map(|i| cube(i, n, Vector3::new(i as f64 * (2.0 * H + GAP), 0.0, 0.0)))
        .collect();
    let joints = (1..n)
        .map(|i| Joint {
            parent: i - 1,
            child: i,
            anchor: Vector3::new(i as f64 * (2.0 * H + GAP) - H - GAP / 2.0, 0.0, 0.0),
            axis: Vector3::z(),
            range: std::f64::consts::FRAC_PI_2,
        })
        .collect();
    let body = Phenotype {
        modules,
        joints,
        pruned_overlap: 0,
        pruned_max_modules: 0,
    };
    let physics = PhysicsConfig::default();
    let flat = edit(mjcf::to_mjcf(&body, &physics, "chain").unwrap());
    let (t, a) = (deg.to_radians(), az.to_radians());
    let g = physics.gravity;
    let tilted = flat.replacen(
        "gravity=\"0 0 -9.81\"",
        &format!(
            "gravity=\"{} {} {}\"",
            g * t.sin() * a.cos(),
            g * t.sin() * a.sin(),
            -g * t.cos()
        ),
        1,
    );
    let mut w = MujocoWorld::from_mjcf(&flat, "chain", n).unwrap();
    w.reset();
    run_torque(&mut w, 0.0, 0.5);
    let mut s = MujocoWorld::from_mjcf(&tilted, "chain", n).unwrap();
    s.transfer_from(&w.snapshot().unwrap()).unwrap();
    let c0 = s.com();
    run_torque(&mut s, 0.0, 5.0);
    let c = s.com();
    ((c[0] - c0[0]).powi(2) + (c[1] - c0[1]).powi(2)).sqrt()
}

fn snake5_xml() -> String {
    std::fs::read_to_string("benches/models/snake5.xml").expect("run from the repository root")
}

/// Steps an MJCF model for `steps` steps with zero control: wall time (s).
fn step_cost(xml: &str, steps: usize) -> f64 {
    let model = Arc::new(Model::from_xml_str(xml, "snake5").unwrap());
    let mut d = Data::new(model).unwrap();
    let t = Instant::now();
    for _ in 0..steps {
        d.step().unwrap();
    }
    t.elapsed().as_secs_f64()
}

fn median(v: &mut [f64]) -> f64 {
    modevo::stats::median(v)
}

/// `--crossval ROBOTS.json [CONFIG.toml]`: intact-run distances of a list of robots
/// ({genome, ...} objects, e.g. a final_population.json) in MuJoCo soft, MuJoCo stick and
/// Rapier, and the rank correlations between them (docs/notes/crossval.md).
fn crossval(path: &str, config: Option<&String>) {
    use modevo::crossval::{median, spearman};
    use modevo::physics::FrictionModel;
    use modevo::sim::rapier::RapierBackend;
    let config = common::config(config);
    let robots = common::robots(path, &config, usize::MAX, true);
    let mut soft = config.protocol();
    soft.eval.failure_modes.clear(); // intact runs only
    soft.physics.friction_model = FrictionModel::Soft;
    let mut stick = soft.clone();
    stick.physics.friction_model = FrictionModel::Stick;
    let dis = |e: Vec<modevo::eval::Evaluation>| e.iter().map(|e| e.dis).collect::<Vec<_>>();
    let ms = dis(evaluate(&MujocoBackend, &robots, &soft));
    let mk = dis(evaluate(&MujocoBackend, &robots, &stick));
    let ra = dis(evaluate(&RapierBackend::default(), &robots, &soft));
    let unstable = |v: &[f64]| v.iter().filter(|d| **d == 0.0).count();
    println!(
        "{} distinct robots, intact runs of {} s",
        robots.len(),
        soft.eval.duration
    );
    for (name, v) in [("MuJoCo soft", &ms), ("MuJoCo stick", &mk), ("Rapier", &ra)] {
        println!(
            "{name}: median dis {:.3} m, dis = 0 (jointless or invalid): {}",
            median(v).unwrap_or(f64::NAN),
            unstable(v)
        );
    }
    let r = |a: &[f64], b: &[f64]| spearman(a, b).unwrap_or(f64::NAN);
    println!(
        "ρ(soft, Rapier) {:.2}  ρ(stick, Rapier) {:.2}  ρ(soft, stick) {:.2}",
        r(&ms, &ra),
        r(&mk, &ra),
        r(&ms, &mk)
    );
    for (i, ((a, b), c)) in ms.iter().zip(&mk).zip(&ra).enumerate() {
        println!("robot {i}: dis soft {a:.3} stick {b:.3} rapier {c:.3}");
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--chain") {
        for it in [1, 3, 10, 30] {
            let attrs = format!("cone=\"elliptic\" noslip_iterations=\"{it}\"");
            let e = move |x: String| {
                x.replacen("<option ", &format!("<option {attrs} "), 1)
                    .replacen(
                        "<joint type=\"hinge\"",
                        "<joint type=\"hinge\" solreffriction=\"0.004 1\"",
                        1,
                    )
            };
            for n in [5, 20] {
                println!(
                    "noslip {it} + elliptic + solreffriction 2 dt: {n}-cube chain on 20°: slide in 5 s {:.3} mm along its length, {:.3} mm diagonally",
                    1e3 * chain_slope(&e, n, 20.0, 0.0),
                    1e3 * chain_slope(&e, n, 20.0, 45.0)
                );
            }
        }
        println!(
            "soft: 5-cube chain on 20°: {:.3} mm along, {:.3} mm diagonally",
            1e3 * chain_slope(&|x| x, 5, 20.0, 0.0),
            1e3 * chain_slope(&|x| x, 5, 20.0, 45.0)
        );
        return;
    }
    if args.iter().any(|a| a == "--sink") {
        sinks();
        return;
    }
    if let Some(i) = args.iter().position(|a| a == "--crossval") {
        crossval(&args[i + 1], args.get(i + 2));
        return;
    }
    let rounds = args
        .iter()
        .position(|a| a == "--rounds")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(5usize);
    let genomes: Vec<&String> = args
        .iter()
        .enumerate()
        .filter(|(i, a)| !a.starts_with("--") && (*i == 0 || args[i - 1] != "--rounds"))
        .map(|(_, a)| a)
        .collect();
    let opt = |attrs: &'static str| -> Edit {
        Box::new(move |x: String| x.replacen("<option ", &format!("<option {attrs} "), 1))
    };
    let joint = |attrs: &'static str| -> Edit {
        Box::new(move |x: String| {
            x.replacen(
                "<joint type=\"hinge\"",
                &format!("<joint type=\"hinge\" {attrs}"),
                1,
            )
        })
    };
    let both = |a: Edit, b: Edit| -> Edit { Box::new(move |x| b(a(x))) };
    let stiff = "solreffriction=\"0.004 1\"";
    let candidates: Vec<(&str, Edit)> = vec![
        (
            "soft (today: frictionloss, default solref)",
            Box::new(|x| x),
        ),
        ("noslip_iterations 1", opt("noslip_iterations=\"1\"")),
        ("noslip_iterations 10", opt("noslip_iterations=\"10\"")),
        ("noslip_iterations 30", opt("noslip_iterations=\"30\"")),
        ("joints solreffriction 0.004 1 (2 dt)", joint(stiff)),
        (
            "joints solreffriction 2 dt + solimpfriction 0.99 0.999",
            joint("solreffriction=\"0.004 1\" solimpfriction=\"0.99 0.999 0.001\""),
        ),
        (
            "joints solreffriction 2 dt + solimpfriction 0.9999 0.9999",
            joint("solreffriction=\"0.004 1\" solimpfriction=\"0.9999 0.9999 0.001\""),
        ),
        ("impratio 10", opt("impratio=\"10\"")),
        ("impratio 100", opt("impratio=\"100\"")),
        (
            "elliptic cone + impratio 10",
            opt("cone=\"elliptic\" impratio=\"10\""),
        ),
        (
            "contacts solref 0.004 1",
            Box::new(|x: String| x.replace("condim=\"3\"", "condim=\"3\" solref=\"0.004 1\"")),
        ),
        (
            "noslip 10 + impratio 10",
            opt("noslip_iterations=\"10\" impratio=\"10\""),
        ),
        (
            "noslip 10 + elliptic cone",
            opt("noslip_iterations=\"10\" cone=\"elliptic\""),
        ),
        (
            "noslip 10 + joints solreffriction 2 dt",
            both(opt("noslip_iterations=\"10\""), joint(stiff)),
        ),
        (
            "noslip 3 + elliptic + joints solreffriction 2 dt",
            both(
                opt("noslip_iterations=\"3\" cone=\"elliptic\""),
                joint(stiff),
            ),
        ),
        (
            "stick = noslip 10 + elliptic + joints solreffriction 2 dt",
            both(
                opt("noslip_iterations=\"10\" cone=\"elliptic\""),
                joint(stiff),
            ),
        ),
        (
            "impratio 100 + joints solreffriction 2 dt + solimpfriction 0.9999",
            both(
                opt("impratio=\"100\""),
                joint("solreffriction=\"0.004 1\" solimpfriction=\"0.9999 0.9999 0.001\""),
            ),
        ),
        (
            "elliptic + impratio 10 + joints solreffriction 2 dt + solimpfriction 0.9999",
            both(
                opt("cone=\"elliptic\" impratio=\"10\""),
                joint("solreffriction=\"0.004 1\" solimpfriction=\"0.9999 0.9999 0.001\""),
            ),
        ),
        (
            "elliptic + impratio 100 + joints solreffriction 2 dt + solimpfriction 0.9999",
            both(
                opt("cone=\"elliptic\" impratio=\"100\""),
                joint("solreffriction=\"0.004 1\" solimpfriction=\"0.9999 0.9999 0.001\""),
            ),
        ),
    ];
    let edit_of = |_name: &str, e: &Edit, x: String| -> String { e(x) };
    let slope_mu = 0.5;
    let g = 9.81;
    let expected_acc = g * (30f64.to_radians().sin() - slope_mu * 30f64.to_radians().cos());
    println!(
        "| candidate | 20° slope at 45° azimuth: slide in 5 s (mm) | 30° at 45°: acceleration error | creep 1 s, c = 0 (rad) | creep 1 s, c = 0.02 (rad) | steady speed (c = 0.1, τ = 0.3) vs (τ−τ_f)/c | stopping time vs analytic | speed left at 2× | 20° slide 0.5 s / 5 s after the tilt (mm) | 30° acceleration vs g(sin θ − μ cos θ) = {expected_acc:.3} |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (name, e) in &candidates {
        let f = |x: String| edit_of(name, e, x);
        let (stop, left) = braking(&f);
        let (s05, s55, _) = slope(&f, 20.0);
        let (_, _, acc) = slope(&f, 30.0);
        let (_, d45, _) = slope_az(&f, 20.0, 45.0);
        let (_, _, a45) = slope_az(&f, 30.0, 45.0);
        println!(
            "| {name} | {:.3} | {:+.1}% | {:.2e} | {:.2e} | {:+.2}% | {:+.2}% | {:.1e} | {:.3} / {:.3} | {:.4} ({:+.1}%) |",
            1e3 * d45,
            100.0 * (a45 - expected_acc) / expected_acc,
            creep(&f, 0.0),
            creep(&f, 0.02),
            100.0 * steady_speed(&f),
            100.0 * stop,
            left,
            1e3 * s05,
            1e3 * s55,
            acc,
            100.0 * (acc - expected_acc) / expected_acc
        );
    }
    if rounds == 0 {
        return;
    }
    // Cost per step, interleaved: soft, candidate, soft, candidate, ... per round; the
    // ratio of each pair, median over rounds.
    println!(
        "\ncost per step relative to soft (median of {rounds} interleaved pairs; shared machine)"
    );
    let snake = snake5_xml();
    let robots: Vec<(String, Robot)> = genomes
        .iter()
        .map(|p| {
            let genome = Genome::load(p).expect("genome");
            let body = develop(&genome, &DevelopConfig::default());
            (
                format!("{} ({} modules)", p, body.modules.len()),
                Robot { genome, body },
            )
        })
        .collect();
    let mut p = Protocol::default();
    p.eval.failure_modes.clear();
    p.eval.duration = 5.0;
    let costed = [
        "noslip_iterations 10",
        "noslip 3 + elliptic + joints solreffriction 2 dt",
        "impratio 100 + joints solreffriction 2 dt + solimpfriction 0.9999",
        "elliptic + impratio",
        "stick = ",
    ];
    for (name, e) in candidates
        .iter()
        .filter(|(n, _)| costed.iter().any(|c| n.starts_with(c)))
    {
        let f = |x: String| edit_of(name, e, x);
        let mut ratios = Vec::new();
        for _ in 0..rounds {
            let a = step_cost(&snake, 20_000);
            let b = step_cost(&f(snake.clone()), 20_000);
            ratios.push(b / a);
        }
        let mut line = format!("{name}: snake5 {:.3}", median(&mut ratios));
        for (label, r) in &robots {
            let mut ratios = Vec::new();
            for _ in 0..rounds {
                let t = Instant::now();
                let a = evaluate(&MujocoBackend, std::slice::from_ref(r), &p);
                let ta = t.elapsed().as_secs_f64();
                let t = Instant::now();
                let b = evaluate(&Edited(&f), std::slice::from_ref(r), &p);
                let tb = t.elapsed().as_secs_f64();
                ratios.push(tb / ta);
                let _ = (a, b);
            }
            line += &format!(", {label} {:.3}", median(&mut ratios));
        }
        println!("{line}");
    }
}
