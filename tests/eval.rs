//! The evaluation protocol on hand-made robots in MuJoCo (paper §3.2; docs/export.md,
//! "The protocol").

mod common;

use common::in_pool;

use modevo::control::Controller;
use modevo::eval::{drive, evaluate, Damage, Protocol, Robot, UNSTABLE_REM};
use modevo::sim::mujoco::MujocoBackend;
use modevo::sim::{Backend, World};
use nalgebra::Vector3;

fn robot((genome, body): (modevo::Genome, modevo::Phenotype)) -> Robot {
    Robot { genome, body }
}

#[test]
fn hand_set_snake_moves_forward_and_less_far_when_damaged() {
    let e = &evaluate(
        &MujocoBackend,
        &[robot(common::wave_snake())],
        &Protocol::default(),
    )[0];
    assert!(e.stable, "{:?}", e.note);
    assert!(e.dis > 0.05, "intact snake moved only {:.3} m", e.dis);
    assert_eq!(e.failures.len(), 4);
    for f in &e.failures {
        assert!(
            f.progress < e.dis,
            "joint {} failed yet progressed {:.3} ≥ dis {:.3}",
            f.joint,
            f.progress,
            e.dis
        );
    }
    let worst = e.failures.iter().map(|f| f.rem).fold(0.0, f64::max);
    let expect = if e.dis < 0.2 { 1.5 * worst } else { worst };
    assert!((e.rem - expect).abs() < 1e-12);
}

#[test]
fn failed_joint_gets_zero_torque_and_only_it() {
    let (genome, body) = common::wave_snake();
    let p = Protocol::default();
    let mut world = MujocoBackend.build(&body, &p.physics).unwrap();
    for failed in 0..world.joints() {
        world.reset();
        let mut ctrl = Controller::new(&genome, &body, p.limits(), &p.control);
        let mut nonzero = vec![0usize; world.joints()];
        let damage = Damage::passive(world.joints(), failed);
        drive(
            &mut world,
            &mut ctrl,
            &damage,
            2.0,
            p.control.rate,
            |w, torques| {
                let applied = w.data().actuator_force();
                for (j, (&t, &a)) in torques.iter().zip(applied).enumerate() {
                    assert_eq!(t, a, "actuator force = commanded torque");
                    if j == failed {
                        assert_eq!(a, 0.0, "failed joint {j} got torque {a}");
                    } else if a != 0.0 {
                        nonzero[j] += 1;
                    }
                }
            },
        )
        .unwrap();
        for (j, &n) in nonzero.iter().enumerate() {
            if j != failed {
                assert!(
                    n > 900,
                    "working joint {j} was driven in only {n} of 1000 steps"
                );
            }
        }
    }
}

#[test]
fn torque_stays_within_the_limit_and_the_motor_stops_at_5_rad_s() {
    // Two cubes in zero gravity, frictionless hinge about the chain axis (the faces turn
    // against each other without touching): the motor alone accelerates the joint.
    let (genome, body) = common::snake(2, Vector3::x(), 5.0, &[0.0, 0.5], 5.0, -5.0);
    let mut p = Protocol::default();
    p.physics.gravity = 0.0;
    p.physics.joint_damping = 0.0;
    p.physics.joint_friction = 0.0;
    let mut world = MujocoBackend.build(&body, &p.physics).unwrap();
    world.reset();
    let mut ctrl = Controller::new(&genome, &body, p.limits(), &p.control);
    let (mut max_torque, mut max_speed) = (0.0f64, 0.0f64);
    let mut speeds = [0.0];
    drive(
        &mut world,
        &mut ctrl,
        &Damage::none(1),
        0.25,
        p.control.rate,
        |w, t| {
            max_torque = max_torque.max(t[0].abs());
            w.joint_speeds(&mut speeds);
            max_speed = max_speed.max(speeds[0].abs());
        },
    )
    .unwrap();
    assert!(max_torque <= 1.75, "{max_torque}");
    assert!(
        max_speed <= 5.0,
        "joint reached {max_speed} rad/s under its own motor"
    );
    assert!(
        max_speed > 4.5,
        "the joint should approach 5 rad/s: {max_speed}"
    );
}

#[test]
fn torque_never_exceeds_the_limit_on_a_walking_snake() {
    let (genome, body) = common::wave_snake();
    let p = Protocol::default();
    let mut world = MujocoBackend.build(&body, &p.physics).unwrap();
    world.reset();
    let mut ctrl = Controller::new(&genome, &body, p.limits(), &p.control);
    let mut max_torque = 0.0f64;
    drive(
        &mut world,
        &mut ctrl,
        &Damage::none(4),
        3.0,
        p.control.rate,
        |w, _| {
            for a in w.data().actuator_force() {
                max_torque = max_torque.max(a.abs());
            }
        },
    )
    .unwrap();
    assert!(max_torque <= 1.75, "{max_torque}");
    assert!(
        max_torque > 1.0,
        "the snake's motors run hard: {max_torque}"
    );
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let phases = [0.3, -0.2, 0.7];
    let robots = vec![
        robot(common::wave_snake()),
        robot(common::snake(3, Vector3::z(), 2.0, &phases, 1.0, 0.5)),
        robot(common::snake(4, Vector3::x(), 1.0, &phases, 2.0, -0.5)),
        robot(common::snake(1, Vector3::y(), 1.0, &[], 1.0, 0.0)),
    ];
    let p = Protocol::default();
    let one = in_pool(1, || evaluate(&MujocoBackend, &robots, &p));
    let bits = |v: &[modevo::eval::Evaluation]| {
        v.iter()
            .map(|e| {
                let mut b = vec![e.dis.to_bits(), e.rem.to_bits()];
                b.extend(e.failures.iter().map(|f| f.progress.to_bits()));
                b
            })
            .collect::<Vec<_>>()
    };
    for threads in [2, 8] {
        let many = in_pool(threads, || evaluate(&MujocoBackend, &robots, &p));
        assert_eq!(bits(&one), bits(&many), "{threads} threads");
    }
}

#[test]
fn jointless_robot_gives_dis_0_and_rem_1_5() {
    let e = &evaluate(
        &MujocoBackend,
        &[robot(common::snake(1, Vector3::y(), 1.0, &[], 1.0, 0.0))],
        &Protocol::default(),
    )[0];
    assert!(e.stable);
    assert_eq!((e.dis, e.rem), (0.0, 1.5));
    assert!(e.failures.is_empty());
}

#[test]
fn instability_is_contained() {
    let mut p = Protocol::default();
    p.physics.joint_damping = -50.0; // absurd: joints that feed energy in
    let e = &evaluate(&MujocoBackend, &[robot(common::wave_snake())], &p)[0];
    assert!(!e.stable, "expected an instability: {e:?}");
    assert_eq!((e.dis, e.rem), (0.0, UNSTABLE_REM));
    assert!(e.note.is_some());
}
