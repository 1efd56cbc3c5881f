//! Damage modes beyond the paper: each does what it says on a hand-made robot.

mod common;

use modevo::control::{Controller, ModuleReading};
use modevo::eval::{drive, evaluate, Damage, Failure, FailureMode, Protocol, Robot};
use modevo::mujoco::Model;
use modevo::sim::mujoco::MujocoBackend;
use modevo::sim::{Backend, World};
use nalgebra::Vector3;

fn snake() -> Robot {
    let (genome, body) = common::wave_snake();
    Robot { genome, body }
}

fn settled_world(r: &Robot, p: &Protocol) -> modevo::sim::mujoco::MujocoWorld {
    let mut w = MujocoBackend.build(&r.body, &p.physics).unwrap();
    w.reset();
    for _ in 0..500 {
        w.step().unwrap();
    }
    w
}

#[test]
fn locked_joint_keeps_its_angle() {
    let r = snake();
    let p = Protocol::default();
    let w = settled_world(&r, &p);
    let snap = w.snapshot().unwrap();
    let mut readings = vec![ModuleReading::default(); 5];
    w.read_sensors(&mut readings);
    let j = 2;
    let angle = readings[j + 1].joint_angle;
    let mut locked = MujocoBackend
        .build_locked(&r.body, &p.physics, &[(j, angle)])
        .unwrap();
    locked.transfer_from(&snap).unwrap();
    let mut ctrl = Controller::new(&r.genome, &r.body, p.limits(), &p.control);
    let (mut worst, mut others_moved) = (0.0f64, 0.0f64);
    let damage = Damage::of(
        &Failure {
            mode: FailureMode::Locked,
            joints: vec![j],
        },
        4,
        0.5,
    );
    assert_eq!(
        damage.torque_scale[j], 0.0,
        "a seized joint's motor is dead"
    );
    drive(
        &mut locked,
        &mut ctrl,
        &damage,
        3.0,
        p.control.rate,
        |w, _| {
            let mut rd = vec![ModuleReading::default(); 5];
            w.read_sensors(&mut rd);
            worst = worst.max((rd[j + 1].joint_angle - angle).abs());
            others_moved = others_moved.max((rd[1].joint_angle - readings[1].joint_angle).abs());
        },
    )
    .unwrap();
    assert!(worst < 0.005, "locked joint drifted by {worst} rad");
    assert!(
        others_moved > 0.2,
        "the other joints still move: {others_moved}"
    );
}

#[test]
fn limb_loss_removes_exactly_the_subtree() {
    let r = snake();
    // Joint 1 moves module 2; modules 2, 3, 4 go.
    let reduced = r.body.without_subtrees(&[2]);
    assert_eq!(reduced.modules.len(), 2);
    assert_eq!(reduced.joints.len(), 1);
    let lost: f64 = [2, 3, 4].iter().map(|&m| r.body.modules[m].mass).sum();
    assert!((reduced.total_mass() - (r.body.total_mass() - lost)).abs() < 1e-12);
    let xml = modevo::mjcf::to_mjcf(&reduced, &Protocol::default().physics, "reduced").unwrap();
    let m = Model::from_xml_str(&xml, "reduced").unwrap();
    assert_eq!(m.nbody(), 3);
    assert!((m.total_mass() - reduced.total_mass()).abs() < 1e-9);
    // A branching body: remove one branch of the quadruped, keep the rest intact.
    let q = modevo::phenotype::develop(
        &modevo::genome::examples::quadruped_genome(),
        &Default::default(),
    );
    let leg = q
        .modules
        .iter()
        .position(|m| m.depth == 1 && m.children.len() == 1)
        .unwrap();
    let sub = q.subtree(leg);
    let cut = q.without_subtrees(&[leg]);
    assert_eq!(cut.modules.len(), q.modules.len() - sub.len());
    for (k, m) in cut.modules.iter().enumerate().skip(1) {
        assert_eq!(m.joint, Some(k - 1), "module m has joint m - 1");
        assert_eq!(cut.joints[k - 1].child, k);
        assert!(m.parent.unwrap() < k);
    }
}

#[test]
fn weak_scales_torque_and_sensor_loss_zeroes_one_module() {
    let r = snake();
    let p = Protocol::default();
    let w = settled_world(&r, &p);
    let snap = w.snapshot().unwrap();
    let torques = |damage: &Damage| {
        let mut w = modevo::sim::mujoco::MujocoWorld::fork(&snap).unwrap();
        let mut ctrl = Controller::new(&r.genome, &r.body, p.limits(), &p.control);
        let mut all = Vec::new();
        drive(&mut w, &mut ctrl, damage, 0.02, p.control.rate, |_, t| {
            all.push(t.to_vec())
        })
        .unwrap();
        all
    };
    let intact = torques(&Damage::none(4));
    let weak = torques(&Damage::of(
        &Failure {
            mode: FailureMode::Weak,
            joints: vec![1],
        },
        4,
        0.5,
    ));
    // The first step starts from the same state: joint 1 gets exactly half, others equal.
    assert_eq!(weak[0][1], 0.5 * intact[0][1]);
    assert_ne!(intact[0][1], 0.0);
    for j in [0, 2, 3] {
        assert_eq!(weak[0][j], intact[0][j]);
    }
    // Sensor loss of module 3 (joint 2): its readings are zero, nobody else's.
    let d = Damage::of(
        &Failure {
            mode: FailureMode::SensorLoss,
            joints: vec![2],
        },
        4,
        0.5,
    );
    assert_eq!(d.blind, vec![3]);
    assert_eq!(d.torque_scale, vec![1.0; 4]);
}

#[test]
fn sensor_loss_changes_what_a_sensing_controller_does() {
    // A snake whose module 3 amplitude comes from its joint angle sensor.
    let (mut genome, body) = common::wave_snake();
    genome.nodes[3].sensors[0] = modevo::genome::SensorChannel::GravityZ;
    genome.nodes[3].controller.layers[0].weights[10] = 3.0; // amplitude ← slot 0
    let robot = Robot { genome, body };
    let mut p = Protocol::default();
    p.eval.duration = 2.0;
    p.eval.failure_modes = vec![FailureMode::SensorLoss];
    let e = &evaluate(&MujocoBackend, &[robot], &p)[0];
    assert_eq!(e.failures.len(), 4);
    assert!(e.failures.iter().all(|f| f.mode == FailureMode::SensorLoss));
    // Only module 3's loss changes anything: the others read sensors nobody uses.
    let moved = |k: usize| {
        (e.failures[k].final_xy[0] - e.intact_final[0]).abs()
            + (e.failures[k].final_xy[1] - e.intact_final[1]).abs()
    };
    assert_eq!(moved(0), 0.0);
    assert_eq!(moved(1), 0.0);
    assert_eq!(moved(3), 0.0);
    assert!(moved(2) > 0.0, "blinding module 3 must change its motion");
}

#[test]
fn pairs_run_c_n_2_failures() {
    let r = snake();
    let mut p = Protocol::default();
    p.eval.duration = 0.5;
    p.eval.pairs = true;
    let e = &evaluate(&MujocoBackend, &[r], &p)[0];
    assert_eq!(e.failures.len(), 4 + 6);
    let pairs: Vec<Vec<usize>> = e.failures[4..].iter().map(|f| f.joints.clone()).collect();
    assert_eq!(
        pairs,
        vec![
            vec![0, 1],
            vec![0, 2],
            vec![0, 3],
            vec![1, 2],
            vec![1, 3],
            vec![2, 3]
        ]
    );
}

#[test]
fn paper_objectives_unchanged_by_other_modes() {
    let robots = vec![snake(), {
        let (genome, body) = common::snake(3, Vector3::z(), 2.0, &[0.3, -0.2, 0.7], 1.0, 0.5);
        Robot { genome, body }
    }];
    let paper = Protocol::default();
    let base = evaluate(&MujocoBackend, &robots, &paper);
    let mut all = Protocol::default();
    all.eval.failure_modes = FailureMode::ALL.to_vec();
    all.eval.pairs = true;
    let rich = evaluate(&MujocoBackend, &robots, &all);
    for (b, r) in base.iter().zip(&rich) {
        assert_eq!(
            b.dis.to_bits(),
            r.dis.to_bits(),
            "the intact run is the same"
        );
        let n = b.failures.len();
        for (x, y) in b.failures.iter().zip(&r.failures[..n]) {
            assert_eq!(y.mode, FailureMode::Passive);
            assert_eq!(
                x.final_xy.map(f64::to_bits),
                y.final_xy.map(f64::to_bits),
                "passive runs bit-identical"
            );
        }
        assert!(
            r.rem >= b.rem,
            "more failures can only raise the worst remaining distance"
        );
        assert!(r
            .failures
            .iter()
            .all(|f| f.final_xy.iter().all(|v| v.is_finite())));
    }
}
