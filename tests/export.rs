//! The exported robot (`robot.xml` + `controller.json`, docs/export.md) can be driven from
//! the files alone: its numbers read back exactly, the reference driver
//! python/modevo_drive.py (Python `mujoco`, current MuJoCo) reproduces modevo's runs, its
//! controller gives modevo's torques bit for bit on MuJoCo 2.2.2 states, the whole driver
//! on MuJoCo 2.2.2's Python package gives `modevo eval --json` bit for bit under the robust
//! protocol (replicates and their aggregate, stated in controller.json), `eval --json` and
//! `--trajectory` name their fields and runs, and every `docs/*.md` that a doc or an
//! emitted file names exists.

use modevo::control::Controller;
use modevo::eval::{drive, evaluate_with, Damage, EvalConfig, Protocol, Robot};
use modevo::export::{export_robot_with_protocol, CONTROLLER_FORMAT_VERSION};
use modevo::genome::examples::{quadruped_genome, snake_genome};
use modevo::genome::{Genome, GenomeParams};
use modevo::mujoco::Model;
use modevo::phenotype::{develop, DevelopConfig, Phenotype};
use modevo::physics::PhysicsConfig;
use modevo::sim::mujoco::{MujocoBackend, MujocoWorld};
use modevo::sim::{Backend, World};
use nalgebra::Vector3;
use quick_xml::events::Event;
use rand::SeedableRng;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

use common::cli::{eval_json, modevo};
use common::tools::{mujoco_222_python, python_with_mujoco, python_with_pinned_mujoco};

const DRIVER: &str = "python/modevo_drive.py";

/// The test robots: the hand-set snake and quadruped, the evolved genomes of tests/golden
/// (a walker and a tower from paper runs, a front robot of `make run`'s quick run), and the
/// first random genomes (fixed seeds) with 2 to 8 joints.
fn robots() -> Vec<(String, Genome)> {
    let mut v = vec![
        ("snake".to_string(), snake_genome()),
        ("quadruped".to_string(), quadruped_genome()),
    ];
    for name in ["walker_genome", "tower_genome", "quick_front_genome"] {
        let g = Genome::load(Path::new(&format!("tests/golden/{name}.json"))).unwrap();
        v.push((name.to_string(), g));
    }
    let params = GenomeParams::default();
    let mut seed = 0u64;
    let mut random = 0;
    while random < 4 {
        seed += 1;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let g = Genome::random(&mut rng, &params);
        let joints = develop(&g, &DevelopConfig::default()).joints.len();
        if (2..=8).contains(&joints) {
            v.push((format!("random_seed{seed}"), g));
            random += 1;
        }
    }
    v
}

/// The paper's physics and protocol, with a short settle and short runs (the comparison
/// needs the path up to the first module–module contact, which comes early).
fn short_protocol() -> Protocol {
    Protocol {
        eval: EvalConfig {
            settle_time: 1.0,
            duration: 3.0,
            ..Default::default()
        },
        ..Default::default()
    }
}

fn python(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(python_with_mujoco())
        .args(args)
        .output()
        .expect("python3 runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Centre-of-mass paths of a `--trajectory` CSV by run label ("intact", "passive 0", ...).
fn read_paths(path: &Path) -> BTreeMap<String, Vec<[f64; 4]>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out: BTreeMap<String, Vec<[f64; 4]>> = BTreeMap::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let key = if f[1].is_empty() {
            f[0].to_string()
        } else {
            format!("{} {}", f[0], f[1])
        };
        let n = |k: usize| f[k].parse::<f64>().unwrap();
        out.entry(key).or_default().push([n(2), n(3), n(4), n(5)]);
    }
    out
}

/// Every `docs/<name>.md` in `text`.
fn doc_refs(text: &str) -> Vec<String> {
    let mut refs = Vec::new();
    let mut rest = text;
    while let Some(k) = rest.find("docs/") {
        let tail = &rest[k..];
        let end = tail
            .find(|c: char| !(c.is_ascii_alphanumeric() || "_-./".contains(c)))
            .unwrap_or(tail.len());
        let word = tail[..end].trim_end_matches('.');
        if let Some(stem) = word.strip_suffix(".md") {
            refs.push(format!("{stem}.md"));
        }
        rest = &tail[5..];
    }
    refs
}

fn files_under(dir: &Path, exts: &[&str], out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            files_under(&p, exts, out);
        } else if p
            .extension()
            .and_then(|x| x.to_str())
            .is_some_and(|x| exts.contains(&x))
        {
            out.push(p);
        }
    }
}

#[test]
fn every_cited_doc_exists() {
    let mut files = vec![PathBuf::from("README.md"), PathBuf::from("Makefile")];
    for dir in [
        "docs",
        "src",
        "scripts",
        "python",
        "mjcf_templates",
        "configs",
        "tests",
    ] {
        files_under(
            Path::new(dir),
            &["md", "rs", "py", "sh", "xml", "toml", "json"],
            &mut files,
        );
    }
    let mut texts: Vec<(String, String)> = files
        .iter()
        .map(|p| (p.display().to_string(), std::fs::read_to_string(p).unwrap()))
        .collect();
    // And what an export writes.
    let dir = tempfile::tempdir().unwrap();
    export_robot_with_protocol(
        &quadruped_genome(),
        &DevelopConfig::default(),
        &Protocol::default(),
        dir.path(),
        "q",
    )
    .unwrap();
    for f in ["robot.xml", "controller.json", "genome.json"] {
        let p = dir.path().join(f);
        texts.push((f.to_string(), std::fs::read_to_string(p).unwrap()));
    }
    let mut missing = Vec::new();
    let mut cited = 0;
    for (name, text) in &texts {
        for r in doc_refs(text) {
            cited += 1;
            if !Path::new(&r).is_file() {
                missing.push(format!("{name} names {r}"));
            }
        }
    }
    assert!(cited > 20, "the scan found only {cited} references");
    assert!(
        texts
            .iter()
            .any(|(n, t)| n == "controller.json" && doc_refs(t).contains(&"docs/export.md".into())),
        "controller.json cites its specification"
    );
    assert!(
        missing.is_empty(),
        "dangling references:\n{}",
        missing.join("\n")
    );
}

/// The numbers of an attribute, as written.
fn attr_numbers(e: &quick_xml::events::BytesStart, key: &str) -> Option<Vec<f64>> {
    let a = e.try_get_attribute(key).ok().flatten()?;
    let v = a.unescape_value().ok()?;
    Some(v.split_whitespace().map(|x| x.parse().unwrap()).collect())
}

/// Per element name (`m3_hinge`, `m3_box`, ...) and attribute, the written numbers; the
/// `option` element and the `default` children under their tag name.
fn xml_numbers(xml: &str) -> BTreeMap<(String, String), Vec<f64>> {
    let mut out = BTreeMap::new();
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut stack: Vec<String> = Vec::new();
    loop {
        let ev = reader.read_event().unwrap();
        let (e, empty) = match &ev {
            Event::Eof => break,
            Event::Start(e) => (e.clone(), false),
            Event::Empty(e) => (e.clone(), true),
            Event::End(_) => {
                stack.pop();
                continue;
            }
            _ => continue,
        };
        let tag = String::from_utf8_lossy(e.name().as_ref()).into_owned();
        let name = match e.try_get_attribute("name").ok().flatten() {
            Some(a) => a.unescape_value().unwrap().into_owned(),
            None if stack.last().is_some_and(|p| p == "default") => format!("default.{tag}"),
            None => tag.clone(),
        };
        for key in [
            "pos",
            "quat",
            "axis",
            "range",
            "size",
            "density",
            "timestep",
            "gravity",
            "friction",
            "damping",
            "frictionloss",
            "ctrlrange",
        ] {
            if let Some(v) = attr_numbers(&e, key) {
                out.insert((name.clone(), key.to_string()), v);
            }
        }
        if !empty {
            stack.push(tag);
        }
    }
    out
}

fn bits_eq(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Every number of `robot.xml` that the simulation uses is the phenotype's or the
/// config's value exactly (text → f64), MuJoCo 2.2.2 and current MuJoCo compile those
/// values, and `controller.json` carries the exact joint ranges.
#[test]
fn exported_numbers_read_back_exactly() {
    // Awkward values that 9 decimals would round.
    let physics = PhysicsConfig {
        timestep: 1.0 / 600.0,
        gravity: 9.81 + 1.0 / 3.0,
        friction: 0.1 + 0.2,
        joint_friction: 0.2 / 3.0,
        joint_damping: 0.02 / 7.0,
        torque_limit: 1.75 + 1e-11,
        drop_height: 0.01 / 3.0,
        ..Default::default()
    };
    let p = Protocol {
        physics: physics.clone(),
        ..Default::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let mut checked = 0usize;
    let mut exports = Vec::new();
    for (name, g) in robots() {
        let out = dir.path().join(&name);
        let body =
            export_robot_with_protocol(&g, &DevelopConfig::default(), &p, &out, &name).unwrap();
        let xml = std::fs::read_to_string(out.join("robot.xml")).unwrap();
        let nums = xml_numbers(&xml);
        let get = |n: &str, k: &str| -> &Vec<f64> {
            nums.get(&(n.to_string(), k.to_string()))
                .unwrap_or_else(|| panic!("{name}: no {k} on {n}"))
        };
        let mut check = |what: String, got: &[f64], want: &[f64]| {
            assert!(bits_eq(got, want), "{name} {what}: {got:?} != {want:?}");
            checked += got.len();
        };
        let v3 = |v: &Vector3<f64>| vec![v.x, v.y, v.z];
        let lift = modevo::phenotype::lift_height(&body, physics.drop_height);
        for (i, m) in body.modules.iter().enumerate() {
            check(
                format!("m{i} size"),
                get(&format!("m{i}_box"), "size"),
                &v3(&m.half_size),
            );
            let zone = m.half_size.add_scalar(0.002);
            check(
                format!("m{i} zone"),
                get(&format!("m{i}_zone"), "size"),
                &v3(&zone),
            );
            let (pos, rot) = match m.parent {
                None => (m.position + Vector3::new(0.0, 0.0, lift), m.rotation),
                Some(pi) => {
                    let par = &body.modules[pi];
                    let inv = par.rotation.inverse();
                    (inv * (m.position - par.position), inv * m.rotation)
                }
            };
            check(format!("m{i} pos"), get(&format!("m{i}"), "pos"), &v3(&pos));
            if let Some(q) = nums.get(&(format!("m{i}"), "quat".to_string())) {
                let r = rot.quaternion();
                check(format!("m{i} quat"), q, &[r.w, r.i, r.j, r.k]);
            }
            if let Some(j) = m.joint {
                let joint = &body.joints[j];
                let h = format!("m{i}_hinge");
                check(
                    format!("{h} range"),
                    get(&h, "range"),
                    &[-joint.range, joint.range],
                );
                let inv = m.rotation.inverse();
                check(
                    format!("{h} axis"),
                    get(&h, "axis"),
                    &v3(&(inv * joint.axis)),
                );
                let anchor = inv * (joint.anchor - m.position);
                check(format!("{h} pos"), get(&h, "pos"), &v3(&anchor));
            }
        }
        let opt = |k: &str| get("option", k).clone();
        check("timestep".into(), &opt("timestep"), &[physics.timestep]);
        check(
            "gravity".into(),
            &opt("gravity"),
            &[0.0, 0.0, -physics.gravity],
        );
        let d = |t: &str, k: &str| get(&format!("default.{t}"), k).clone();
        check("density".into(), &d("geom", "density"), &[physics.density]);
        check(
            "friction".into(),
            &d("geom", "friction")[..1],
            &[physics.friction],
        );
        check(
            "damping".into(),
            &d("joint", "damping"),
            &[physics.joint_damping],
        );
        check(
            "frictionloss".into(),
            &d("joint", "frictionloss"),
            &[physics.joint_friction],
        );
        check(
            "ctrlrange".into(),
            &d("motor", "ctrlrange"),
            &[-physics.torque_limit, physics.torque_limit],
        );
        // MuJoCo 2.2.2 (the library modevo links) compiles exactly these values.
        let model = Model::from_xml_str(&xml, &name).unwrap();
        assert_eq!(model.timestep().to_bits(), physics.timestep.to_bits());
        assert_eq!(model.gravity()[2].to_bits(), (-physics.gravity).to_bits());
        // controller.json: the exact ranges, the version.
        let c: Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("controller.json")).unwrap())
                .unwrap();
        assert_eq!(c["format_version"], CONTROLLER_FORMAT_VERSION);
        for (i, m) in body.modules.iter().enumerate() {
            let want = m.joint.map(|j| body.joints[j].range);
            assert_eq!(c["modules"][i]["joint_range"].as_f64(), want, "{name} m{i}");
        }
        assert_eq!(c["timestep"].as_f64(), Some(physics.timestep));
        exports.push((out, body));
    }
    assert!(checked > 500, "only {checked} numbers checked");
    // Current MuJoCo compiles the same values: joint ranges, box sizes, timestep, compared
    // bit for bit with the phenotype in Python.
    let script = r#"
import json, sys, mujoco
out = {}
for d in sys.argv[1:]:
    m = mujoco.MjModel.from_xml_path(d + "/robot.xml")
    j = {m.joint(k).name: m.jnt_range[k].tolist() for k in range(m.njnt)}
    g = {m.geom(k).name: m.geom_size[k].tolist() for k in range(m.ngeom)}
    out[d] = {"timestep": m.opt.timestep, "ranges": j, "sizes": g}
print(json.dumps(out))
"#;
    let mut args = vec!["-c", script];
    let dirs: Vec<String> = exports
        .iter()
        .map(|(d, _)| d.display().to_string())
        .collect();
    args.extend(dirs.iter().map(String::as_str));
    let (ok, so, se) = python(&args);
    assert!(ok, "{se}");
    let v: Value = serde_json::from_str(&so).unwrap();
    for ((dir, body), d) in exports.iter().zip(&dirs) {
        let e = &v[d.as_str()];
        assert_eq!(e["timestep"].as_f64(), Some(physics.timestep), "{d}");
        for (i, m) in body.modules.iter().enumerate() {
            let size: Vec<f64> =
                serde_json::from_value(e["sizes"][format!("m{i}_box")].clone()).unwrap();
            assert!(
                bits_eq(&size, &[m.half_size.x, m.half_size.y, m.half_size.z]),
                "{dir:?}"
            );
            if let Some(j) = m.joint {
                let r: Vec<f64> =
                    serde_json::from_value(e["ranges"][format!("m{i}_hinge")].clone()).unwrap();
                let want = body.joints[j].range;
                assert!(
                    bits_eq(&r, &[-want, want]),
                    "{dir:?} m{i}: {r:?} vs ±{want}"
                );
            }
        }
    }
}

/// One robot of the trajectory comparison.
struct Row {
    name: String,
    joints: usize,
    dis_modevo: f64,
    dis_driver: f64,
    dis_tight: f64,
    first_contact: Option<f64>,
    compared: usize,
    max_diff: f64,
}

/// The driver, from the exported files only, on current MuJoCo: the centre-of-mass path of
/// every run (intact and each failure) equals modevo's to 1e-9 m up to the first contact
/// between two modules (whole run without one) for at least two thirds of the robots, and
/// the distances agree within 20 % (median). Not all: on current MuJoCo the constraint
/// solver's early exit differs from 2.2.2's, and a body balanced on end (the tower) or an
/// ill-conditioned contact solve (the quick-run robot) turns that into 1e-8–1e-3 m by the
/// end of the settle, before any module contact (docs/export.md, engine versions).
#[test]
fn driver_reproduces_modevo_until_the_first_module_contact() {
    let p = short_protocol();
    let dir = tempfile::tempdir().unwrap();
    // One thread per robot: the time goes into the Python processes.
    let rows: Vec<Row> = std::thread::scope(|s| {
        let handles: Vec<_> = robots()
            .into_iter()
            .map(|(name, g)| {
                let (p, dir) = (&p, dir.path());
                s.spawn(move || compare_with_driver(name, g, p, dir))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    print_and_check(&rows);
}

/// Evaluates one robot in modevo and with the driver; the path comparison's row.
fn compare_with_driver(name: String, g: Genome, p: &Protocol, dir: &Path) -> Row {
    {
        let out = dir.join(&name);
        let body =
            export_robot_with_protocol(&g, &DevelopConfig::default(), p, &out, &name).unwrap();
        let robot = Robot {
            genome: g,
            body: body.clone(),
        };
        let (e, paths) = evaluate_with(&MujocoBackend, std::slice::from_ref(&robot), p, true)
            .pop()
            .unwrap();
        assert!(e.stable, "{name}: {:?}", e.note);
        // As robot.xml is (the solver tolerance it states), for the distance...
        let (ok, so, se) = python(&[DRIVER, out.to_str().unwrap()]);
        assert!(ok, "{name}: {so}{se}");
        let plain: Value = serde_json::from_str(&so).unwrap();
        // ... and with a solver tolerance tight enough that current MuJoCo's Newton solver
        // stops where 2.2.2's does (docs/export.md, engine versions), for the path.
        let csv = out.join("driver.csv");
        let (ok, so, se) = python(&[
            DRIVER,
            out.to_str().unwrap(),
            "--solver-tolerance",
            "1e-14",
            "--trajectory",
            csv.to_str().unwrap(),
        ]);
        assert!(ok, "{name}: {so}{se}");
        let d: Value = serde_json::from_str(&so).unwrap();
        assert_eq!(d["stable"], true, "{name}: {d}");
        assert_eq!(d["joints"], body.joints.len());
        let driver_paths = read_paths(&csv);
        let contact = &d["driver"]["first_self_contact"];
        let settle_contact = contact["settle"].as_f64();
        let mut compared = 0;
        let mut max_diff: f64 = 0.0;
        let mut first_run_contact = None;
        assert_eq!(paths.len(), 1 + e.failures.len());
        for (k, path) in paths.iter().enumerate() {
            let label = if k == 0 {
                "intact".to_string()
            } else {
                format!("passive {}", e.failures[k - 1].joint)
            };
            let theirs = &driver_paths[&label];
            assert_eq!(theirs.len(), path.len(), "{name} {label}");
            let touch = contact["runs"][k].as_f64();
            if k == 0 {
                first_run_contact = touch;
            }
            if settle_contact.is_some() {
                continue; // the settle already touched: the start itself may differ
            }
            for (a, b) in path.iter().zip(theirs) {
                assert!((a[0] - b[0]).abs() < 1e-9, "{name} {label}: times");
                if touch.is_some_and(|t| a[0] >= t - 1e-9) {
                    break;
                }
                let diff = (1..4).map(|c| (a[c] - b[c]).abs()).fold(0.0, f64::max);
                max_diff = max_diff.max(diff);
                compared += 1;
            }
        }
        Row {
            name,
            joints: body.joints.len(),
            dis_modevo: e.dis,
            dis_driver: plain["dis"].as_f64().unwrap(),
            dis_tight: d["dis"].as_f64().unwrap(),
            first_contact: settle_contact.map(|_| 0.0).or(first_run_contact),
            compared,
            max_diff,
        }
    }
}

fn print_and_check(rows: &[Row]) {
    println!(
        "{:<18} {:>6} {:>11} {:>11} {:>8} {:>11} {:>8} {:>9} {:>8} {:>9}",
        "robot",
        "joints",
        "dis modevo",
        "dis driver",
        "ratio-1",
        "tol 1e-14",
        "ratio-1",
        "contact s",
        "compared",
        "max diff"
    );
    let mut errs = Vec::new();
    let mut errs_tight = Vec::new();
    for r in rows {
        let err = r.dis_driver / r.dis_modevo - 1.0;
        let err_tight = r.dis_tight / r.dis_modevo - 1.0;
        errs.push(err.abs());
        errs_tight.push(err_tight.abs());
        println!(
            "{:<18} {:>6} {:>11.6} {:>11.6} {:>+8.3} {:>11.6} {:>+8.3} {:>9} {:>8} {:>9.1e}",
            r.name,
            r.joints,
            r.dis_modevo,
            r.dis_driver,
            err,
            r.dis_tight,
            err_tight,
            r.first_contact
                .map_or("none".to_string(), |t| format!("{t:.3}")),
            r.compared,
            r.max_diff
        );
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        0.5 * (v[(v.len() - 1) / 2] + v[v.len() / 2])
    };
    let (median, median_tight) = (median(errs), median(errs_tight));
    println!(
        "median |dis_driver / dis_modevo - 1| over {} robots: {median:.4} (robot.xml as is), \
         {median_tight:.4} (solver tolerance 1e-14)",
        rows.len()
    );
    assert!(rows.len() >= 8);
    assert!(median <= 0.20, "median relative dis error {median}");
    assert!(
        median_tight <= 0.20,
        "median relative dis error {median_tight}"
    );
    // Identical before the first module contact, over a stretch of their runs (not
    // vacuously: at least 20 samples), for at least two thirds of the robots.
    let same = rows
        .iter()
        .filter(|r| r.compared >= 20 && r.max_diff <= 1e-9)
        .count();
    assert!(
        3 * same >= 2 * rows.len(),
        "only {same} of {} robots follow modevo's path to 1e-9 m",
        rows.len()
    );
}

/// modevo's own run on MuJoCo 2.2.2 (through `eval::drive`) logged step by step: the
/// state the controller saw and the torques modevo applied.
fn log_run(body: &Phenotype, g: &Genome, p: &Protocol, damage: &Damage, seconds: f64) -> Value {
    let mut world = MujocoBackend.build(body, &p.physics).unwrap();
    world.reset();
    world.set_torques(&vec![0.0; world.joints()]);
    for _ in 0..(p.eval.settle_time / world.timestep()).round() as usize {
        world.step().unwrap();
    }
    let state = |w: &MujocoWorld| -> Value {
        let mut q = vec![0.0; w.joints()];
        w.joint_speeds(&mut q);
        let mut fork = MujocoWorld::fork(&w.snapshot().unwrap()).unwrap();
        let mut inv = vec![0.0; w.joints()];
        fork.joint_inverse_inertias(&mut inv);
        json!({"qvel": q, "sensordata": w.data().sensordata(), "inv": inv})
    };
    let mut steps = vec![state(&world)];
    let mut ctrl = Controller::new(g, body, p.limits(), &p.control);
    let stable = drive(
        &mut world,
        &mut ctrl,
        damage,
        seconds,
        p.control.rate,
        |w, torques| {
            steps.last_mut().unwrap()["torques"] = json!(torques);
            steps.push(state(w));
        },
    )
    .unwrap();
    assert!(stable);
    steps.pop();
    json!({"scale": damage.torque_scale, "blind": damage.blind, "steps": steps})
}

/// The driver's controller, fed the MuJoCo 2.2.2 states of modevo's own intact run and of
/// a run with a failed joint, computes modevo's torques bit for bit; the failed joint's
/// torque is exactly 0 in both, where the intact run drove it.
#[test]
fn driver_torques_are_bit_identical_on_mujoco_2_2_2_states() {
    let p = short_protocol();
    let dir = tempfile::tempdir().unwrap();
    let mut checked = 0u64;
    for (name, g) in robots().into_iter().step_by(2) {
        let out = dir.path().join(&name);
        let body =
            export_robot_with_protocol(&g, &DevelopConfig::default(), &p, &out, &name).unwrap();
        let n = body.joints.len();
        let failed = n / 2;
        for (label, damage) in [
            ("intact", Damage::none(n)),
            ("passive", Damage::passive(n, failed)),
        ] {
            let log = log_run(&body, &g, &p, &damage, 0.6);
            let drove = log["steps"]
                .as_array()
                .unwrap()
                .iter()
                .any(|s| s["torques"][failed].as_f64() != Some(0.0));
            assert_eq!(drove, label == "intact", "{name} {label}: joint {failed}");
            let path = out.join(format!("{label}.json"));
            std::fs::write(&path, log.to_string()).unwrap();
            let (ok, so, se) = python(&[
                DRIVER,
                out.to_str().unwrap(),
                "--replay",
                path.to_str().unwrap(),
            ]);
            let r: Value = serde_json::from_str(&so).unwrap_or_else(|_| panic!("{so}{se}"));
            assert!(ok && r["mismatched"] == 0, "{name} {label}: {r}");
            checked += r["torques_checked"].as_u64().unwrap();
        }
    }
    assert!(checked > 1000, "only {checked} torques compared");
}

/// `configs/<name>.toml` with its lines `key = …` replaced by `key = value` (every key must
/// be there, so a changed config fails here rather than silently testing something else),
/// written into `dir`.
fn config_with(dir: &Path, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let text = std::fs::read_to_string(format!("configs/{name}.toml")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for (key, value) in edits {
        let line = lines
            .iter_mut()
            .find(|l| l.split('=').next().map(str::trim) == Some(*key))
            .unwrap_or_else(|| panic!("configs/{name}.toml has no `{key} =` line"));
        *line = format!("{key} = {value}");
    }
    let tag: String = edits.iter().map(|(k, v)| format!("_{k}{v}")).collect();
    let tag: String = tag.chars().filter(char::is_ascii_alphanumeric).collect();
    let path = dir.join(format!("{name}{tag}.toml"));
    std::fs::write(&path, lines.join("\n")).unwrap();
    path
}

/// A short settle and short runs: these tests need the protocol's logic, not 10 s gaits.
const SHORT: [(&str, &str); 2] = [("settle_time", "0.5"), ("duration", "1.0")];

/// `controller.json` states the robust evaluation of configs/robust.toml — K, the
/// aggregate, the width and seed, and every drawn perturbation, exactly the values modevo
/// adds (replicate 0: none) — so a driver needs no ChaCha8; the paper's protocol states one
/// replicate without perturbation.
#[test]
fn controller_json_states_the_robust_protocol() {
    let dir = tempfile::tempdir().unwrap();
    let robust = modevo::config::Config::load(Path::new("configs/robust.toml")).unwrap();
    assert_eq!(
        robust.evaluation.replicates, 3,
        "configs/robust.toml changed"
    );
    for (label, p) in [
        ("robust", robust.protocol()),
        ("paper", Protocol::default()),
    ] {
        for (name, g) in robots().into_iter().take(4) {
            let out = dir.path().join(format!("{label}_{name}"));
            let body =
                export_robot_with_protocol(&g, &DevelopConfig::default(), &p, &out, &name).unwrap();
            let text = std::fs::read_to_string(out.join("controller.json")).unwrap();
            let c: Value = serde_json::from_str(&text).unwrap();
            let proto = &c["protocol"];
            let e = &p.eval;
            assert_eq!(proto["replicates"], e.replicates, "{label} {name}");
            assert_eq!(proto["aggregate"], json!(e.aggregate), "{label} {name}");
            assert_eq!(
                proto["replicate_joint_speed"].as_f64().map(f64::to_bits),
                Some(e.replicate_joint_speed.to_bits())
            );
            assert_eq!(proto["replicate_seed"], e.replicate_seed);
            let drawn: Vec<Vec<f64>> =
                serde_json::from_value(proto["replicate_joint_speeds"].clone()).unwrap();
            assert_eq!(drawn.len(), e.replicates, "{label} {name}");
            assert!(drawn[0].is_empty(), "the nominal replicate adds nothing");
            let joints = body.joints.len();
            for (k, dv) in drawn.iter().enumerate().skip(1) {
                let want = e.replicate_speeds(k, joints);
                assert_eq!(dv.len(), joints);
                assert!(bits_eq(dv, &want), "{label} {name} replicate {k}");
                assert!(dv.iter().all(|v| v.abs() <= e.replicate_joint_speed));
                assert!(dv.iter().any(|&v| v != 0.0));
            }
        }
    }
}

/// The keys `modevo eval --json` and the driver share (not the timings, the engine's name
/// or the driver's diagnostics), each as its JSON text: equal texts are equal bits.
fn shared_fields(v: &Value) -> BTreeMap<String, String> {
    v.as_object()
        .unwrap()
        .iter()
        .filter(|(k, _)| !["wall_time_s", "engine", "driver"].contains(&k.as_str()))
        .map(|(k, x)| (k.clone(), x.to_string()))
        .collect()
}

/// Exports `genome` under `config` into `dir`/`label`, evaluates it with `modevo eval
/// --json` and drives the export with the reference driver run by `python`; asserts that
/// both exit alike and give every shared field bit for bit. Returns modevo's JSON.
fn export_drive_and_compare(
    dir: &Path,
    label: &str,
    genome: &Path,
    config: &Path,
    python: &Path,
) -> Value {
    let out = dir.join(label.replace(' ', "_"));
    let o = modevo(&[
        "export",
        genome.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{label}: {o:?}");
    let (code, m) = eval_json(genome, config, &[]);
    let d = Command::new(python)
        .args([DRIVER, out.to_str().unwrap()])
        .output()
        .unwrap();
    let dv: Value = serde_json::from_slice(&d.stdout)
        .unwrap_or_else(|e| panic!("{label}: {e}: {}", String::from_utf8_lossy(&d.stderr)));
    assert_eq!(d.status.code(), code, "{label}: exit codes");
    let (mine, theirs) = (shared_fields(&m), shared_fields(&dv));
    assert_eq!(
        mine.keys().collect::<Vec<_>>(),
        theirs.keys().collect::<Vec<_>>(),
        "{label}"
    );
    for (k, v) in &mine {
        assert_eq!(v, &theirs[k], "{label}: `{k}` differs");
    }
    m
}

/// The reference driver implements the robust evaluation from docs/export.md and
/// controller.json alone: on MuJoCo 2.2.2 (its Python package `mujoco==2.2.2`,
/// scripts/mujoco222-env.sh) its output is `modevo eval --json`'s under configs/robust.toml's
/// defaults (worst of 3 replicates, the toppling guard) bit for bit — every shared field:
/// the aggregate dis and rem, the nominal run's positions and failures, each replicate —
/// for a walker whose replicates differ, a hand-set snake and a robot that topples
/// (invalid in replicate 0), and under the median of 3 too. Without a Python that loads
/// MuJoCo 2.2.2 the test fails and says so (scripts/install-deps.sh makes one).
#[test]
fn driver_robust_evaluation_is_bit_identical_to_modevo_eval_json() {
    let dir = tempfile::tempdir().unwrap();
    // robust.toml's protocol on MuJoCo 2.2, the engine of the wheel the driver runs on.
    let mut on_22 = SHORT.to_vec();
    on_22.push(("engine", "\"mujoco\""));
    let worst = config_with(dir.path(), "robust", &on_22);
    let mut median_edits = on_22.clone();
    median_edits.push(("aggregate", "\"median\""));
    let median = config_with(dir.path(), "robust", &median_edits);
    let snake = dir.path().join("snake.json");
    snake_genome().save(&snake).unwrap();
    let golden = |n: &str| PathBuf::from(format!("tests/golden/{n}.json"));
    let cases = [
        ("walker worst", golden("walker_genome"), &worst),
        ("snake worst", snake, &worst),
        ("quick_front worst", golden("quick_front_genome"), &worst),
        ("walker median", golden("walker_genome"), &median),
    ];
    let py = mujoco_222_python();
    let mut identical = 0;
    let (mut perturbed, mut invalid) = (0, 0);
    for (label, genome, config) in &cases {
        let m = export_drive_and_compare(dir.path(), label, genome, config, &py);
        let reps = m["replicates"].as_array().unwrap();
        assert_eq!(reps.len(), 3, "{label}");
        assert_eq!(m["aggregate"]["replicates"], 3);
        if m["stable"] == true {
            let dis: Vec<f64> = reps.iter().map(|r| r["dis"].as_f64().unwrap()).collect();
            perturbed += usize::from(dis[1] != dis[0] || dis[2] != dis[0]);
        } else {
            invalid += 1;
        }
        identical += 1;
    }
    println!(
        "driver vs modevo eval --json (robust.toml, 0.5 s settle, 1 s runs): {identical} of {} \
         bit-identical on MuJoCo 2.2.2; {perturbed} valid with replicates that differ, {invalid} \
         invalid",
        cases.len()
    );
    assert!(
        perturbed >= 2,
        "the perturbation changed no valid robot's dis"
    );
    assert!(
        invalid >= 1,
        "no invalid robot: the invalid-replicate rule is untested"
    );
}

/// `path`'s config with `[physics] engine = "mujoco-4"` added.
fn on_mujoco_4(path: &Path) -> PathBuf {
    let text = std::fs::read_to_string(path).unwrap();
    let text = if text.contains("engine = \"mujoco\"") {
        text.replacen("engine = \"mujoco\"", "engine = \"mujoco-4\"", 1)
    } else if text.contains("engine = \"mujoco-4\"") {
        text
    } else if text.contains("[physics]\n") {
        text.replacen("[physics]\n", "[physics]\nengine = \"mujoco-4\"\n", 1)
    } else {
        format!("{text}\n[physics]\nengine = \"mujoco-4\"\n")
    };
    let out = path.with_file_name(format!(
        "{}_mujoco4.toml",
        path.file_stem().unwrap().to_string_lossy()
    ));
    std::fs::write(&out, text).unwrap();
    out
}

/// On the current MuJoCo (`[physics] engine = "mujoco-4"`), the reference driver run by
/// Python `mujoco` of the pinned version gives `modevo eval --json` bit for bit — every
/// shared field — on flat ground, on a rugged field, and under robust.toml's replicates
/// (valid robots whose replicates differ, and one that topples): what a user who installs
/// that wheel reproduces from the export alone.
#[test]
fn driver_on_the_pinned_wheel_reproduces_mujoco_4_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let py = python_with_pinned_mujoco();
    let short = dir.path().join("short.toml");
    std::fs::write(&short, "[evaluation]\nsettle_time = 0.5\nduration = 1.0\n").unwrap();
    let rugged = dir.path().join("rugged.toml");
    std::fs::write(
        &rugged,
        "[evaluation]\nsettle_time = 0.5\nduration = 1.0\n\n[environment]\nterrain = \"rugged\"\n",
    )
    .unwrap();
    let (flat, rugged) = (on_mujoco_4(&short), on_mujoco_4(&rugged));
    let robust = on_mujoco_4(&config_with(dir.path(), "robust", &SHORT));
    let golden = |n: &str| PathBuf::from(format!("tests/golden/{n}.json"));
    let cases = [
        ("walker flat", golden("walker_genome"), &flat),
        ("quick_front flat", golden("quick_front_genome"), &flat),
        ("walker rugged", golden("walker_genome"), &rugged),
        ("walker robust", golden("walker_genome"), &robust),
        ("quick_front robust", golden("quick_front_genome"), &robust),
    ];
    let (mut perturbed, mut invalid) = (0, 0);
    for (label, genome, config) in &cases {
        let m = export_drive_and_compare(dir.path(), label, genome, config, py);
        assert_eq!(m["engine"], "mujoco-4", "{label}");
        if let Some(reps) = m["replicates"].as_array() {
            if m["stable"] == true {
                let dis: Vec<f64> = reps.iter().map(|r| r["dis"].as_f64().unwrap()).collect();
                perturbed += usize::from(dis.iter().any(|&d| d != dis[0]));
            } else {
                invalid += 1;
            }
        }
    }
    assert!(perturbed >= 1, "no valid robot whose replicates differ");
    assert!(
        invalid >= 1,
        "no invalid robot: the invalid-replicate rule is untested"
    );
}

/// `modevo eval --json` (format 2) says which fields are the aggregate over the replicates
/// and which the nominal run's: under robust.toml dis is the worst of the 3 replicates
/// while `intact_final` is the nominal run's (its distance from the start is
/// `nominal.dis`, not `dis`); with one replicate there is no aggregate; a robot that
/// topples in replicate 0 names it.
#[test]
fn eval_json_names_the_aggregate_and_the_nominal_fields() {
    let dir = tempfile::tempdir().unwrap();
    let config = config_with(dir.path(), "robust", &SHORT);
    let walker = Path::new("tests/golden/walker_genome.json");
    let (code, v) = eval_json(walker, &config, &[]);
    assert_eq!(code, Some(0), "{v}");
    assert_eq!(v["format"], 2);
    let a = &v["aggregate"];
    assert_eq!(a["how"], "worst");
    assert_eq!(a["replicates"], 3);
    assert_eq!(a["fields"], json!(["dis", "rem", "stable", "note"]));
    assert_eq!(a["invalid_replicate"], Value::Null);
    let n = &v["nominal"];
    assert_eq!(
        n["fields"],
        json!(["start", "intact_final", "direction", "target", "failures"])
    );
    let reps = v["replicates"].as_array().unwrap();
    let f = |x: &Value| x.as_f64().unwrap();
    let worst_dis = reps
        .iter()
        .map(|r| f(&r["dis"]))
        .fold(f64::INFINITY, f64::min);
    let worst_rem = reps
        .iter()
        .map(|r| f(&r["rem"]))
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(f(&v["dis"]), worst_dis);
    assert_eq!(f(&v["rem"]), worst_rem);
    assert_eq!(n["dis"], reps[0]["dis"]);
    assert_eq!(n["rem"], reps[0]["rem"]);
    assert_ne!(
        v["dis"], n["dis"],
        "the walker's replicates differ (else vacuous)"
    );
    let (s, e) = (&v["start"], &v["intact_final"]);
    let (dx, dy) = (f(&e[0]) - f(&s[0]), f(&e[1]) - f(&s[1]));
    assert_eq!(
        (dx * dx + dy * dy).sqrt(),
        f(&n["dis"]),
        "positions are nominal"
    );
    // One replicate: nothing aggregated, every field the nominal run's.
    let (_, one) = eval_json(walker, &config, &["--replicates", "1"]);
    assert_eq!(one["format"], 2);
    assert_eq!(one["aggregate"], Value::Null);
    assert_eq!(one["nominal"]["dis"], one["dis"]);
    assert_eq!(one["dis"], n["dis"]);
    assert!(one.get("replicates").is_none());
    // Toppled in the nominal replicate: the evaluation is that replicate's.
    let front = Path::new("tests/golden/quick_front_genome.json");
    let (code, t) = eval_json(front, &config, &[]);
    assert_eq!(code, Some(2));
    assert_eq!(t["stable"], false);
    assert_eq!(t["aggregate"]["invalid_replicate"], 0);
    assert!(
        t["note"]
            .as_str()
            .unwrap()
            .starts_with("replicate 0: toppled"),
        "{t}"
    );
}

/// The run labels of a `--trajectory` CSV, in order of first appearance, with their rows.
fn csv_runs(path: &Path) -> Vec<(String, usize)> {
    let mut out: Vec<(String, usize)> = Vec::new();
    for line in std::fs::read_to_string(path).unwrap().lines().skip(1) {
        let mut f = line.splitn(3, ',');
        let key = format!("{},{}", f.next().unwrap(), f.next().unwrap());
        match out.iter_mut().find(|(k, _)| *k == key) {
            Some((_, n)) => *n += 1,
            None => out.push((key, 1)),
        }
    }
    out
}

/// `eval --trajectory` labels every row by its run — also for a robot the toppling guard
/// invalidates, whose evaluation has no failures to name them by — and a pair failure's
/// `joint` names both joints, in the JSON and in the CSV (a single joint stays a number).
#[test]
fn eval_names_every_run_and_every_joint_of_a_pair() {
    let dir = tempfile::tempdir().unwrap();
    let front = "tests/golden/quick_front_genome.json";
    let body = develop(
        &Genome::load(Path::new(front)).unwrap(),
        &DevelopConfig::default(),
    );
    let joints = body.joints.len();
    let run = |config: &Path, csv: &Path| -> Value {
        let (_, v) = eval_json(
            Path::new(front),
            config,
            &["--trajectory", csv.to_str().unwrap()],
        );
        v
    };
    // Toppled (robust.toml's guard): every run has its own rows.
    let robust = config_with(dir.path(), "robust", &SHORT);
    let csv = dir.path().join("toppled.csv");
    let v = run(&robust, &csv);
    assert_eq!(v["stable"], false, "{v}");
    assert_eq!(v["failures"], json!([]));
    let runs = csv_runs(&csv);
    let mut want = vec!["intact,".to_string()];
    want.extend((0..joints).map(|j| format!("passive,{j}")));
    assert_eq!(
        runs.iter().map(|(k, _)| k.clone()).collect::<Vec<_>>(),
        want
    );
    assert!(
        runs.iter().all(|(_, n)| *n == runs[0].1 && *n > 10),
        "{runs:?}"
    );
    // Pairs: joint "a+b", joints [a, b], in the JSON and the CSV.
    let mut edits = SHORT.to_vec();
    edits.push(("pairs", "true"));
    let pairs = config_with(dir.path(), "paper", &edits);
    let csv = dir.path().join("pairs.csv");
    let v = run(&pairs, &csv);
    assert_eq!(v["stable"], true, "{v}");
    let failures = v["failures"].as_array().unwrap();
    assert_eq!(failures.len(), joints + joints * (joints - 1) / 2);
    let labels: Vec<String> = csv_runs(&csv).into_iter().map(|(k, _)| k).collect();
    for (k, f) in failures.iter().enumerate() {
        let js: Vec<usize> = serde_json::from_value(f["joints"].clone()).unwrap();
        assert_eq!(f["mode"], "passive");
        let label = if js.len() == 1 {
            assert_eq!(f["joint"], js[0], "a single joint stays a number");
            js[0].to_string()
        } else {
            let l = format!("{}+{}", js[0], js[1]);
            assert_eq!(f["joint"], l.as_str());
            l
        };
        assert_eq!(labels[1 + k], format!("passive,{label}"));
    }
    assert!(failures
        .iter()
        .any(|f| f["joints"].as_array().unwrap().len() == 2));
}
