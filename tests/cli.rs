//! The `modevo` binary as a user runs it: exit codes and messages.

use std::process::{Command, Output};

fn modevo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_modevo"))
        .args(args)
        .output()
        .expect("run modevo")
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into(),
        String::from_utf8_lossy(&o.stderr).into(),
    )
}

fn assert_clean_failure(o: &Output, needle: &str) {
    let (out, err) = text(o);
    assert_eq!(o.status.code(), Some(1), "stdout: {out}\nstderr: {err}");
    assert!(
        err.contains(needle),
        "stderr should mention {needle:?}: {err}"
    );
    assert!(
        !err.contains("panicked") && !err.contains("backtrace"),
        "{err}"
    );
}

#[test]
fn sim_steps_the_bench_snake() {
    let o = modevo(&["sim", "benches/models/snake5.xml", "--seconds", "1"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    assert!(out.contains("stepped 500 steps"), "{out}");
    assert!(out.contains("warnings: none"), "{out}");
}

#[test]
fn sim_on_a_missing_file_is_a_clear_error() {
    assert_clean_failure(&modevo(&["sim", "/no/such/file.xml"]), "/no/such/file.xml");
}

#[test]
fn sim_on_a_file_that_is_not_mjcf_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("notes.xml");
    std::fs::write(&p, "these are not the robots you are looking for").unwrap();
    let o = modevo(&["sim", p.to_str().unwrap()]);
    assert_clean_failure(&o, "MuJoCo could not load");
    assert_clean_failure(&o, "notes.xml");
    let p = dir.path().join("wrong.xml");
    std::fs::write(
        &p,
        "<mujoco><worldbody><body><joint typ='hinge'/></body></worldbody></mujoco>",
    )
    .unwrap();
    assert_clean_failure(&modevo(&["sim", p.to_str().unwrap()]), "typ");
}

#[test]
fn sim_rejects_bad_numbers() {
    assert_clean_failure(
        &modevo(&["sim", "benches/models/snake5.xml", "--seconds=-1"]),
        "--seconds",
    );
}

#[test]
fn bench_json_has_the_documented_keys() {
    let o = modevo(&["bench", "--json", "--steps", "500", "--repeats", "1"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("one JSON object");
    for k in ["modevo_steps_per_s", "testspeed_steps_per_s", "ratio"] {
        let x = v[k]
            .as_f64()
            .unwrap_or_else(|| panic!("missing {k}: {out}"));
        assert!(x.is_finite() && x > 0.0, "{k} = {x}");
    }
}

#[test]
fn unknown_subcommand_exits_nonzero() {
    let o = modevo(&["fly"]);
    assert_ne!(o.status.code(), Some(0));
}
