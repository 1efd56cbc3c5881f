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

/// Writes `xml` as `name` in `dir` and runs `modevo sim` (and, where `render` is built,
/// `modevo render`) on it: both must refuse it with exit 1, a message naming the file and
/// every needle, and no panic. On MuJoCo 2.2 itself each of these crashes the process
/// (SIGSEGV) or compiles for minutes.
fn refused_by_sim_and_render(dir: &Path, name: &str, xml: &str, needles: &[&str]) {
    let path = dir.join(name);
    std::fs::write(&path, xml).unwrap();
    let p = path.to_str().unwrap();
    let out = dir.join("out.png");
    let runs = [
        modevo(&["sim", p, "--seconds", "0.01"]),
        modevo(&[
            "render",
            p,
            "--out",
            out.to_str().unwrap(),
            "--width",
            "32",
            "--height",
            "24",
        ]),
    ];
    for o in &runs {
        assert_clean_failure(o, name);
        for n in needles {
            assert_clean_failure(o, n);
        }
    }
}

const FLOOR_64K: &str = r#"<mujoco>
  <asset>
    <texture name="grid" type="2d" builtin="checker" width="65536" height="65536"/>
  </asset>
  <worldbody><geom type="plane" size="1 1 0.1"/></worldbody>
</mujoco>"#;

#[test]
fn a_texture_too_large_for_mujoco_is_refused_naming_element_and_attribute() {
    let dir = tempfile::tempdir().unwrap();
    refused_by_sim_and_render(
        dir.path(),
        "floor.xml",
        FLOOR_64K,
        &[
            "<texture name=\"grid\"> (line 3)",
            "width×height = 65536×65536",
            "exceeds modevo's limit of 16777216",
        ],
    );
    let huge = FLOOR_64K.replace("65536", "99999999999");
    refused_by_sim_and_render(
        dir.path(),
        "floor2.xml",
        &huge,
        &["99999999999×99999999999"],
    );
    // A builtin cube has six width² faces whatever its height: 46341 × 16 crashed MuJoCo.
    let cube = FLOOR_64K.replace("type=\"2d\"", "type=\"cube\"").replace(
        "width=\"65536\" height=\"65536\"",
        "width=\"46341\" height=\"16\"",
    );
    refused_by_sim_and_render(
        dir.path(),
        "cube.xml",
        &cube,
        &["6 faces × width² = 6×46341²"],
    );
    let small_cube = cube.replace("46341", "1024");
    Model::from_xml_str(&small_cube, "small cube").unwrap();
    let fine = FLOOR_64K.replace("65536", "2048");
    Model::from_xml_str(&fine, "fine").unwrap();
}

#[test]
fn a_texture_in_an_included_file_is_checked_and_the_message_names_that_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("assets.xml"),
        FLOOR_64K.replace(
            "<worldbody><geom type=\"plane\" size=\"1 1 0.1\"/></worldbody>",
            "",
        ),
    )
    .unwrap();
    std::fs::write(
        d.join("middle.xml"),
        "<mujoco><include file=\"assets.xml\"/></mujoco>",
    )
    .unwrap();
    refused_by_sim_and_render(
        d,
        "main.xml",
        "<mujoco><include file=\"middle.xml\"/><worldbody/></mujoco>",
        &["assets.xml", "<texture name=\"grid\">"],
    );
}

#[test]
fn a_height_field_too_large_is_refused_in_the_xml_and_in_its_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let xml = r#"<mujoco><asset><hfield name="terrain" nrow="65536" ncol="65536" size="1 1 1 1"/></asset><worldbody/></mujoco>"#;
    refused_by_sim_and_render(
        d,
        "hf.xml",
        xml,
        &["<hfield name=\"terrain\">", "nrow×ncol = 65536×65536"],
    );
    // MuJoCo's own binary format: int32 nrow, ncol, then the floats. An 8-byte header
    // claiming 65536 × 65536 passes MuJoCo 2.2's size check (4·nrow·ncol wraps to 0).
    let mut header = 65536i32.to_le_bytes().to_vec();
    header.extend(65536i32.to_le_bytes());
    std::fs::write(d.join("terrain.bin"), header).unwrap();
    let xml = r#"<mujoco><asset><hfield name="terrain" file="terrain.bin" size="1 1 1 1"/></asset><worldbody/></mujoco>"#;
    refused_by_sim_and_render(
        d,
        "hf_file.xml",
        xml,
        &["file \"terrain.bin\" holds 65536×65536 points"],
    );
}

#[test]
fn a_mesh_face_past_its_vertices_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let xml = r#"<mujoco><asset><mesh name="tet" vertex="0 0 0 1 0 0 0 1 0 0 0 1" face="0 1 2147483647"/></asset>
<worldbody><geom type="mesh" mesh="tet"/></worldbody></mujoco>"#;
    refused_by_sim_and_render(
        dir.path(),
        "mesh.xml",
        xml,
        &[
            "<mesh name=\"tet\">",
            "face names vertex 2147483647",
            "4 vertices",
        ],
    );
    // A flat point set: qhull would fill stderr with pages of diagnostics.
    let flat = xml
        .replace("0 0 1\"", "1 1 0\"")
        .replace(" face=\"0 1 2147483647\"", "");
    refused_by_sim_and_render(dir.path(), "flat.xml", &flat, &["do not span a volume"]);
    let fine = xml.replace("2147483647", "3");
    Model::from_xml_str(&fine, "tet").unwrap();
}

#[test]
fn counts_that_make_mujocos_compiler_run_for_minutes_are_refused() {
    let cases = [
        (
            "<mujoco><size nkey=\"100000\"/><worldbody/></mujoco>".to_owned(),
            "nkey = 100000 exceeds modevo's limit of 10000",
        ),
        (
            "<mujoco><worldbody><body><composite type=\"particle\" count=\"30 30 30\" spacing=\"0.01\"><geom size=\"0.001\"/></composite></body></worldbody></mujoco>".to_owned(),
            "makes 27000 bodies",
        ),
        (
            format!(
                "<mujoco><worldbody>{}</worldbody></mujoco>",
                "<geom size=\"0.1\"/>".repeat(10_001)
            ),
            "more than modevo's limit of 10000 <geom> elements",
        ),
        (
            format!(
                "<mujoco><worldbody>{}{}</worldbody></mujoco>",
                "<body>".repeat(120),
                "</body>".repeat(120)
            ),
            "elements nest 101 deep",
        ),
        (
            "<mujoco><option timestep=\"1e-300\"/><worldbody/></mujoco>".to_owned(),
            "timestep = 1e-300 s is below modevo's limit",
        ),
        (
            "<mujoco><option iterations=\"1000000000\" tolerance=\"0\"/><worldbody/></mujoco>".to_owned(),
            "iterations = 1000000000 exceeds",
        ),
        (
            "<mujoco><visual><quality shadowsize=\"1000000\"/></visual><worldbody/></mujoco>".to_owned(),
            "shadowsize = 1000000 exceeds",
        ),
    ];
    for (xml, needle) in cases {
        let err = Model::from_xml_str(&xml, "big.xml").unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, MujocoError::Refused { .. }), "{msg}");
        assert!(
            msg.starts_with("big.xml: <") && msg.contains(needle),
            "{msg}"
        );
    }
}

#[test]
fn sim_refuses_endless_seconds_and_timesteps_naming_the_flag() {
    for (flag, value, needle) in [
        ("--seconds", "1e308", "--seconds must be at most 3600"),
        ("--seconds", "1e5", "--seconds must be at most 3600"),
        ("--timestep", "1e-300", "--timestep must be at least"),
        ("--timestep", "1e-7", "--timestep must be at least"),
    ] {
        let o = modevo(&["sim", SNAKE, flag, value]);
        assert_clean_failure(&o, needle);
        assert!(o.stdout.is_empty(), "nothing is stepped");
    }
}

#[test]
fn mujocos_multi_line_messages_become_one_paragraph() {
    let msg = Model::from_xml_str(
        "<mujoco>\n<worldbody>\n<geom siz=\"1\"/>\n</worldbody>\n</mujoco>",
        "x.xml",
    )
    .unwrap_err()
    .to_string();
    assert!(!msg.contains('\n'), "{msg}");
    assert!(msg.contains("siz") && msg.contains("line 3"), "{msg}");
}
