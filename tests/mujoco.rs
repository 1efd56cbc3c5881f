//! The safe MuJoCo layer: loading, errors, instabilities, determinism.

mod common;

use common::cli::{assert_clean_failure, modevo};
use modevo::mujoco::{self, Data, Model, MujocoError, ObjectKind};
use std::path::Path;
use std::sync::Arc;

const SNAKE: &str = "benches/models/snake5.xml";

fn snake() -> Arc<Model> {
    Arc::new(Model::from_xml_file(Path::new(SNAKE)).expect("bench snake loads"))
}

#[test]
fn version_is_2_2() {
    mujoco::init().expect("libmujoco 2.2.2");
    assert_eq!(mujoco::version(), 222);
    assert_eq!(mujoco::version_string(), "2.2.2");
}

#[test]
fn loads_template_and_snake() {
    let scene = Model::from_xml_file(Path::new("mjcf_templates/scene.xml")).unwrap();
    assert_eq!(scene.nbody(), 1);
    let m = snake();
    assert_eq!((m.nbody(), m.njnt(), m.nu()), (6, 5, 4));
    assert_eq!(m.timestep(), 0.002);
    assert!(m.id(ObjectKind::Joint, "j3").is_ok());
    assert!(matches!(
        m.id(ObjectKind::Joint, "nope"),
        Err(MujocoError::NoSuchName { .. })
    ));
    // 5 cubes of 8 cm at 1000 kg/m³.
    assert!((m.total_mass() - 5.0 * 0.08f64.powi(3) * 1000.0).abs() < 1e-9);
}

#[test]
fn loads_from_string_like_from_file() {
    let xml = std::fs::read_to_string(SNAKE).unwrap();
    let m = Model::from_xml_str(&xml, "snake").unwrap();
    assert_eq!(m.nbody(), 6);
}

#[test]
fn malformed_mjcf_gives_mujocos_message() {
    let xml = "<mujoco>\n<worldbody>\n<geom type=\"box\" siz=\"1 1 1\"/>\n</worldbody>\n</mujoco>";
    let err = Model::from_xml_str(xml, "bad.xml").unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("bad.xml"), "{msg}");
    assert!(msg.contains("siz"), "names the bad attribute: {msg}");
    assert!(msg.contains("line 3"), "names the line: {msg}");
    let err = Model::from_xml_str("not xml at all <", "junk").unwrap_err();
    assert!(matches!(err, MujocoError::Load { .. }), "{err}");
}

/// The snake of benches/models with one attribute edited.
fn edited_snake(from: &str, to: &str) -> String {
    let xml = std::fs::read_to_string(SNAKE).unwrap();
    let edited = xml.replacen(from, to, 1);
    assert_ne!(xml, edited, "{from:?} is in {SNAKE}");
    edited
}

#[test]
fn unphysical_settings_are_refused_at_load_naming_setting_and_value() {
    // MuJoCo 2.2 compiles all of these; stepping them means nothing (or NaN).
    let cases = [
        ("timestep=\"0.002\"", "timestep=\"nan\"", "timestep = NaN"),
        ("timestep=\"0.002\"", "timestep=\"-1\"", "timestep = -1"),
        ("timestep=\"0.002\"", "timestep=\"0\"", "timestep = 0"),
        (
            "gravity=\"0 0 -9.81\"",
            "gravity=\"0 0 inf\"",
            "gravity = inf",
        ),
        (
            "frictionloss=\"0.2\"",
            "frictionloss=\"-0.2\"",
            "frictionloss = -0.2",
        ),
        (
            "frictionloss=\"0.2\"",
            "frictionloss=\"nan\"",
            "frictionloss = NaN",
        ),
        ("damping=\"0.02\"", "damping=\"nan\"", "damping = NaN"),
        ("<option ", "<option impratio=\"-1\" ", "impratio = -1"),
    ];
    for (from, to, needle) in cases {
        let err = Model::from_xml_str(&edited_snake(from, to), "edited.xml").unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, MujocoError::Load { .. }), "{msg}");
        assert!(
            msg.contains("edited.xml") && msg.contains(needle) && msg.contains("not physical"),
            "{to}: {msg}"
        );
    }
    // Friction, the geom's, is checked per geom and named.
    let xml = edited_snake(
        "friction=\"0.5 0.005 0.0001\"",
        "friction=\"-0.5 0.005 0.0001\"",
    );
    let msg = Model::from_xml_str(&xml, "edited.xml")
        .unwrap_err()
        .to_string();
    assert!(msg.contains("geom") && msg.contains("-0.5"), "{msg}");
    // Negative joint damping stays loadable: it is MuJoCo's way to provoke a blow-up in
    // the instability tests ([physics] configs refuse it).
    Model::from_xml_str(&edited_snake("damping=\"0.02\"", "damping=\"-50\""), "x").unwrap();
}

#[test]
fn sim_refuses_an_unphysical_timestep_with_exit_1() {
    let dir = tempfile::tempdir().unwrap();
    for value in ["nan", "-1"] {
        let path = dir.path().join(format!("timestep_{value}.xml"));
        let xml = edited_snake("timestep=\"0.002\"", &format!("timestep=\"{value}\""));
        std::fs::write(&path, xml).unwrap();
        let o = modevo(&["sim", path.to_str().unwrap(), "--seconds", "0.1"]);
        let needle = if value == "nan" {
            "timestep = NaN"
        } else {
            "timestep = -1"
        };
        assert_clean_failure(&o, needle);
        assert_clean_failure(&o, path.to_str().unwrap());
        assert!(o.stdout.is_empty(), "nothing is stepped");
    }
}

#[test]
fn missing_file_names_the_path() {
    let err = Model::from_xml_file(Path::new("/no/such/robot.xml")).unwrap_err();
    assert!(matches!(err, MujocoError::Read { .. }));
    assert!(err.to_string().contains("/no/such/robot.xml"), "{err}");
}

#[test]
fn runtime_error_is_an_err_and_the_process_goes_on() {
    let mut m = Model::clone(&snake());
    m.set_nstack(10); // far too small for one step
    let m = Arc::new(m);
    let mut d = Data::new(m).expect("allocation itself succeeds");
    let err = d.step().unwrap_err();
    match &err {
        MujocoError::Runtime(msg) => assert!(msg.to_lowercase().contains("stack"), "{msg}"),
        other => panic!("expected a runtime error, got {other}"),
    }
    // The same process then loads and steps a good model.
    let mut good = Data::new(snake()).unwrap();
    for _ in 0..100 {
        good.step().unwrap();
    }
    assert!(!good.instability().any());
    // And MuJoCo never wrote its log file.
    assert!(
        !Path::new("MUJOCO_LOG.TXT").exists(),
        "MuJoCo wrote MUJOCO_LOG.TXT"
    );
}

#[test]
fn injected_instability_is_reported() {
    let m = snake();
    let mut d = Data::new(m).unwrap();
    for _ in 0..10 {
        d.step().unwrap();
    }
    assert!(!d.instability().any());
    d.xfrc_applied_mut()[6] = 1e300; // a force of 1e300 N on the root body
    for _ in 0..5 {
        d.step().unwrap();
    }
    let inst = d.instability();
    assert!(inst.any(), "no instability flagged: {inst}");
    assert!(
        !Path::new("MUJOCO_LOG.TXT").exists(),
        "MuJoCo wrote MUJOCO_LOG.TXT"
    );
    d.reset();
    assert!(!d.instability().any(), "reset clears the counters");
}

fn trajectory(model: Arc<Model>) -> Vec<u64> {
    let mut d = Data::new(model).unwrap();
    let nu = d.model().nu();
    let mut out = Vec::new();
    for s in 0..2000 {
        for (i, c) in d.ctrl_mut().iter_mut().enumerate() {
            *c = 1.5 * ((s as f64) * 0.01 + i as f64).sin();
        }
        d.step().unwrap();
        out.extend(d.qpos().iter().map(|q| q.to_bits()));
    }
    assert_eq!(nu, 4);
    out
}

#[test]
fn trajectories_are_bit_identical_twice_and_across_threads() {
    let m = snake();
    let a = trajectory(m.clone());
    let b = trajectory(m.clone());
    assert_eq!(a, b);
    let (m1, m2) = (m.clone(), m.clone());
    let t1 = std::thread::spawn(move || trajectory(m1));
    let t2 = std::thread::spawn(move || trajectory(m2));
    assert_eq!(t1.join().unwrap(), a);
    assert_eq!(t2.join().unwrap(), a);
}

#[test]
fn snapshot_copy_branches_identically() {
    let m = snake();
    let mut d = Data::new(m.clone()).unwrap();
    for _ in 0..300 {
        d.step().unwrap();
    }
    let mut snap = Data::new(m.clone()).unwrap();
    snap.copy_from(&d);
    assert_eq!(snap.time(), d.time());
    let run = |d: &mut Data| {
        for _ in 0..300 {
            d.ctrl_mut()[0] = 1.0;
            d.step().unwrap();
        }
        d.qpos().to_vec()
    };
    let mut b1 = Data::new(m.clone()).unwrap();
    b1.copy_from(&snap);
    let mut b2 = Data::new(m).unwrap();
    b2.copy_from(&snap);
    assert_eq!(run(&mut b1), run(&mut b2));
    assert_eq!(b1.subtree_com(0), b2.subtree_com(0));
}

#[test]
fn state_snapshot_restores_the_future_exactly() {
    let m = snake();
    let mut d = Data::new(m.clone()).unwrap();
    for _ in 0..300 {
        d.step().unwrap();
    }
    let snap = d.snapshot().unwrap();
    let run = |d: &mut Data| {
        for s in 0..300 {
            d.ctrl_mut()[1] = (s as f64 * 0.05).sin();
            d.step().unwrap();
        }
        d.qpos().iter().map(|q| q.to_bits()).collect::<Vec<_>>()
    };
    let mut a = Data::new(m.clone()).unwrap();
    a.restore(&snap);
    let mut b = Data::new(m).unwrap();
    b.restore(&snap);
    let (ra, rb) = (run(&mut a), run(&mut b));
    assert_eq!(ra, rb);
    // Continuing the original run gives the same future as the restored copies.
    assert_eq!(run(&mut d), ra);
}
