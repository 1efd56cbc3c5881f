//! The safe layer over the pinned MuJoCo alone: loading, errors, stepping, determinism.

use modevo_mujoco4::{self as mujoco, Data, Model, MujocoError, ObjectKind};
use std::path::Path;
use std::sync::Arc;

const ROBOT: &str = include_str!("robot.xml");

fn robot() -> Arc<Model> {
    Arc::new(Model::from_xml_str(ROBOT, "robot.xml").expect("the robot compiles"))
}

/// The control of step `s`: a slow sine on the one motor.
fn control(s: usize) -> f64 {
    1.5 * (s as f64 * 0.01).sin()
}

#[test]
fn library_is_the_pinned_version() {
    mujoco::init().expect("the pinned MuJoCo loads");
    assert_eq!(mujoco::version_string().unwrap(), mujoco::PINNED_VERSION);
    assert_eq!(mujoco::version().unwrap(), mujoco::EXPECTED_VERSION);
    let path = mujoco::library_path();
    assert!(
        path.file_name().unwrap().to_string_lossy()
            == format!("libmujoco.so.{}", mujoco::PINNED_VERSION),
        "{}",
        path.display()
    );
}

#[test]
fn loads_the_robot_with_the_writers_names() {
    let m = robot();
    assert_eq!((m.nbody(), m.njnt(), m.nu(), m.na()), (3, 2, 1, 0));
    assert_eq!(
        (m.nq(), m.nv(), m.nsensor(), m.nsensordata()),
        (8, 7, 11, 25)
    );
    assert_eq!(m.timestep(), 0.002);
    assert_eq!(m.gravity(), [0.0, 0.0, -9.81]);
    let hinge = m.id(ObjectKind::Joint, "m1_hinge").unwrap();
    assert_eq!(m.joint_dof_adr(hinge), 6, "after the free joint's 6 dofs");
    assert_eq!(m.joint_qpos_adr(hinge), 7);
    assert_eq!(
        m.name(ObjectKind::Joint, hinge).as_deref(),
        Some("m1_hinge")
    );
    assert_eq!(m.sensor("m1_jpos").unwrap(), (0, 1));
    assert_eq!(m.sensor("m0_quat").unwrap(), (3, 4));
    assert_eq!(m.sensor("m1_touch").unwrap(), (24, 1));
    assert!(matches!(
        m.id(ObjectKind::Sensor, "m2_quat"),
        Err(MujocoError::NoSuchName { kind: "sensor", .. })
    ));
    assert_eq!(m.id(ObjectKind::Actuator, "m1_motor").unwrap(), 0);
    let floor = m.id(ObjectKind::Geom, "floor").unwrap();
    assert_eq!(m.geom_body(floor), 0);
    assert!(m.geom_radius(m.id(ObjectKind::Geom, "m0_box").unwrap()) > 0.04);
    // Two cubes of 8 cm at 1000 kg/m³.
    assert!((m.total_mass() - 2.0 * 0.08f64.powi(3) * 1000.0).abs() < 1e-9);
    assert_eq!(m.body_masses().len(), 3);
    let c = Model::clone(&m);
    assert_eq!(c.nsensordata(), 25);
}

#[test]
fn the_robot_falls_lands_and_is_driven() {
    let m = robot();
    let mut d = Data::new(m.clone()).unwrap();
    d.forward().unwrap();
    assert_eq!(d.body_position(1), [0.0, 0.0, 0.3]);
    assert_eq!(d.body_quat(1), [1.0, 0.0, 0.0, 0.0]);
    let (touch, _) = m.sensor("m0_touch").unwrap();
    assert_eq!(d.sensordata()[touch], 0.0, "in the air");
    for s in 0..1000 {
        d.ctrl_mut()[0] = control(s);
        d.step().unwrap();
    }
    assert!((d.time() - 2.0).abs() < 1e-9);
    assert!(!d.instability().any(), "{}", d.instability());
    assert!(d.contact_count() > 0, "on the floor");
    let z = d.body_position(1)[2];
    assert!((0.035..0.06).contains(&z), "resting on the floor: z = {z}");
    assert!(
        d.sensordata()[touch] > 0.0,
        "the root's touch sensor feels the floor"
    );
    assert!(d.sensordata().iter().all(|x| x.is_finite()));
    let (jtrq, _) = m.sensor("m1_jtrq").unwrap();
    assert_eq!(d.sensordata()[jtrq], d.actuator_force()[0]);
    assert_eq!(d.actuator_force()[0], control(999));
    let com = d.subtree_com(0);
    assert!(com.iter().all(|x| x.is_finite()) && com[2] > 0.0);
    // The mass matrix solve: M⁻¹ has a positive diagonal; qvel of the hinge can be nudged.
    let nv = m.nv();
    let hinge = m.joint_dof_adr(m.id(ObjectKind::Joint, "m1_hinge").unwrap());
    let (mut x, mut y) = (vec![0.0; nv], vec![0.0; nv]);
    y[hinge] = 1.0;
    d.solve_mass(&mut x, &y);
    assert!(x[hinge] > 0.0 && x[hinge].is_finite(), "{x:?}");
    let before = d.qvel()[hinge];
    d.qvel_mut()[hinge] += 0.5;
    assert_eq!(d.qvel()[hinge], before + 0.5);
    d.reset();
    assert_eq!(d.time(), 0.0);
    assert_eq!(d.qpos()[2], 0.3);
    assert!(d.qvel().iter().all(|v| *v == 0.0));
}

/// qpos bits of `steps` steps of `d` under [`control`], from step number `from`.
fn run(d: &mut Data, from: usize, steps: usize) -> Vec<u64> {
    let mut out = Vec::new();
    for s in from..from + steps {
        d.ctrl_mut()[0] = control(s);
        d.step().unwrap();
        out.extend(d.qpos().iter().chain(d.sensordata()).map(|q| q.to_bits()));
    }
    out
}

#[test]
fn snapshot_restore_is_bit_identical() {
    let m = robot();
    let mut d = Data::new(m.clone()).unwrap();
    run(&mut d, 0, 300); // mid-fall into first contacts
    let snap = d.snapshot().unwrap();
    assert_eq!(snap.time(), d.time());
    assert!(Arc::ptr_eq(snap.model_arc(), &m));
    let original = run(&mut d, 300, 700);
    // Restoring the same data, a fresh data, and a data on another thread all replay it.
    d.restore(&snap);
    assert_eq!(run(&mut d, 300, 700), original);
    let mut fork = Data::new(snap.model_arc().clone()).unwrap();
    fork.restore(&snap);
    assert_eq!(run(&mut fork, 300, 700), original);
    let snap = Arc::new(snap);
    let threads: Vec<_> = (0..2)
        .map(|_| {
            let snap = snap.clone();
            std::thread::spawn(move || {
                let mut d = Data::new(snap.model_arc().clone()).unwrap();
                d.restore(&snap);
                run(&mut d, 300, 700)
            })
        })
        .collect();
    for t in threads {
        assert_eq!(t.join().unwrap(), original);
    }
    // Two runs from scratch agree too.
    let mut a = Data::new(m.clone()).unwrap();
    let mut b = Data::new(m).unwrap();
    assert_eq!(run(&mut a, 0, 500), run(&mut b, 0, 500));
}

#[test]
fn state_transfers_to_another_model_of_the_same_robot() {
    let m = robot();
    let mut d = Data::new(m.clone()).unwrap();
    run(&mut d, 0, 400);
    let snap = d.snapshot().unwrap();
    let original = run(&mut d, 400, 200);
    // The same robot compiled again (another mjModel) continues the same trajectory.
    let other = robot();
    let mut t = Data::new(other).unwrap();
    t.transfer_state(&snap).unwrap();
    assert_eq!(t.time(), snap.time());
    assert_eq!(run(&mut t, 400, 200), original);
    // A model of another size is refused.
    let single = Arc::new(
        Model::from_xml_str(
            "<mujoco><worldbody><body><freejoint/><geom size=\"0.1\"/></body></worldbody></mujoco>",
            "single",
        )
        .unwrap(),
    );
    let mut s = Data::new(single).unwrap();
    assert!(matches!(
        s.transfer_state(&snap),
        Err(MujocoError::Runtime(_))
    ));
}

#[test]
fn compile_errors_carry_mujocos_message() {
    let xml = "<mujoco>\n<worldbody>\n<geom type=\"box\" siz=\"1 1 1\"/>\n</worldbody>\n</mujoco>";
    let err = Model::from_xml_str(xml, "bad.xml").unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, MujocoError::Load { .. }), "{msg}");
    assert!(msg.contains("bad.xml"), "{msg}");
    assert!(msg.contains("siz"), "names the bad attribute: {msg}");
    assert!(msg.contains("line 3"), "names the line: {msg}");
    assert!(!msg.contains('\n'), "one paragraph: {msg}");
    let err = Model::from_xml_str("not xml at all <", "junk").unwrap_err();
    assert!(matches!(err, MujocoError::Load { .. }), "{err}");
    // A compiler (not parser) error: an actuator on a joint that does not exist.
    let err = Model::from_xml_str(
        &ROBOT.replace(
            "joint=\"m1_hinge\"/>\n  </actuator>",
            "joint=\"nope\"/>\n  </actuator>",
        ),
        "robot.xml",
    )
    .unwrap_err();
    assert!(err.to_string().contains("nope"), "{err}");
    // MuJoCo compiles these; this layer refuses them, as crates/mujoco22 does.
    for (to, needle) in [
        ("timestep=\"nan\"", "timestep = NaN"),
        ("timestep=\"-1\"", "timestep = -1"),
        ("timestep=\"0\"", "timestep = 0"),
    ] {
        let err = Model::from_xml_str(&ROBOT.replacen("timestep=\"0.002\"", to, 1), "edited.xml")
            .unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains(needle) && msg.contains("not physical"),
            "{msg}"
        );
    }
    let err = Model::from_xml_file(Path::new("/no/such/robot.xml")).unwrap_err();
    assert!(matches!(err, MujocoError::Read { .. }), "{err}");
    assert!(err.to_string().contains("/no/such/robot.xml"), "{err}");
    // The process goes on compiling good models.
    robot();
}

#[test]
fn files_beside_the_mjcf_come_from_memory() {
    // A 3 × 2 height field in MuJoCo's binary format: nrow, ncol (int32), then floats.
    let mut bin = Vec::new();
    for v in [3i32, 2] {
        bin.extend(v.to_le_bytes());
    }
    for h in [0.0f32, 0.5, 1.0, 0.0, 0.5, 1.0] {
        bin.extend(h.to_le_bytes());
    }
    let xml =
        "<mujoco><asset><hfield name=\"t\" file=\"terrain.bin\" size=\"1 1 0.2 0.1\"/></asset>\
               <worldbody><geom name=\"ground\" type=\"hfield\" hfield=\"t\"/>\
               <body pos=\"0 0 1\"><freejoint/><geom size=\"0.05\"/></body></worldbody></mujoco>";
    let files = vec![("terrain.bin".to_owned(), bin.clone())];
    let m = Arc::new(Model::from_xml_str_with_files(xml, &files, "terrain").unwrap());
    let mut d = Data::new(m).unwrap();
    for _ in 0..600 {
        d.step().unwrap();
    }
    let z = d.body_position(1)[2];
    assert!(
        z > 0.05 && z < 0.5,
        "the ball rests on the height field: z = {z}"
    );
    let err = Model::from_xml_str_with_files(xml, &[], "terrain").unwrap_err();
    assert!(err.to_string().contains("terrain.bin"), "{err}");
    let twice = vec![files[0].clone(), files[0].clone()];
    let err = Model::from_xml_str_with_files(xml, &twice, "terrain").unwrap_err();
    assert!(err.to_string().contains("twice"), "{err}");
}

#[test]
fn runtime_error_is_an_err_and_the_process_goes_on() {
    let mut m = Model::clone(&robot());
    m.set_arena_bytes(1000); // far too small for one step
    let mut d = Data::new(Arc::new(m)).expect("allocation itself succeeds");
    let err = d.step().unwrap_err();
    match &err {
        MujocoError::Runtime(msg) => {
            let msg = msg.to_lowercase();
            assert!(msg.contains("memory") || msg.contains("stack"), "{msg}");
        }
        other => panic!("expected a runtime error, got {other}"),
    }
    assert_eq!(d.time(), 0.0, "the data was reset");
    // Again, and then the same process steps a good model.
    assert!(d.step().is_err());
    let mut good = Data::new(robot()).unwrap();
    run(&mut good, 0, 200);
    assert!(!good.instability().any());
    assert!(
        !Path::new("MUJOCO_LOG.TXT").exists(),
        "MuJoCo wrote MUJOCO_LOG.TXT"
    );
}

#[test]
fn instability_is_counted_and_its_warning_recorded() {
    let mut d = Data::new(robot()).unwrap();
    run(&mut d, 0, 10);
    assert!(!d.instability().any());
    let _ = Data::take_warning_text();
    d.xfrc_applied_mut()[6] = 1e300; // a force of 1e300 N on the root body
    for _ in 0..5 {
        d.step().unwrap();
    }
    let inst = d.instability();
    assert!(inst.any(), "no instability flagged: {inst}");
    let text = Data::take_warning_text().expect("the warning reached the handler");
    assert!(text.contains("Nan, Inf or huge value"), "{text}");
    assert!(
        !Path::new("MUJOCO_LOG.TXT").exists(),
        "MuJoCo wrote MUJOCO_LOG.TXT"
    );
    d.clear_warnings();
    assert!(!d.instability().any());
    d.reset();
    assert!(!d.instability().any(), "reset clears the counters");
}
