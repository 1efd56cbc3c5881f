//! Each engine against analytic physics (not against each other): free fall, sliding
//! friction, a compound pendulum, hinge damping; and the contracts both backends share
//! (sensor channels, failed joints, contained instabilities, determinism).

mod common;

use modevo::control::{Controller, ModuleReading};
use modevo::eval::{drive, evaluate, Damage, Protocol, Robot, UNSTABLE_REM};
use modevo::mjcf;
use modevo::phenotype::{Joint, Module, Phenotype};
use modevo::physics::{ContactModel, FrictionModel, LimitModel, PhysicsConfig};
use modevo::sim::mujoco::{MujocoBackend, MujocoWorld};
use modevo::sim::rapier::{RapierBackend, RapierWorld};
use modevo::sim::{Backend, World};
use modevo::terrain::{Ground, Terrain};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

const H: f64 = 0.04; // half edge of the test cubes (8 cm)
const GAP: f64 = 0.01;

fn cube_mass() -> f64 {
    1000.0 * (2.0 * H).powi(3)
}

fn relative_error(measured: f64, expected: f64) -> f64 {
    (measured - expected).abs() / expected.abs()
}

/// A lone 8 cm cube.
fn lone_cube() -> Phenotype {
    common::snake(1, Vector3::y(), 0.0, &[], 0.0, 0.0).1
}

/// Two cubes, the second hanging below the first from a hinge about y at the centre of the
/// gap (the first is welded to the world by the rigs below).
fn hanging_pair() -> Phenotype {
    let module = |i: usize, z: f64| Module {
        node: i,
        parent: (i == 1).then_some(0),
        children: if i == 0 { vec![1] } else { vec![] },
        position: Vector3::new(0.0, 0.0, z),
        rotation: UnitQuaternion::identity(),
        half_size: Vector3::new(H, H, H),
        mass: cube_mass(),
        joint: (i == 1).then_some(0),
        depth: i,
        reflected: false,
    };
    Phenotype {
        modules: vec![module(0, 0.0), module(1, -(2.0 * H + GAP))],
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

/// Moment of inertia of the hanging cube about the hinge, and the pivot–centre distance.
fn pivot_inertia() -> (f64, f64) {
    let m = cube_mass();
    let d = H + GAP / 2.0;
    let a = 2.0 * H;
    (m * a * a / 6.0 + m * d * d, d)
}

fn rapier_rig(physics: &PhysicsConfig) -> RapierWorld {
    let mut w = RapierBackend {
        fixed_root: true,
        ..RapierBackend::default()
    }
    .build(&hanging_pair(), physics)
    .unwrap();
    w.reset();
    w
}

fn joint_angle<W: World>(w: &W) -> f64 {
    let mut r = vec![ModuleReading::default(); w.modules()];
    w.read_sensors(&mut r);
    r[1].joint_angle
}

fn joint_speed<W: World>(w: &W) -> f64 {
    let mut s = [0.0];
    w.joint_speeds(&mut s);
    s[0]
}

fn steps<W: World>(w: &mut W, seconds: f64) {
    let zeros = vec![0.0; w.joints()];
    for _ in 0..(seconds / w.timestep()).round() as usize {
        w.set_torques(&zeros);
        w.step().unwrap();
    }
}

// ---------------------------------------------------------------------------------------
// Free fall: z(t) = z0 − ½gt².

fn free_fall<W: World>(mut w: W) -> f64 {
    w.reset();
    let z0 = w.com()[2];
    steps(&mut w, 0.5);
    let fallen = z0 - w.com()[2];
    let expected = 0.5 * 9.81 * 0.25;
    let err = relative_error(fallen, expected);
    eprintln!("free fall: {fallen:.5} m vs ½gt² = {expected:.5} m (error {err:.4})");
    err
}

fn high_drop() -> PhysicsConfig {
    PhysicsConfig {
        drop_height: 10.0,
        ..PhysicsConfig::default()
    }
}

#[test]
fn rapier_free_fall_matches_half_g_t_squared() {
    let w = RapierBackend::default()
        .build(&lone_cube(), &high_drop())
        .unwrap();
    assert!(free_fall(w) < 0.01);
}

// ---------------------------------------------------------------------------------------
// Sliding: a box launched at v on the floor stops after v²/(2μg).

const SLIDE_SPEED: f64 = 1.0;

fn stopping_distance<W: World>(mut w: W, launch: impl FnOnce(&mut W)) -> f64 {
    w.reset();
    steps(&mut w, 0.5); // land and settle
    let x0 = w.com()[0];
    launch(&mut w);
    let mut last = w.com()[0];
    for _ in 0..1000 {
        steps(&mut w, 0.01);
        let x = w.com()[0];
        if (x - last).abs() < 1e-7 {
            break;
        }
        last = x;
    }
    let d = w.com()[0] - x0;
    let expected = SLIDE_SPEED * SLIDE_SPEED / (2.0 * 0.5 * 9.81);
    let err = relative_error(d, expected);
    eprintln!("sliding: stopped after {d:.5} m vs v²/(2μg) = {expected:.5} m (error {err:.4})");
    err
}

#[test]
fn rapier_sliding_box_stops_after_v2_over_2_mu_g() {
    let w = RapierBackend::default()
        .build(&lone_cube(), &PhysicsConfig::default())
        .unwrap();
    let err = stopping_distance(w, |w| {
        w.set_root_velocity([SLIDE_SPEED, 0.0, 0.0], [0.0; 3]);
    });
    assert!(err < 0.05);
}

/// Two cubes joined by a vertical hinge: a robot's contacts (a multibody's) go through
/// another friction path in Rapier than a lone body's.
fn sliding_pair() -> Phenotype {
    common::snake(2, Vector3::z(), 0.0, &[], 0.0, 0.0).1
}

#[test]
fn rapier_sliding_robot_stops_after_v2_over_2_mu_g() {
    let w = RapierBackend::default()
        .build(&sliding_pair(), &PhysicsConfig::default())
        .unwrap();
    let err = stopping_distance(w, |w| {
        w.set_root_velocity([SLIDE_SPEED, 0.0, 0.0], [0.0; 3]);
    });
    assert!(err < 0.05);
}

// ---------------------------------------------------------------------------------------
// Compound pendulum: T = 2π √(I_pivot / (m g d)) for small swings.

fn frictionless() -> PhysicsConfig {
    PhysicsConfig {
        joint_damping: 0.0,
        joint_friction: 0.0,
        ..PhysicsConfig::default()
    }
}

/// Mean period from the upward zero crossings of the joint angle over 3 s.
fn pendulum_period<W: World>(mut w: W) -> f64 {
    let dt = w.timestep();
    let mut crossings = Vec::new();
    let mut prev = joint_angle(&w);
    for k in 1..=(3.0 / dt) as usize {
        steps(&mut w, dt);
        let a = joint_angle(&w);
        if prev < 0.0 && a >= 0.0 {
            // Linear interpolation of the crossing time inside the step.
            crossings.push((k as f64 - 1.0 + prev / (prev - a)) * dt);
        }
        prev = a;
    }
    assert!(crossings.len() >= 4, "the pendulum swings: {crossings:?}");
    let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let (i, d) = pivot_inertia();
    let expected = 2.0 * std::f64::consts::PI * (i / (cube_mass() * 9.81 * d)).sqrt();
    let err = relative_error(period, expected);
    eprintln!("pendulum: T = {period:.5} s vs 2π√(I/mgd) = {expected:.5} s (error {err:.4})");
    err
}

#[test]
fn rapier_pendulum_period_matches_compound_pendulum() {
    let mut w = rapier_rig(&frictionless());
    w.set_joint_speed(0, 0.5);
    assert!(pendulum_period(w) < 0.02);
}

// ---------------------------------------------------------------------------------------
// Hinge damping: with no gravity and no friction, ω(t) = ω0 exp(−c t / I_pivot).

fn damped() -> PhysicsConfig {
    PhysicsConfig {
        gravity: 0.0,
        joint_damping: 0.02,
        joint_friction: 0.0,
        ..PhysicsConfig::default()
    }
}

fn decay_rate_error<W: World>(mut w: W) -> f64 {
    let w0 = joint_speed(&w);
    let t = 0.1;
    steps(&mut w, t);
    let rate = -(joint_speed(&w) / w0).ln() / t;
    let (i, _) = pivot_inertia();
    let expected = 0.02 / i;
    let err = relative_error(rate, expected);
    eprintln!("damping: decay rate {rate:.4} /s vs c/I = {expected:.4} /s (error {err:.4})");
    err
}

#[test]
fn rapier_hinge_speed_decays_at_c_over_i() {
    let mut w = rapier_rig(&damped());
    w.set_joint_speed(0, 1.0);
    assert!(decay_rate_error(w) < 0.05);
}

// ---------------------------------------------------------------------------------------
// Shared contracts.

/// Module 0 resting on the floor and module 1 swinging under a positive motor torque, in
/// zero gravity for the swing: what each channel reads must mean the same in both engines.
fn sensor_conventions<W: World>(mut rig: W, mut resting: W, name: &str) {
    // A constant positive torque turns the joint positively: angle, speed, torque > 0, and
    // the child spins about +y in its own frame.
    let mut r = vec![ModuleReading::default(); 2];
    for _ in 0..50 {
        rig.set_torques(&[0.01]);
        rig.step().unwrap();
    }
    rig.read_sensors(&mut r);
    let c = &r[1];
    assert!(c.joint_angle > 0.0, "{name}: {c:?}");
    assert!(c.joint_speed > 0.0, "{name}: {c:?}");
    assert_eq!(
        c.joint_torque, 0.01,
        "{name}: torque reads the applied motor torque"
    );
    // Rapier's body velocities lag its joint speeds by a solver substep (dt/4): 1%.
    assert!(
        (c.angvel[1] - c.joint_speed).abs() < 0.01 * c.joint_speed,
        "{name}: child spins about its +y at the joint speed: {c:?}"
    );
    assert!(
        c.angvel[0].abs() < 1e-6 && c.angvel[2].abs() < 1e-6,
        "{name}: {c:?}"
    );
    // The hinge is above the child's centre: turning about +y swings the centre towards −x.
    assert!(c.linvel[0] < 0.0, "{name}: {c:?}");
    assert_eq!(r[0].joint_angle, 0.0, "{name}: the root has no joint");
    assert_eq!(
        r[0].touch, 0.0,
        "{name}: a welded module in the air touches nothing"
    );

    // A box at rest on the floor: gravity −z in its frame, touch ≈ its weight.
    resting.reset();
    steps(&mut resting, 1.0);
    let mut r = vec![ModuleReading::default(); 1];
    resting.read_sensors(&mut r);
    let g = r[0].gravity;
    assert!(
        (g[0].abs() + g[1].abs()) < 1e-6 && (g[2] + 1.0).abs() < 1e-9,
        "{name}: {g:?}"
    );
    let weight = cube_mass() * 9.81;
    let err = relative_error(r[0].touch, weight);
    eprintln!(
        "{name}: touch {:.4} N vs weight {weight:.4} N (error {err:.4})",
        r[0].touch
    );
    assert!(
        err < 0.05,
        "{name}: touch {} N, weight {weight} N",
        r[0].touch
    );
    assert!(r[0].linvel.iter().all(|v| v.abs() < 1e-3), "{name}: {r:?}");
}

#[test]
fn sensor_channels_mean_the_same_in_both_engines() {
    let mut p = frictionless();
    p.gravity = 0.0;
    let lone = PhysicsConfig::default();
    sensor_conventions(
        mujoco22::mujoco_rig(&p),
        MujocoBackend.build(&lone_cube(), &lone).unwrap(),
        "mujoco",
    );
    sensor_conventions(
        rapier_rig(&p),
        RapierBackend::default().build(&lone_cube(), &lone).unwrap(),
        "rapier",
    );
}

/// Runs the wave snake for 2 s and checks every channel's range at every control tick.
fn channel_ranges<B: Backend>(backend: &B) -> usize {
    let (genome, body) = common::wave_snake();
    let p = Protocol::default();
    let mut world = backend.build(&body, &p.physics).unwrap();
    world.reset();
    assert_eq!(world.modules(), body.modules.len());
    assert_eq!(world.joints(), body.joints.len());
    let mut ctrl = Controller::new(&genome, &body, p.limits(), &p.control);
    let mut readings = vec![ModuleReading::default(); world.modules()];
    let mut touching = 0usize;
    let mut n = 0usize;
    drive(
        &mut world,
        &mut ctrl,
        &Damage::none(body.joints.len()),
        2.0,
        p.control.rate,
        |w, torques| {
            n += 1;
            if !n.is_multiple_of(5) {
                return;
            }
            w.read_sensors(&mut readings);
            for (m, r) in readings.iter().enumerate() {
                let norm = r.gravity.iter().map(|x| x * x).sum::<f64>().sqrt();
                assert!(
                    (norm - 1.0).abs() < 1e-9,
                    "{}: gravity {r:?}",
                    backend.name()
                );
                assert!(r.touch >= 0.0 && r.touch.is_finite());
                assert!(r.linvel.iter().chain(&r.angvel).all(|v| v.is_finite()));
                if m == 0 {
                    assert_eq!(
                        (r.joint_angle, r.joint_speed, r.joint_torque),
                        (0.0, 0.0, 0.0)
                    );
                } else {
                    let range = body.joints[m - 1].range;
                    assert!(
                        r.joint_angle.abs() <= range + 0.05,
                        "{}: {r:?}",
                        backend.name()
                    );
                    assert_eq!(r.joint_torque, torques[m - 1]);
                }
                touching += usize::from(r.touch > 0.0);
            }
        },
    )
    .unwrap();
    touching
}

#[test]
fn sensor_ranges_on_a_walking_snake_in_both_engines() {
    assert!(channel_ranges(&MujocoBackend) > 0);
    assert!(channel_ranges(&RapierBackend::default()) > 0);
}

/// A failed joint gets zero torque (and the others are driven).
fn failed_joint_is_passive<B: Backend>(backend: &B) {
    let (genome, body) = common::wave_snake();
    let p = Protocol::default();
    let mut world = backend.build(&body, &p.physics).unwrap();
    let mut readings = vec![ModuleReading::default(); world.modules()];
    for failed in 0..world.joints() {
        world.reset();
        let mut ctrl = Controller::new(&genome, &body, p.limits(), &p.control);
        let mut driven = vec![0usize; world.joints()];
        drive(
            &mut world,
            &mut ctrl,
            &Damage::passive(body.joints.len(), failed),
            1.0,
            p.control.rate,
            |w, torques| {
                w.read_sensors(&mut readings);
                for (j, &t) in torques.iter().enumerate() {
                    assert_eq!(readings[j + 1].joint_torque, t);
                    if j == failed {
                        assert_eq!(t, 0.0, "{}: failed joint {j} got {t}", backend.name());
                    } else if t != 0.0 {
                        driven[j] += 1;
                    }
                }
            },
        )
        .unwrap();
        for (j, &n) in driven.iter().enumerate() {
            if j != failed {
                assert!(n > 400, "{}: joint {j} driven in {n} steps", backend.name());
            }
        }
    }
}

#[test]
fn failed_joint_gets_zero_torque_in_both_engines() {
    failed_joint_is_passive(&MujocoBackend);
    failed_joint_is_passive(&RapierBackend::default());
}

#[test]
fn rapier_instability_is_contained() {
    let robot = || {
        let (genome, body) = common::wave_snake();
        Robot { genome, body }
    };
    let blow_up = |change: &dyn Fn(&mut Protocol), why: &str| {
        let mut p = Protocol::default();
        p.eval.duration = 2.0;
        change(&mut p);
        let e = &evaluate(&RapierBackend::default(), &[robot()], &p)[0];
        assert!(!e.stable, "{why}: expected an instability: {e:?}");
        assert_eq!((e.dis, e.rem), (0.0, UNSTABLE_REM), "{why}");
        assert!(
            e.note.as_deref().unwrap_or("").contains("unstable"),
            "{why}: {e:?}"
        );
    };
    // Joints that feed energy in (MuJoCo's test uses −50, which Rapier's multibody energy
    // guard absorbs; −1 gets through it): NaN, quarantined by Rapier, seen by the world.
    blow_up(&|p| p.physics.joint_damping = -1.0, "negative damping");
    // Absurd motors: the robot tears itself apart during the intact run.
    blow_up(
        &|p| {
            p.physics.torque_limit = 1e9;
            p.physics.max_joint_speed = 1e12;
        },
        "absurd torque",
    );
    // Gravity pointing up: the robot escapes the sane box.
    blow_up(&|p| p.physics.gravity = -1000.0, "escape");
}

#[test]
fn rapier_results_do_not_depend_on_the_thread_count() {
    let phases = [0.3, -0.2, 0.7];
    let robots: Vec<Robot> = [
        common::wave_snake(),
        common::snake(3, Vector3::z(), 2.0, &phases, 1.0, 0.5),
        common::snake(1, Vector3::y(), 1.0, &[], 1.0, 0.0),
    ]
    .into_iter()
    .map(|(genome, body)| Robot { genome, body })
    .collect();
    let mut p = Protocol::default();
    p.eval.duration = 3.0;
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| evaluate(&RapierBackend::default(), &robots, &p))
    };
    let bits = |v: &[modevo::eval::Evaluation]| {
        v.iter()
            .map(|e| {
                let mut b = vec![e.dis.to_bits(), e.rem.to_bits()];
                b.extend(e.failures.iter().map(|f| f.progress.to_bits()));
                b
            })
            .collect::<Vec<_>>()
    };
    let one = run(1);
    assert!(one.iter().all(|e| e.stable), "{one:?}");
    assert_eq!(bits(&one), bits(&run(3)));
}

#[test]
fn rapier_hand_set_snake_moves_and_less_far_when_damaged() {
    let (genome, body) = common::wave_snake();
    let e = &evaluate(
        &RapierBackend::default(),
        &[Robot { genome, body }],
        &Protocol::default(),
    )[0];
    eprintln!(
        "rapier wave snake: dis {:.3} m, progress {:?}",
        e.dis,
        e.failures.iter().map(|f| f.progress).collect::<Vec<_>>()
    );
    assert!(e.stable, "{:?}", e.note);
    assert!(e.dis > 0.05, "intact snake moved only {:.3} m", e.dis);
    assert_eq!(e.failures.len(), 4);
}

#[test]
fn both_engines_build_the_same_rigid_bodies() {
    // Not a physics check but a modelling identity: the same masses, joint placement and
    // (M⁻¹)_jj of the whole free-floating tree (what the one-step speed cap uses).
    let (_, body) = common::snake(4, Vector3::z(), 0.0, &[], 0.0, 0.0);
    let p = PhysicsConfig::default();
    let mut mj = MujocoBackend.build(&body, &p).unwrap();
    let mut ra = RapierBackend::default().build(&body, &p).unwrap();
    mj.reset();
    ra.reset();
    assert!(relative_error(ra.total_mass(), body.total_mass()) < 1e-12);
    for (a, b) in mj.com().iter().zip(ra.com()) {
        assert!((a - b).abs() < 1e-9, "{:?} vs {:?}", mj.com(), ra.com());
    }
    let (mut a, mut b) = (vec![0.0; 3], vec![0.0; 3]);
    mj.joint_inverse_inertias(&mut a);
    ra.joint_inverse_inertias(&mut b);
    eprintln!("(M⁻¹)_jj mujoco {a:?} rapier {b:?}");
    for (x, y) in a.iter().zip(&b) {
        assert!(relative_error(*y, *x) < 1e-6, "{a:?} vs {b:?}");
    }
}

// ---------------------------------------------------------------------------------------
// Joint dry friction: a motor torque below the friction threshold moves nothing.

/// Angle (rad) a frictional hinge reaches in 1 s under a constant torque of half its dry
/// friction, without gravity or damping.
fn creep<W: World>(mut w: W) -> f64 {
    for _ in 0..500 {
        w.set_torques(&[0.1]);
        w.step().unwrap();
    }
    joint_angle(&w)
}

fn sticky() -> PhysicsConfig {
    PhysicsConfig {
        gravity: 0.0,
        joint_damping: 0.0,
        joint_friction: 0.2,
        ..PhysicsConfig::default()
    }
}

fn stick(p: PhysicsConfig) -> PhysicsConfig {
    PhysicsConfig {
        friction_model: FrictionModel::Stick,
        ..p
    }
}

#[test]
fn rapier_dry_friction_holds_a_joint_below_the_threshold() {
    let a = creep(rapier_rig(&sticky()));
    eprintln!("rapier: 0.1 N·m against 0.2 N·m of dry friction: {a:.2e} rad in 1 s");
    assert!(a.abs() < 1e-6, "{a}");
}

/// Above the threshold the hinge turns at the steady speed (τ − τ_f)/c. Damping 0.1 and
/// τ = 0.3 N·m give 1 rad/s with a time constant I/c of 16 ms; after 0.15 s (9.5 time
/// constants) the hinge has turned 0.13 rad, before the cubes touch at about 0.25 rad.
fn steady_speed_error<W: World>(mut w: W) -> f64 {
    for _ in 0..(0.15 / w.timestep()).round() as usize {
        w.set_torques(&[0.3]);
        w.step().unwrap();
    }
    let v = joint_speed(&w);
    let expected = (0.3 - 0.2) / 0.1;
    let err = relative_error(v, expected);
    eprintln!("dry friction + damping: {v:.5} rad/s vs (τ − τ_f)/c = {expected} (error {err:.5})");
    err
}

fn sliding_joint() -> PhysicsConfig {
    PhysicsConfig {
        joint_damping: 0.1,
        ..sticky()
    }
}

#[test]
fn rapier_joint_above_the_threshold_turns_at_tau_minus_friction_over_damping() {
    assert!(steady_speed_error(rapier_rig(&sliding_joint())) < 0.02);
}

/// MuJoCo's known pitfall: friction solved as a (nearly) hard constraint together with
/// damping can brake unphysically slowly (its noslip solver with frictionloss leaves an
/// exponential tail: the spinning hinge below still turns at 0.01 rad/s after twice the
/// analytic stopping time, docs/notes/physics_models.md). A hinge spun at ω0 = 5 rad/s with no
/// torque obeys I ω' = −c ω − τ_f and stops at t = (I/c) ln(1 + c ω0/τ_f) (32 ms here):
/// the engine must stop it within 3 steps of that, and keep it stopped.
fn stopping_time_error<W: World>(mut w: W, set_speed: impl FnOnce(&mut W)) -> f64 {
    set_speed(&mut w);
    let (i, _) = pivot_inertia();
    let (c, tf, w0) = (0.02, 0.2, 5.0);
    let expected = i / c * (1.0 + c * w0 / tf).ln();
    let dt = w.timestep();
    let mut stopped = None;
    for k in 1..=(0.2 / dt).round() as usize {
        steps(&mut w, dt);
        let v = joint_speed(&w);
        match stopped {
            None if v.abs() < 1e-3 => stopped = Some(k as f64 * dt),
            Some(_) => assert!(v.abs() < 1e-3, "moving again at {v} rad/s"),
            None => {}
        }
    }
    let t = stopped.expect("the hinge stops within 0.2 s");
    eprintln!("braking: stopped after {t:.4} s vs (I/c) ln(1 + cω0/τ_f) = {expected:.4} s");
    (t - expected).abs() / dt
}

fn braking() -> PhysicsConfig {
    PhysicsConfig {
        joint_damping: 0.02,
        ..sticky()
    }
}

#[test]
fn rapier_friction_brakes_a_spinning_hinge_in_the_analytic_time() {
    let steps_off = stopping_time_error(rapier_rig(&braking()), |w| w.set_joint_speed(0, 5.0));
    assert!(steps_off <= 3.0, "{steps_off} steps off");
}

// ---------------------------------------------------------------------------------------
// Surface dry friction on a slope: a lone cube settles on the floor, then gravity is
// tilted by θ (the floor becomes a slope) towards azimuth α (0: +x, along the cube's
// faces; 45°: along its diagonal). With μ = 0.5 it must stay put at 20°
// (tan 20° = 0.36 < μ) and slide at g (sin θ − μ cos θ) at 30° (tan 30° = 0.58 > μ),
// whatever the direction.

#[derive(Clone, Copy)]
struct Slope {
    theta_deg: f64,
    azimuth_deg: f64,
}

const GENTLE: Slope = Slope {
    theta_deg: 20.0,
    azimuth_deg: 0.0,
};
const STEEP: Slope = Slope {
    theta_deg: 30.0,
    azimuth_deg: 0.0,
};

fn diagonal(s: Slope) -> Slope {
    Slope {
        azimuth_deg: 45.0,
        ..s
    }
}

impl Slope {
    fn downhill(self) -> [f64; 2] {
        let a = self.azimuth_deg.to_radians();
        [a.cos(), a.sin()]
    }
    fn gravity(self) -> [f64; 3] {
        let t = self.theta_deg.to_radians();
        let [dx, dy] = self.downhill();
        [9.81 * t.sin() * dx, 9.81 * t.sin() * dy, -9.81 * t.cos()]
    }
}

/// Downhill positions of the centre of mass every step for 5 s after the tilt.
fn slope_path<W: World>(w: &mut W, s: Slope) -> Vec<f64> {
    let [dx, dy] = s.downhill();
    path_along(w, [dx, dy, 0.0])
}

/// Positions of the centre of mass along the unit vector `u` every step for 5 s, from 0.
fn path_along<W: World>(w: &mut W, u: [f64; 3]) -> Vec<f64> {
    let along = |c: [f64; 3]| c[0] * u[0] + c[1] * u[1] + c[2] * u[2];
    let x0 = along(w.com());
    let mut xs = vec![0.0];
    for _ in 0..(5.0 / w.timestep()).round() as usize {
        w.step().unwrap();
        xs.push(along(w.com()) - x0);
    }
    xs
}

fn rapier_on_slope(physics: &PhysicsConfig, slope_: Slope) -> (Vec<f64>, f64) {
    let mut w = RapierBackend::default()
        .build(&lone_cube(), physics)
        .unwrap();
    w.reset();
    steps(&mut w, 0.5);
    w.set_gravity(slope_.gravity());
    (slope_path(&mut w, slope_), w.timestep())
}

/// Slide (m) over the 5 s on the slope.
fn slide((xs, _): &(Vec<f64>, f64), name: &str) -> f64 {
    let d = xs[xs.len() - 1];
    eprintln!("{name}: slid {:.3} mm in 5 s on a 20° slope", 1e3 * d);
    d.abs()
}

/// Acceleration down the 30° slope from three points 0.25 s apart (0.2, 0.45, 0.7 s), vs
/// g (sin θ − μ cos θ): relative error.
fn slope_acceleration_error(path: &(Vec<f64>, f64), name: &str) -> f64 {
    let (a, expected) = acceleration_down(path, 30.0, name);
    relative_error(a, expected)
}

/// The acceleration from three points of `path` 0.25 s apart (0.2, 0.45, 0.7 s) and
/// g (sin θ − μ cos θ) on a `theta_deg` slope (m/s²).
fn acceleration_down((xs, dt): &(Vec<f64>, f64), theta_deg: f64, name: &str) -> (f64, f64) {
    let at = |t: f64| xs[(t / dt).round() as usize];
    let h = 0.25;
    let a = (at(0.7) - 2.0 * at(0.45) + at(0.2)) / (h * h);
    let t = theta_deg.to_radians();
    let expected = 9.81 * (t.sin() - 0.5 * t.cos());
    let err = relative_error(a, expected);
    eprintln!("{name}: {a:.4} m/s² down a {theta_deg}° slope vs g(sin θ − μ cos θ) = {expected:.4} (error {err:.4})");
    (a, expected)
}

#[test]
fn rapier_friction_holds_a_box_on_a_20_degree_slope() {
    let p = PhysicsConfig::default();
    for (s, name) in [(GENTLE, "rapier"), (diagonal(GENTLE), "rapier, diagonal")] {
        let d = slide(&rapier_on_slope(&p, s), name);
        assert!(d <= 1e-3, "{name}: {d}");
    }
}

#[test]
fn rapier_box_slides_down_a_30_degree_slope_at_g_sin_minus_mu_cos() {
    let p = PhysicsConfig::default();
    for (s, name) in [(STEEP, "rapier"), (diagonal(STEEP), "rapier, diagonal")] {
        assert!(slope_acceleration_error(&rapier_on_slope(&p, s), name) < 0.05);
    }
}

// ---------------------------------------------------------------------------------------
// `contacts = "stiff"`: each engine's contacts as stiff as its step allows, so both tend to
// the rigid floor they both model as the step shrinks; dry friction on a slope unchanged.

fn stiff(timestep: f64, p: PhysicsConfig) -> PhysicsConfig {
    PhysicsConfig {
        contacts: ContactModel::Stiff,
        timestep,
        ..p
    }
}

/// Deepest sink (m) of a cube dropped from the drop height (1 cm) onto the floor, over 1 s.
fn landing_sink<W: World>(mut w: W) -> f64 {
    w.reset();
    let mut lowest = f64::INFINITY;
    for _ in 0..(1.0 / w.timestep()).round() as usize {
        w.step().unwrap();
        lowest = lowest.min(w.com()[2]);
    }
    H - lowest
}

#[test]
fn stiff_contacts_tend_to_a_rigid_floor_in_both_engines() {
    let sink = |p: &PhysicsConfig| {
        (
            landing_sink(MujocoBackend.build(&lone_cube(), p).unwrap()),
            landing_sink(RapierBackend::default().build(&lone_cube(), p).unwrap()),
        )
    };
    let (mj_soft, ra_soft) = sink(&PhysicsConfig::default());
    let (mj_2, ra_2) = sink(&stiff(0.002, PhysicsConfig::default()));
    let (mj_05, ra_05) = sink(&stiff(0.0005, PhysicsConfig::default()));
    eprintln!(
        "landing sink (mm): MuJoCo soft {:.3}, stiff 2 ms {:.3}, 0.5 ms {:.3}; \
         Rapier soft {:.3}, stiff 2 ms {:.3}, 0.5 ms {:.3}",
        1e3 * mj_soft,
        1e3 * mj_2,
        1e3 * mj_05,
        1e3 * ra_soft,
        1e3 * ra_2,
        1e3 * ra_05
    );
    // MuJoCo's default contacts give way by millimetres; "stiff" by a fraction of one.
    assert!(mj_soft > 2e-3, "{mj_soft}");
    assert!(mj_2 < mj_soft / 2.0, "{mj_2}");
    // At 2 ms Rapier keeps its defaults, bit for bit.
    assert_eq!(ra_2.to_bits(), ra_soft.to_bits());
    // A step 4 times finer: both a tenth of their defaults' sink, or less.
    assert!(
        mj_05 < mj_soft / 10.0 && ra_05 < ra_soft / 10.0,
        "{mj_05} {ra_05}"
    );
}

#[test]
fn stiff_contacts_keep_dry_friction_on_slopes_in_both_engines() {
    for dt in [0.002, 0.0005] {
        let mj = stiff(dt, stick(PhysicsConfig::default()));
        let ra = stiff(dt, PhysicsConfig::default());
        for s in [GENTLE, diagonal(GENTLE)] {
            let d = slide(&mujoco22::mujoco_on_slope(&mj, s), "mujoco stick, stiff");
            assert!(d <= 1e-3, "mujoco {dt} s: {d}");
            let d = slide(&rapier_on_slope(&ra, s), "rapier stiff");
            assert!(d <= 1e-3, "rapier {dt} s: {d}");
        }
        for s in [STEEP, diagonal(STEEP)] {
            let e =
                slope_acceleration_error(&mujoco22::mujoco_on_slope(&mj, s), "mujoco stick, stiff");
            assert!(e < 0.05, "mujoco {dt} s: {e}");
            let e = slope_acceleration_error(&rapier_on_slope(&ra, s), "rapier stiff");
            assert!(e < 0.05, "rapier {dt} s: {e}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// The default physics is still today's: one evaluation against a fixture made on main
// before the friction model existed, re-made once for export format 2 (tests/golden/walker_eval.json, `modevo eval
// tests/golden/walker_genome.json --json`), compared bit for bit.

#[test]
fn default_physics_reproduces_the_golden_walker_evaluation_bit_for_bit() {
    use modevo::config::Config;
    use modevo::genome::Genome;
    let config = Config::default();
    assert_eq!(config.physics.friction_model, FrictionModel::Soft);
    let genome = Genome::load("tests/golden/walker_genome.json").unwrap();
    let body = modevo::phenotype::develop(&genome, &config.develop());
    let e = &evaluate(
        &MujocoBackend,
        &[Robot { genome, body }],
        &config.protocol(),
    )[0];
    let text = std::fs::read_to_string("tests/golden/walker_eval.json").unwrap();
    let want: serde_json::Value = serde_json::from_str(&text).unwrap();
    // serde_json parses with `float_roundtrip`: the fixture's numbers are exact.
    let bits = |v: &serde_json::Value| v.as_f64().unwrap().to_bits();
    let pair = |v: &serde_json::Value| [bits(&v[0]), bits(&v[1])];
    let xy = |a: [f64; 2]| [a[0].to_bits(), a[1].to_bits()];
    assert_eq!(e.dis.to_bits(), bits(&want["dis"]), "dis {}", e.dis);
    assert_eq!(e.rem.to_bits(), bits(&want["rem"]), "rem {}", e.rem);
    assert_eq!(e.stable, want["stable"].as_bool().unwrap());
    assert!(e.note.is_none() && want["note"].is_null());
    assert_eq!(xy(e.start), pair(&want["start"]));
    assert_eq!(xy(e.intact_final), pair(&want["intact_final"]));
    assert_eq!(xy(e.direction), pair(&want["direction"]));
    assert_eq!(xy(e.target), pair(&want["target"]));
    let failures = want["failures"].as_array().unwrap();
    assert_eq!(e.failures.len(), failures.len());
    for (f, w) in e.failures.iter().zip(failures) {
        assert_eq!(f.joint as u64, w["joint"].as_u64().unwrap());
        assert_eq!(
            f.progress.to_bits(),
            bits(&w["progress"]),
            "joint {}",
            f.joint
        );
        assert_eq!(f.rem.to_bits(), bits(&w["rem"]), "joint {}", f.joint);
        assert_eq!(xy(f.final_xy), pair(&w["final"]), "joint {}", f.joint);
    }
    // And "stick" is a different physics: the same robot's result changes.
    let mut p = config.protocol();
    p.physics.friction_model = FrictionModel::Stick;
    let genome = Genome::load("tests/golden/walker_genome.json").unwrap();
    let body = modevo::phenotype::develop(&genome, &config.develop());
    let s = &evaluate(&MujocoBackend, &[Robot { genome, body }], &p)[0];
    eprintln!(
        "walker: dis {} rem {} (soft) vs dis {} rem {} (stick)",
        e.dis, e.rem, s.dis, s.rem
    );
    assert_ne!(s.dis.to_bits(), e.dis.to_bits());
}

// ---------------------------------------------------------------------------------------
// `[physics]` values that cannot be physical are refused with the file, field and reason.

#[test]
fn unphysical_physics_config_values_are_refused_naming_file_field_and_reason() {
    use modevo::config::Config;
    for (line, field) in [
        ("timestep = nan", "physics.timestep"),
        ("timestep = -0.002", "physics.timestep"),
        ("timestep = 0.0", "physics.timestep"),
        ("gravity = nan", "physics.gravity"),
        ("friction = -0.5", "physics.friction"),
        ("friction = nan", "physics.friction"),
        ("joint_friction = -0.2", "physics.joint_friction"),
        ("joint_friction = inf", "physics.joint_friction"),
        ("joint_damping = -0.02", "physics.joint_damping"),
        ("joint_damping = nan", "physics.joint_damping"),
        ("density = 0.0", "physics.density"),
        ("torque_limit = nan", "physics.torque_limit"),
    ] {
        let err = Config::from_toml(&format!("[physics]\n{line}\n"), "cfg.toml").unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("cfg.toml") && msg.contains(field) && msg.contains("must be"),
            "{line}: {msg}"
        );
    }
    let err = Config::from_toml("[physics]\nfriction_model = \"sticky\"\n", "cfg.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("cfg.toml") && err.contains("sticky") && err.contains("stick"),
        "{err}"
    );
}

#[test]
fn friction_model_round_trips_and_soft_is_left_out_of_written_configs() {
    use modevo::config::Config;
    let c = Config::from_toml("[physics]\nfriction_model = \"stick\"\n", "cfg.toml").unwrap();
    assert_eq!(c.physics.friction_model, FrictionModel::Stick);
    let text = c.to_toml();
    assert!(text.contains("friction_model = \"stick\""), "{text}");
    assert_eq!(Config::from_toml(&text, "again").unwrap(), c);
    // The default writes what it wrote before the key existed, and reads back as soft.
    let text = Config::default().to_toml();
    assert!(!text.contains("friction_model"), "{text}");
    let back = Config::from_toml(&text, "default").unwrap();
    assert_eq!(back.physics.friction_model, FrictionModel::Soft);
}

#[test]
fn contacts_round_trip_soft_is_left_out_and_a_bad_name_is_refused() {
    use modevo::config::Config;
    let c = Config::from_toml("[physics]\ncontacts = \"stiff\"\n", "cfg.toml").unwrap();
    assert_eq!(c.physics.contacts, ContactModel::Stiff);
    let text = c.to_toml();
    assert!(text.contains("contacts = \"stiff\""), "{text}");
    assert_eq!(Config::from_toml(&text, "again").unwrap(), c);
    assert!(!Config::default().to_toml().contains("contacts"));
    let err = Config::from_toml("[physics]\ncontacts = \"rigid\"\n", "cfg.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("cfg.toml") && err.contains("rigid") && err.contains("stiff"),
        "{err}"
    );
}

/// An exported robot carries its friction model: `modevo export --config` with "stick"
/// writes it into robot.xml, which MuJoCo 2.2 and current MuJoCo (Python `mujoco`) load
/// with the same option and joint settings.
#[test]
fn exported_robot_xml_carries_the_stick_friction_model() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("stick.toml");
    std::fs::write(&cfg, "[physics]\nfriction_model = \"stick\"\n").unwrap();
    let out = dir.path().join("export");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_modevo"))
        .args(["export", "tests/golden/walker_genome.json", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let xml = std::fs::read_to_string(out.join("robot.xml")).unwrap();
    assert!(
        xml.contains("cone=\"elliptic\" noslip_iterations=\"10\""),
        "{xml}"
    );
    assert!(xml.contains("solreffriction=\"0.004 1\""), "{xml}");
    modevo::mujoco::Model::from_xml_file(&out.join("robot.xml")).unwrap();
    let py = std::process::Command::new(common::tools::python_with_mujoco())
        .args([
            "-c",
            "import sys, mujoco; m = mujoco.MjModel.from_xml_path(sys.argv[1]); \
             print(int(m.opt.cone), m.opt.noslip_iterations, m.dof_solref[-1][0])",
        ])
        .arg(out.join("robot.xml"))
        .output()
        .expect("python3 runs");
    let text = String::from_utf8_lossy(&py.stdout);
    assert!(
        py.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&py.stderr)
    );
    // mjCONE_ELLIPTIC = 1.
    assert_eq!(text.trim(), "1 10 0.004", "{text}");
}

// ---------------------------------------------------------------------------------------
// Joint limits: a hinge driven into its stop by the full motor torque.

/// The hanging pair with a ±0.1 rad hinge, without gravity, pushed by the full torque for
/// 1 s: the largest angle past the stop, and where it ends past it (rad).
fn limit_overshoot<W: World>(mut w: W, torque: f64) -> (f64, f64) {
    let mut worst: f64 = 0.0;
    for _ in 0..500 {
        w.set_torques(&[torque]);
        w.step().unwrap();
        worst = worst.max(joint_angle(&w) - LIMIT);
    }
    (worst, joint_angle(&w) - LIMIT)
}

const LIMIT: f64 = 0.1;

fn limited_pair() -> Phenotype {
    let mut body = hanging_pair();
    body.joints[0].range = LIMIT;
    body
}

fn limit_physics(joint_limits: LimitModel) -> PhysicsConfig {
    PhysicsConfig {
        gravity: 0.0,
        joint_limits,
        ..PhysicsConfig::default()
    }
}

#[test]
fn stiff_joint_limits_hold_a_driven_hinge_in_mujoco_as_rapier_does() {
    let torque = PhysicsConfig::default().torque_limit;
    let rapier = RapierBackend {
        fixed_root: true,
        ..RapierBackend::default()
    }
    .build(&limited_pair(), &limit_physics(LimitModel::Stiff))
    .unwrap();
    let (rapier_max, rapier_end) = limit_overshoot(rapier, torque);
    assert!(
        rapier_max < 1e-3 && rapier_end.abs() < 1e-3,
        "{rapier_max} {rapier_end}"
    );
    // Both MuJoCo versions.
    let v22 = |p: &PhysicsConfig| limit_overshoot(mujoco22::mujoco_limit_rig(p), torque);
    let v4 = |p: &PhysicsConfig| limit_overshoot(mujoco4::mujoco_limit_rig(p), torque);
    type Overshoot<'a> = &'a dyn Fn(&PhysicsConfig) -> (f64, f64);
    let rigs: [(&str, Overshoot); 2] = [("MuJoCo 2.2", &v22), ("current MuJoCo", &v4)];
    for (engine, rig) in rigs {
        let (soft_max, soft_end) = rig(&limit_physics(LimitModel::Soft));
        let (stiff_max, stiff_end) = rig(&limit_physics(LimitModel::Stiff));
        eprintln!(
            "past a 0.1 rad stop under {torque} N·m: {engine} soft {soft_max:.4} (ends \
             {soft_end:.4}), stiff {stiff_max:.4} (ends {stiff_end:.4}), Rapier \
             {rapier_max:.2e} (ends {rapier_end:.2e}) rad"
        );
        // MuJoCo's default limit is as soft as its default floor: the hinge goes well past.
        assert!(
            soft_max > 0.05 && soft_end > 0.015,
            "{engine}: {soft_max} {soft_end}"
        );
        assert!(
            stiff_max < 0.03 && stiff_end < 0.006,
            "{engine}: {stiff_max} {stiff_end}"
        );
    }
    // Only the limit changes: the soft model writes the MJCF it always wrote.
    let soft = mjcf::to_mjcf(&limited_pair(), &limit_physics(LimitModel::Soft), "rig").unwrap();
    assert!(!soft.contains("solreflimit"));
    let stiff = mjcf::to_mjcf(&limited_pair(), &limit_physics(LimitModel::Stiff), "rig").unwrap();
    assert!(stiff.contains("solreflimit=\"0.008 1\""), "{stiff}");
}

// ---------------------------------------------------------------------------------------
// Terrain (`[environment]`): the ground itself, not tilted gravity, built by each engine's
// `build_on` from the one `Ground`, with the recommended physics (stick friction, stiff
// contacts, μ = 0.5; configs/robust.toml). A lone cube must stay put on a real 20° slope,
// slide at g (sin θ − μ cos θ) down a 35° one, come to rest on a rugged height field
// without sinking into it, and be stopped by a step taller than half its height.

fn recommended() -> PhysicsConfig {
    stiff(0.002, stick(PhysicsConfig::default()))
}

/// The lone cube centred over (x, y), turned by `rotation` (`build_on` lifts it onto the
/// ground, its lowest point the drop height above it).
fn cube_at(x: f64, y: f64, rotation: UnitQuaternion<f64>) -> Phenotype {
    let mut p = lone_cube();
    p.modules[0].position = Vector3::new(x, y, 0.0);
    p.modules[0].rotation = rotation;
    p
}

/// What the terrain checks need beyond [`World`]: the cube's pose and a push.
trait Probe: World {
    /// World position and orientation of module 0.
    fn pose(&self) -> (Vector3<f64>, UnitQuaternion<f64>);
    /// Sets module 0's velocity (m/s, world frame), not spinning.
    fn push(&mut self, v: [f64; 3]);
}

impl Probe for MujocoWorld {
    fn pose(&self) -> (Vector3<f64>, UnitQuaternion<f64>) {
        // The free joint's qpos: position, then the quaternion (w, x, y, z).
        let q = self.data().qpos();
        (
            Vector3::new(q[0], q[1], q[2]),
            UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[4], q[5], q[6])),
        )
    }
    fn push(&mut self, v: [f64; 3]) {
        let qvel = self.data_mut().qvel_mut();
        qvel[..3].copy_from_slice(&v);
        qvel[3..6].fill(0.0);
    }
}

impl Probe for RapierWorld {
    fn pose(&self) -> (Vector3<f64>, UnitQuaternion<f64>) {
        let [x, y, z] = self.module_position(0);
        let [w, i, j, k] = self.module_rotation(0);
        (
            Vector3::new(x, y, z),
            UnitQuaternion::from_quaternion(Quaternion::new(w, i, j, k)),
        )
    }
    fn push(&mut self, v: [f64; 3]) {
        self.set_root_velocity(v, [0.0; 3]);
    }
}

/// `n` × `n` points on each face of the cube (edges and corners included), world frame.
fn cube_surface<W: Probe>(w: &W, n: usize) -> Vec<Vector3<f64>> {
    let (c, r) = w.pose();
    let mut out = Vec::with_capacity(6 * n * n);
    let t = |i: usize| H * (2.0 * i as f64 / (n - 1) as f64 - 1.0);
    for axis in 0..3 {
        for side in [-H, H] {
            for i in 0..n {
                for j in 0..n {
                    let mut p = Vector3::zeros();
                    p[axis] = side;
                    p[(axis + 1) % 3] = t(i);
                    p[(axis + 2) % 3] = t(j);
                    out.push(c + r * p);
                }
            }
        }
    }
    out
}

/// Smallest height of the cube's surface above the ground, min over `n` × `n` points per
/// face of z − ground height at (x, y) (m): 0 in contact, < 0 sunk in.
fn ground_gap<W: Probe>(w: &W, ground: &Ground, n: usize) -> f64 {
    cube_surface(w, n)
        .iter()
        .map(|p| p.z - ground.height_at(p.x, p.y))
        .fold(f64::INFINITY, f64::min)
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The slope terrain rising at `angle` towards `direction` (degrees), its ground, the cube
/// resting flat on it (turned so that its bottom face is parallel to the plane), and the
/// downhill unit vector along the plane.
fn slope_case(angle: f64, direction: f64) -> (Ground, Phenotype, [f64; 3]) {
    let ground = Terrain::Slope { angle, direction }.ground().unwrap();
    let Ground::Plane { normal: n } = ground else {
        panic!("a slope is a plane: {ground:?}")
    };
    let tilt =
        UnitQuaternion::rotation_between(&Vector3::z(), &Vector3::new(n[0], n[1], n[2])).unwrap();
    let (t, a) = (angle.to_radians(), direction.to_radians());
    let down = [-t.cos() * a.cos(), -t.cos() * a.sin(), -t.sin()];
    (ground, cube_at(0.0, 0.0, tilt), down)
}

/// Largest distance (m) the cube's centre moves from where it is 0.5 s after the drop
/// over the next 5 s.
fn creep_on_slope<B: Backend>(backend: &B, angle: f64, direction: f64) -> f64 {
    let (ground, body, _) = slope_case(angle, direction);
    let mut w = backend.build_on(&body, &recommended(), &ground).unwrap();
    w.reset();
    steps(&mut w, 0.5);
    let c0 = w.com();
    let mut worst: f64 = 0.0;
    for _ in 0..(5.0 / w.timestep()).round() as usize {
        w.step().unwrap();
        worst = worst.max(distance(w.com(), c0));
    }
    eprintln!(
        "{}: moved at most {:.4} mm in 5 s on a {angle}° slope (terrain, towards {direction}°)",
        backend.name(),
        1e3 * worst
    );
    worst
}

#[test]
fn a_box_stays_put_on_a_20_degree_terrain_slope_in_both_engines() {
    for direction in [0.0, 45.0, 200.0] {
        let mj = creep_on_slope(&MujocoBackend, 20.0, direction);
        let ra = creep_on_slope(&RapierBackend::default(), 20.0, direction);
        assert!(mj <= 1e-3 && ra <= 1e-3, "{direction}°: {mj} {ra}");
    }
}

/// Measured and expected acceleration (m/s²) down the plane of the cube dropped on it.
fn slide_on_slope<B: Backend>(backend: &B, angle: f64, direction: f64) -> (f64, f64) {
    let (ground, body, down) = slope_case(angle, direction);
    let mut w = backend.build_on(&body, &recommended(), &ground).unwrap();
    w.reset();
    let path = path_along(&mut w, down);
    let name = format!("{} (terrain, towards {direction}°)", backend.name());
    acceleration_down(&(path, w.timestep()), angle, &name)
}

#[test]
fn a_box_slides_down_a_35_degree_terrain_slope_at_g_sin_minus_mu_cos_in_both_engines() {
    for direction in [0.0, 45.0, 200.0] {
        let (a, expected) = slide_on_slope(&RapierBackend::default(), 35.0, direction);
        assert!(
            relative_error(a, expected) < 0.05,
            "rapier {direction}°: {a} vs {expected}"
        );
        // MuJoCo: −3.3 % along the cube's faces, +0.0 % along its diagonal, but +7.1 %
        // sliding 20° off its faces (towards 200°): the sliding cube rocks on its edges
        // (rocking at up to 4 rad/s, contacts lost between steps). Not the terrain: the
        // same cube dropped on flat ground under gravity tilted the same way slides 4.4 %
        // too fast (6.9 % from 1 mm), and Rapier is exact on both. Bounded at 10 % there.
        let (a, expected) = slide_on_slope(&MujocoBackend, 35.0, direction);
        let bound = if direction == 200.0 { 0.10 } else { 0.05 };
        assert!(
            relative_error(a, expected) < bound,
            "mujoco {direction}°: {a} vs {expected}"
        );
    }
}

/// The rugged field of the checks below: 5 cm peak to valley, bumps 0.3 m apart, 5 cm grid.
fn rugged_ground() -> Ground {
    Terrain::Rugged {
        amplitude: 0.05,
        wavelength: 0.3,
        size: 4.0,
        resolution: 0.05,
        seed: 3,
    }
    .ground()
    .unwrap()
}

/// Where the cube is dropped on the field: (x, y, yaw in degrees).
const DROPS: [(f64, f64, f64); 6] = [
    (0.0, 0.0, 0.0),
    (0.37, -0.21, 0.0),
    (-0.52, 0.44, 30.0),
    (0.81, 0.93, 0.0),
    (-1.13, -0.71, 60.0),
    (1.4, -1.2, 15.0),
];

/// The cube dropped at (x, y) turned by `yaw` on the field: the deepest it sinks while it
/// lands and settles (2 s, 7 × 7 points a face), its gap to the ground at rest (41 × 41
/// points a face: 2 mm apart) and how far it moves over the next second (m).
fn rest_on_field<B: Backend>(
    backend: &B,
    ground: &Ground,
    (x, y, yaw): (f64, f64, f64),
) -> (f64, f64, f64)
where
    B::World: Probe,
{
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw.to_radians());
    let mut w = backend
        .build_on(&cube_at(x, y, turn), &recommended(), ground)
        .unwrap();
    w.reset();
    let mut deepest = f64::INFINITY;
    for _ in 0..(2.0 / w.timestep()).round() as usize {
        w.step().unwrap();
        deepest = deepest.min(ground_gap(&w, ground, 7));
    }
    let c0 = w.com();
    let mut moved: f64 = 0.0;
    for _ in 0..(1.0 / w.timestep()).round() as usize {
        w.step().unwrap();
        moved = moved.max(distance(w.com(), c0));
    }
    let gap = ground_gap(&w, ground, 41);
    eprintln!(
        "{} on the rugged field at ({x}, {y}), yaw {yaw}°: deepest {:.3} mm while landing, \
         at rest gap {:.3} mm, then moved {:.4} mm in 1 s",
        backend.name(),
        1e3 * deepest,
        1e3 * gap,
        1e3 * moved
    );
    (deepest, gap, moved)
}

#[test]
fn a_box_dropped_on_the_rugged_field_rests_on_it_in_both_engines() {
    let ground = rugged_ground();
    for (name, results) in [
        (
            "mujoco",
            DROPS.map(|d| rest_on_field(&MujocoBackend, &ground, d)),
        ),
        (
            "rapier",
            DROPS.map(|d| rest_on_field(&RapierBackend::default(), &ground, d)),
        ),
    ] {
        let gaps = results.map(|r| r.1);
        let lo = gaps.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = gaps.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let deepest = results.iter().map(|r| r.0).fold(f64::INFINITY, f64::min);
        let moved = results.iter().map(|r| r.2).fold(0.0, f64::max);
        eprintln!(
            "{name}: rest gap {:.3} … {:.3} mm over {} drops, deepest {:.3} mm, moved ≤ {:.4} mm",
            1e3 * lo,
            1e3 * hi,
            DROPS.len(),
            1e3 * deepest,
            1e3 * moved
        );
        // On it, not in it: within 1 mm of the surface at rest (measured −0.13…−0.01 mm),
        // never more than 3 mm into it while landing (MuJoCo −2.1 mm, Rapier −0.4 mm).
        assert!(lo > -1e-3 && hi < 1e-3, "{name}: {gaps:?}");
        assert!(deepest > -3e-3, "{name}: {deepest}");
        // At rest: MuJoCo ≤ 0.002 mm in the last second; Rapier creeps steadily on the
        // field's triangles (0.05–0.43 mm/s where the local slope is 3–12°, far below the
        // friction angle; 0.01 mm in 5 s on a 20° half-space), which this bounds.
        assert!(moved < 1e-3, "{name}: {moved}");
    }
}

/// The staircase of the check below: 5 cm steps (more than the cube's half height), the
/// first edge 0.3 m ahead along +x.
fn steps_ground() -> (Ground, f64) {
    let ground = Terrain::Steps {
        height: 0.05,
        depth: 0.25,
        start: 0.3,
        count: 3,
        direction: 0.0,
    }
    .ground()
    .unwrap();
    let Ground::Steps(boxes) = &ground else {
        panic!("steps are boxes: {ground:?}")
    };
    let edge = boxes[0].centre[0] - boxes[0].half[0];
    (ground, edge)
}

/// The cube settled 0.5 s at the start, then launched at `speed` (m/s) along +x into the
/// first step: how far (m) its front (its surface's largest x) gets past the step's edge
/// at most over the next 1.5 s and at the end, and its highest centre (m).
fn overshoot_at_step<B: Backend>(backend: &B, speed: f64) -> (f64, f64, f64)
where
    B::World: Probe,
{
    let (ground, edge) = steps_ground();
    let mut w = backend
        .build_on(&lone_cube(), &recommended(), &ground)
        .unwrap();
    w.reset();
    steps(&mut w, 0.5);
    w.push([speed, 0.0, 0.0]);
    let front = |w: &B::World| {
        cube_surface(w, 2)
            .iter()
            .map(|p| p.x - edge)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let (mut most, mut top) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    for _ in 0..(1.5 / w.timestep()).round() as usize {
        w.step().unwrap();
        most = most.max(front(&w));
        top = top.max(w.com()[2]);
    }
    let end = front(&w);
    eprintln!(
        "{}: launched at {speed} m/s into a 5 cm step: front {:.3} mm past its edge at most, \
         {:.3} mm at the end; centre at most {:.1} mm high",
        backend.name(),
        1e3 * most,
        1e3 * end,
        1e3 * top
    );
    (most, end, top)
}

#[test]
fn a_step_taller_than_half_the_box_stops_it_in_both_engines() {
    // 2 and 3 m/s reach the step at 1.2 and 2.5 m/s (μg = 4.9 m/s² over 0.26 m).
    for speed in [2.0, 3.0] {
        for (name, (most, end, top)) in [
            ("mujoco", overshoot_at_step(&MujocoBackend, speed)),
            (
                "rapier",
                overshoot_at_step(&RapierBackend::default(), speed),
            ),
        ] {
            // It reaches the step (the check is not empty), stays below its top (centre
            // under 5 + 4 cm) and ends at its face or rebounded from it (Rapier 1.3 mm
            // at 2 m/s). During the impact MuJoCo's soft
            // constraint gives way by millimetres, as it does under a landing cube
            // (its time constant, 8 ms, times the impact speed): 4.2 and 7.8 mm at 2 and
            // 3 m/s; Rapier 0.7 and 1.1 mm.
            let bound = if name == "mujoco" { 1e-2 } else { 2e-3 };
            assert!(
                most > -1e-3 && most < bound && end < 5e-4 && top < 0.05 + H,
                "{name} {speed} m/s: {most} {end} {top}"
            );
        }
    }
}

/// `module_poses` puts every module where the phenotype says at the drop (its design
/// posture lifted as a whole), in both engines, and its mass-weighted mean is the centre
/// of mass after a settle.
#[test]
fn module_poses_are_the_bodys_modules_in_both_engines() {
    let body = common::snake(3, Vector3::y(), 0.0, &[], 0.0, 0.0).1;
    let physics = PhysicsConfig::default();
    for engine in modevo::sim::Engine::ALL {
        let mut w = engine.backend().build(&body, &physics).unwrap();
        w.reset();
        let mut poses = vec![modevo::sim::Pose::default(); w.modules()];
        w.module_poses(&mut poses);
        let lift = poses[0].position[2] - body.modules[0].position.z;
        assert!(lift > 0.0, "{engine}: the drop lifts the body ({lift})");
        for (m, (pose, module)) in poses.iter().zip(&body.modules).enumerate() {
            let want = [
                module.position.x,
                module.position.y,
                module.position.z + lift,
            ];
            for k in 0..3 {
                assert!(
                    (pose.position[k] - want[k]).abs() < 1e-9,
                    "{engine}: module {m} at {:?}, the body says {want:?}",
                    pose.position
                );
            }
            let q = module.rotation;
            let want = [q.w, q.i, q.j, q.k];
            let dot: f64 = (0..4).map(|k| pose.quat[k] * want[k]).sum();
            assert!(
                dot.abs() > 1.0 - 1e-9,
                "{engine}: module {m} turned ({dot})"
            );
        }
        steps(&mut w, 0.5);
        w.module_poses(&mut poses);
        let total: f64 = body.modules.iter().map(|m| m.mass).sum();
        for (k, c) in w.com().into_iter().enumerate() {
            let mean: f64 = poses
                .iter()
                .zip(&body.modules)
                .map(|(p, m)| p.position[k] * m.mass)
                .sum::<f64>()
                / total;
            assert!(
                (mean - c).abs() < 1e-6,
                "{engine}: modules' mean {mean} vs centre of mass {c} along {k}"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// The MuJoCo-only analytic checks, made for each MuJoCo version: `mujoco22::…` on MuJoCo
// 2.2, `mujoco4::…` on the current MuJoCo (engine `mujoco-4`), with the same tolerances.

macro_rules! mujoco_checks {
    ($version:ident, $engine:ident) => {
        mod $version {
            #![allow(unused_imports)]
            use super::*;
            use modevo::sim::$engine::{MujocoBackend, MujocoWorld};

            /// The hanging pair in MuJoCo with the first cube welded to the world (no free joint).
            pub(crate) fn mujoco_rig(physics: &PhysicsConfig) -> MujocoWorld {
                let body = hanging_pair();
                let xml = mjcf::to_mjcf(&body, physics, "rig").unwrap();
                let welded = xml.replace("<freejoint name=\"root\"/>", "");
                assert_ne!(
                    xml, welded,
                    "the writer's free joint is where the rig expects it"
                );
                let mut w = MujocoWorld::from_mjcf(&welded, "rig", 2).unwrap();
                w.reset();
                w
            }

            pub(crate) fn mujoco_set_joint_speed(w: &mut MujocoWorld, speed: f64) {
                // Welded root: the hinge is the only DOF.
                w.data_mut().qvel_mut()[0] = speed;
            }

            #[test]
            fn mujoco_free_fall_matches_half_g_t_squared() {
                let w = MujocoBackend.build(&lone_cube(), &high_drop()).unwrap();
                assert!(free_fall(w) < 0.01);
            }

            #[test]
            fn mujoco_sliding_box_stops_after_v2_over_2_mu_g() {
                let w = MujocoBackend
                    .build(&lone_cube(), &PhysicsConfig::default())
                    .unwrap();
                let err = stopping_distance(w, |w| {
                    w.data_mut().qvel_mut()[0] = SLIDE_SPEED;
                });
                assert!(err < 0.05);
            }

            #[test]
            fn mujoco_sliding_robot_stops_after_v2_over_2_mu_g() {
                let w = MujocoBackend
                    .build(&sliding_pair(), &PhysicsConfig::default())
                    .unwrap();
                let err = stopping_distance(w, |w| {
                    w.data_mut().qvel_mut()[0] = SLIDE_SPEED;
                });
                assert!(err < 0.05);
            }

            #[test]
            fn mujoco_pendulum_period_matches_compound_pendulum() {
                let mut w = mujoco_rig(&frictionless());
                mujoco_set_joint_speed(&mut w, 0.5);
                assert!(pendulum_period(w) < 0.02);
            }

            #[test]
            fn mujoco_hinge_speed_decays_at_c_over_i() {
                let mut w = mujoco_rig(&damped());
                mujoco_set_joint_speed(&mut w, 1.0);
                assert!(decay_rate_error(w) < 0.05);
            }

            #[test]
            fn mujoco_soft_dry_friction_lets_a_joint_creep_below_the_threshold() {
                // MuJoCo's default frictionloss is a soft constraint: a sub-threshold torque still
                // turns the joint, slowly. Physically it should not move; this documents what the
                // "soft" friction model (the default, today's physics) does, rather than the physics.
                let a = creep(mujoco_rig(&sticky()));
                eprintln!("mujoco soft: 0.1 N·m against 0.2 N·m of dry friction: {a:.2e} rad in 1 s");
                assert!(a > 1e-3, "{a}");
            }

            #[test]
            fn mujoco_stick_dry_friction_holds_a_joint_below_the_threshold() {
                // Measured 1e-16 rad: noslip removes the soft constraint's creep.
                for damping in [0.0, 0.02] {
                    let a = creep(mujoco_rig(&stick(PhysicsConfig {
                        joint_damping: damping,
                        ..sticky()
                    })));
                    eprintln!("mujoco stick, damping {damping}: 0.1 N·m against 0.2 N·m: {a:.2e} rad in 1 s");
                    assert!(a.abs() <= 1e-3, "{a}");
                }
            }

            #[test]
            fn mujoco_stick_joint_above_the_threshold_turns_at_tau_minus_friction_over_damping() {
                assert!(steady_speed_error(mujoco_rig(&stick(sliding_joint()))) < 0.02);
                // The soft model meets this too: its creep matters below the threshold only.
                assert!(steady_speed_error(mujoco_rig(&sliding_joint())) < 0.02);
            }

            #[test]
            fn mujoco_stick_friction_brakes_a_spinning_hinge_in_the_analytic_time() {
                // Measured: 2 steps late (+12%). With noslip alone (MuJoCo's default solreffriction
                // 0.02 s) it takes +168% and still turns at 0.011 rad/s after twice the analytic time.
                let steps_off = stopping_time_error(mujoco_rig(&stick(braking())), |w| {
                    mujoco_set_joint_speed(w, 5.0)
                });
                assert!(steps_off <= 3.0, "{steps_off} steps off");
            }

            pub(crate) fn mujoco_on_slope(physics: &PhysicsConfig, slope_: Slope) -> (Vec<f64>, f64) {
                let flat = mjcf::to_mjcf(&lone_cube(), physics, "box").unwrap();
                let g = slope_.gravity();
                let slope = flat.replacen(
                    "gravity=\"0 0 -9.81\"",
                    &format!("gravity=\"{} {} {}\"", g[0], g[1], g[2]),
                    1,
                );
                assert_ne!(
                    flat, slope,
                    "the writer's gravity is where the test expects it"
                );
                let mut w = MujocoWorld::from_mjcf(&flat, "box", 1).unwrap();
                w.reset();
                steps(&mut w, 0.5);
                let mut s = MujocoWorld::from_mjcf(&slope, "box on a slope", 1).unwrap();
                s.transfer_from(&w.snapshot().unwrap()).unwrap();
                (slope_path(&mut s, slope_), s.timestep())
            }

            #[test]
            fn mujoco_soft_friction_lets_a_box_creep_down_a_gentle_slope() {
                // Documents the soft model (today's physics), as the joint creep test does: 9 mm
                // along x; along the diagonal its pyramidal cone holds only μ/√2 < tan 20°, and the
                // box slides away (1.3 m).
                let soft = PhysicsConfig::default();
                let d = slide(&mujoco_on_slope(&soft, GENTLE), "mujoco soft");
                assert!(d > 1e-3, "{d}");
                let d = slide(
                    &mujoco_on_slope(&soft, diagonal(GENTLE)),
                    "mujoco soft, diagonal",
                );
                assert!(d > 0.1, "{d}");
            }

            #[test]
            fn mujoco_stick_friction_holds_a_box_on_a_20_degree_slope() {
                // Measured 0.06 mm in either direction.
                let stick = stick(PhysicsConfig::default());
                for (s, name) in [
                    (GENTLE, "mujoco stick"),
                    (diagonal(GENTLE), "mujoco stick, diagonal"),
                ] {
                    let d = slide(&mujoco_on_slope(&stick, s), name);
                    assert!(d <= 1e-3, "{name}: {d}");
                }
            }

            #[test]
            fn mujoco_box_slides_down_a_30_degree_slope_at_g_sin_minus_mu_cos() {
                let stick = stick(PhysicsConfig::default());
                for (s, name) in [
                    (STEEP, "mujoco stick"),
                    (diagonal(STEEP), "mujoco stick, diagonal"),
                ] {
                    assert!(slope_acceleration_error(&mujoco_on_slope(&stick, s), name) < 0.05);
                }
                // The soft model's kinetic friction is right along x (its cone's axes) only.
                let soft = PhysicsConfig::default();
                assert!(slope_acceleration_error(&mujoco_on_slope(&soft, STEEP), "mujoco soft") < 0.05);
            }

            #[test]
            fn mujoco_stick_sliding_box_still_stops_after_v2_over_2_mu_g() {
                // Kinetic friction is unchanged by the stiffer friction rows.
                let w = MujocoBackend
                    .build(&lone_cube(), &stick(PhysicsConfig::default()))
                    .unwrap();
                let err = stopping_distance(w, |w| {
                    w.data_mut().qvel_mut()[0] = SLIDE_SPEED;
                });
                assert!(err < 0.05);
            }

            pub(crate) fn mujoco_limit_rig(physics: &PhysicsConfig) -> MujocoWorld {
                let xml = mjcf::to_mjcf(&limited_pair(), physics, "rig").unwrap();
                let welded = xml.replace("<freejoint name=\"root\"/>", "");
                let mut w = MujocoWorld::from_mjcf(&welded, "rig", 2).unwrap();
                w.reset();
                w
            }

        }
    };
}

mujoco_checks!(mujoco22, mujoco);
mujoco_checks!(mujoco4, mujoco4);
