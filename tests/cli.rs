//! The `modevo` binary as a user runs it: exit codes and messages.

mod common;

use common::cli::{assert_clean_failure, modevo, text};
use modevo::config::Config;

#[test]
fn sim_steps_the_bench_snake() {
    let o = modevo(&["sim", "benches/models/snake5.xml", "--seconds", "1"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    assert!(out.contains("stepped 500 steps"), "{out}");
    assert!(out.contains("warnings: none"), "{out}");
}

#[test]
fn sim_runs_an_mjcf_file_in_either_mujoco_and_screens_it_for_both() {
    let o = modevo(&[
        "sim",
        "benches/models/snake5.xml",
        "--seconds",
        "1",
        "--engine",
        "mujoco-4",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    let pinned = include_str!("../crates/mujoco4/MUJOCO_VERSION").trim();
    assert!(out.contains(&format!("(MuJoCo {pinned})")), "{out}");
    assert!(out.contains("stepped 500 steps"), "{out}");
    let o = modevo(&["sim", "benches/models/snake5.xml", "--seconds", "0.1"]);
    assert!(text(&o).0.contains("(MuJoCo 2.2.2)"), "{:?}", text(&o));
    // A texture that crashed MuJoCo 2.2 is refused before either version compiles it.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("huge.xml");
    std::fs::write(
        &p,
        "<mujoco>\n<asset><texture name=\"t\" type=\"2d\" builtin=\"checker\" width=\"65536\" height=\"65536\"/></asset></mujoco>",
    )
    .unwrap();
    for engine in ["mujoco", "mujoco-4"] {
        let o = modevo(&["sim", p.to_str().unwrap(), "--engine", engine]);
        assert_clean_failure(&o, "huge.xml: <texture name=\"t\"> (line 2): width×height");
    }
    assert_clean_failure(
        &modevo(&["sim", p.to_str().unwrap(), "--engine", "rapier"]),
        "Rapier does not load MJCF",
    );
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
    let o = modevo(&[
        "bench",
        "--json",
        "--steps",
        "500",
        "--repeats",
        "1",
        "--stepping-only",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("one JSON object");
    for k in [
        "modevo_steps_per_s",
        "testspeed_steps_per_s",
        "ratio",
        "rapier_speed_ratio",
        "stick_cost_ratio",
        "stiff_cost_ratio",
        "mujoco4_step_cost_ratio",
    ] {
        let x = v[k]
            .as_f64()
            .unwrap_or_else(|| panic!("missing {k}: {out}"));
        assert!(x.is_finite() && x > 0.0, "{k} = {x}");
    }
    let l = &v["mujoco4_loop"];
    let pinned = include_str!("../crates/mujoco4/MUJOCO_VERSION").trim();
    assert_eq!(l["version"], pinned, "{out}");
    for k in ["modevo_steps_per_s", "wheel_steps_per_s", "ratio"] {
        let x = l[k]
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

const TINY: &str = r#"
[experiment]
name = "tiny"
seed = 3
runs = 2
population = 4
generations = 1
[evaluation]
settle_time = 0.5
duration = 1.0
[development]
max_modules = 4
"#;

#[test]
fn run_then_resume_from_the_command_line() {
    let t = tempfile::tempdir().unwrap();
    let cfg = t.path().join("tiny.toml");
    std::fs::write(&cfg, TINY).unwrap();
    let out = t.path().join("exp");
    let o = modevo(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let (so, se) = text(&o);
    assert!(o.status.success(), "{so}{se}");
    for r in ["run_000", "run_001"] {
        assert!(
            out.join(r).join("final_front.json").is_file(),
            "{r} incomplete"
        );
    }
    // scripts/reproduction_stats.py (docs/notes/reproduction.md) reads the same folders: its
    // count of distinct stable front robots matches, and --falls classifies each one.
    let mut distinct = 0;
    for r in ["run_000", "run_001"] {
        let front: Vec<serde_json::Value> = serde_json::from_str(
            &std::fs::read_to_string(out.join(r).join("final_front.json")).unwrap(),
        )
        .unwrap();
        let mut seen = std::collections::HashSet::new();
        for i in &front {
            let e = &i["evaluation"];
            let key = (e["dis"].to_string(), e["rem"].to_string());
            if e["stable"].as_bool().unwrap() && seen.insert(key) {
                distinct += 1;
            }
        }
    }
    let stats = std::process::Command::new("python3")
        .arg("scripts/reproduction_stats.py")
        .arg(&out)
        .args(["--falls", env!("CARGO_BIN_EXE_modevo")])
        .output()
        .expect("python3 runs");
    let (so, se) = text(&stats);
    assert!(stats.status.success(), "{so}{se}");
    assert!(
        so.contains(&format!(
            "distinct stable front robots, all runs: {distinct}\n"
        )),
        "{so}"
    );
    assert!(
        so.contains("| run_000 |") && so.contains("| run_001 |"),
        "{so}"
    );
    assert!(
        so.contains("- toppling robots: ") && so.contains("- slumping robots ("),
        "{so}"
    );
    assert!(so.contains(&format!(" of {distinct}\n")), "{so}");
    // scripts/study_stats.py (docs/notes/crossval.md) on the same two runs: crossval of the
    // fronts and final populations, and the front's sensitivity on held-out replicates.
    let study = t.path().join("study");
    let runs = format!(
        "tiny={},{}",
        out.join("run_000").display(),
        out.join("run_001").display()
    );
    let stats = std::process::Command::new("python3")
        .arg("scripts/study_stats.py")
        .args(["--modevo", env!("CARGO_BIN_EXE_modevo"), "--out"])
        .arg(&study)
        .args([
            "--every",
            "1",
            "--replicates",
            "3",
            "--sensitivity-seed",
            "5",
        ])
        .arg(&runs)
        .output()
        .expect("python3 runs");
    let (so, se) = text(&stats);
    assert!(stats.status.success(), "{so}{se}");
    assert!(
        so.contains("| tiny |") && so.contains("over distinct outcomes"),
        "{so}"
    );
    let measured = std::fs::read_to_string(study.join("tiny/sensitivity.toml")).unwrap();
    let measured = Config::from_toml(&measured, "sensitivity.toml").unwrap();
    assert_eq!(measured.evaluation.replicate_seed, 5);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(study.join("study.json")).unwrap()).unwrap();
    let g = &v[0];
    let front = g["front_robots"].as_u64().unwrap();
    assert_eq!(g["spreads"].as_array().unwrap().len() as u64, front);
    let outcomes = g["front_distinct_outcomes"].as_u64().unwrap();
    assert!(outcomes >= 1 && outcomes <= front, "{g}");
    assert!(
        g["nominal_above_perturbed"].as_u64().unwrap() <= outcomes,
        "{g}"
    );
    let (all, distinct) = (&g["diverse_robots"], &g["diverse_distinct_robots"]);
    assert!(distinct.as_u64().unwrap() <= all.as_u64().unwrap(), "{g}");
    assert!(so.contains("ρ(dis), distinct"), "{so}");
    // Two runs of one experiment get different seeds.
    let seed = |r: &str| {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join(r).join("run.json")).unwrap())
                .unwrap();
        v["seed"].as_u64().unwrap()
    };
    assert_ne!(seed("run_000"), seed("run_001"));
    // Resuming a finished run is a no-op that succeeds.
    let o = modevo(&["resume", out.join("run_000").to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{:?}", text(&o));
    // --generations extends a finished run; a target below what is done is refused.
    let r0 = out.join("run_000");
    let o = modevo(&["resume", r0.to_str().unwrap(), "--generations", "2", "-q"]);
    assert!(o.status.success(), "{:?}", text(&o));
    let rows = std::fs::read_to_string(r0.join("generations.csv")).unwrap();
    assert_eq!(rows.lines().count(), 1 + 3, "header + generations 0..=2");
    let o = modevo(&["resume", r0.to_str().unwrap(), "--generations", "1", "-q"]);
    let (_, se) = text(&o);
    assert!(!o.status.success());
    assert!(se.contains("below the 2 generations already done"), "{se}");
    // --array-index runs exactly one run; out of range is an error (under the old name,
    // --run-index, which still works).
    let one = t.path().join("one");
    let o = modevo(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        one.to_str().unwrap(),
        "--array-index",
        "1",
        "--quiet",
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    assert!(one.join("run_001").is_dir() && !one.join("run_000").exists());
    assert_eq!(seed("run_001"), {
        let v: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(one.join("run_001").join("run.json")).unwrap(),
        )
        .unwrap();
        v["seed"].as_u64().unwrap()
    });
    assert_clean_failure(
        &modevo(&[
            "run",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            one.to_str().unwrap(),
            "--run-index",
            "5",
        ]),
        "out of range",
    );
}

#[test]
fn bad_configs_name_the_file_and_key() {
    let t = tempfile::tempdir().unwrap();
    let cases = [
        ("[experiment]\npopulaton = 8\n", "populaton"),
        ("[experiment]\npopulation = -3\n", "population"),
        (
            "[experiment]\ncrossover_rate = 1.5\n",
            "experiment.crossover_rate",
        ),
        ("[physics]\ntorque_limit = 0\n", "physics.torque_limit"),
        ("[experiment\n", "tiny.toml"),
    ];
    for (body, needle) in cases {
        let cfg = t.path().join("tiny.toml");
        std::fs::write(&cfg, body).unwrap();
        let o = modevo(&[
            "run",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            t.path().join("x").to_str().unwrap(),
        ]);
        assert_clean_failure(&o, needle);
        assert_clean_failure(&o, "tiny.toml");
    }
    assert_clean_failure(
        &modevo(&["run", "--config", "/no/such.toml"]),
        "/no/such.toml",
    );
    assert_clean_failure(
        &modevo(&["resume", t.path().to_str().unwrap()]),
        "not a modevo run folder",
    );
}

#[test]
fn random_export_and_eval() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("r");
    let o = modevo(&[
        "random",
        "--seed",
        "4",
        "--count",
        "3",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    for k in 0..3 {
        assert!(dir.join(format!("genome_{k:03}.json")).is_file());
        let xml = dir.join(format!("robot_{k:03}.xml"));
        let o = modevo(&["sim", xml.to_str().unwrap(), "--seconds", "1"]);
        assert!(o.status.success(), "{:?}", text(&o));
    }
    let g = t.path().join("snake.json");
    modevo::genome::examples::snake_genome().save(&g).unwrap();
    let ex = t.path().join("export");
    let o = modevo(&["export", g.to_str().unwrap(), "--out", ex.to_str().unwrap()]);
    assert!(o.status.success(), "{:?}", text(&o));
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(ex.join("controller.json")).unwrap())
            .unwrap();
    assert_eq!(c["modules"].as_array().unwrap().len(), 5);
    assert_eq!(c["modules"][1]["motor"], "m1_motor");
    modevo::mujoco::Model::from_xml_file(&ex.join("robot.xml")).unwrap();

    let cfg = t.path().join("short.toml");
    std::fs::write(&cfg, "[evaluation]\nsettle_time = 0.5\nduration = 1.0\n").unwrap();
    let traj = t.path().join("traj.csv");
    let o = modevo(&[
        "eval",
        g.to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
        "--json",
        "--trajectory",
        traj.to_str().unwrap(),
    ]);
    let (so, se) = text(&o);
    assert!(o.status.success(), "{so}{se}");
    let v: serde_json::Value = serde_json::from_str(so.trim()).unwrap();
    assert_eq!(v["failures"].as_array().unwrap().len(), 4);
    for k in ["dis", "rem", "stable", "failures"] {
        assert!(!v[k].is_null(), "missing {k}");
    }
    assert!(v["failures"][0]["progress"].is_number() && v["failures"][0]["rem"].is_number());
    let csv = std::fs::read_to_string(&traj).unwrap();
    assert!(csv.starts_with("run,joint,t,x,y,z\n"));
    assert_eq!(
        csv.lines().filter(|l| l.starts_with("intact,")).count(),
        101,
        "t = 0 and 100 ticks"
    );
    assert_eq!(
        csv.lines().filter(|l| l.starts_with("passive,3,")).count(),
        101
    );
}

#[test]
fn corrupt_genome_files_are_refused_clearly() {
    let t = tempfile::tempdir().unwrap();
    let g = t.path().join("bad.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&modevo::genome::examples::snake_genome().to_json_pretty()).unwrap();
    v["nodes"][1]["size"][0] = serde_json::json!(0.5);
    std::fs::write(&g, v.to_string()).unwrap();
    let o = modevo(&["eval", g.to_str().unwrap()]);
    assert_clean_failure(&o, "bad.json");
    assert_clean_failure(&o, "nodes[1].size[0]");
    std::fs::write(&g, "{ not json").unwrap();
    assert_clean_failure(
        &modevo(&[
            "export",
            g.to_str().unwrap(),
            "--out",
            t.path().to_str().unwrap(),
        ]),
        "bad.json",
    );
}

#[test]
fn damage_profile_json() {
    let t = tempfile::tempdir().unwrap();
    let g = t.path().join("snake.json");
    modevo::genome::examples::snake_genome().save(&g).unwrap();
    let cfg = t.path().join("short.toml");
    std::fs::write(&cfg, "[evaluation]\nsettle_time = 0.2\nduration = 0.5\n").unwrap();
    let o = modevo(&[
        "damage",
        g.to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
        "--modes",
        "passive,limb_loss,pairs",
        "--json",
    ]);
    let (so, se) = text(&o);
    assert!(o.status.success(), "{so}{se}");
    let v: serde_json::Value = serde_json::from_str(so.trim()).unwrap();
    assert_eq!(v["rows"].as_array().unwrap().len(), 2 * 4 + 2 * 6);
    assert_eq!(v["summary"].as_array().unwrap().len(), 2);
    assert_eq!(v["summary"][1]["mode"], "limb_loss");
    assert_clean_failure(
        &modevo(&["damage", g.to_str().unwrap(), "--modes", "melted"]),
        "melted",
    );
}

#[test]
fn report_with_damage_profiles_the_extreme_robots() {
    let t = tempfile::tempdir().unwrap();
    let cfg = t.path().join("tiny.toml");
    std::fs::write(&cfg, TINY.replace("runs = 2", "runs = 1")).unwrap();
    let out = t.path().join("exp");
    let o = modevo(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    let rep = t.path().join("rep");
    let o = modevo(&[
        "report",
        out.to_str().unwrap(),
        "--out",
        rep.to_str().unwrap(),
        "--damage",
    ]);
    let (so, se) = text(&o);
    assert!(o.status.success(), "{so}{se}");
    for name in ["fastest", "most_resilient"] {
        let p = rep.join("robots").join(name).join("damage.json");
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        let modes: Vec<&str> = v["summary"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["mode"].as_str().unwrap())
            .collect();
        assert_eq!(
            modes,
            ["passive", "locked", "weak", "limb_loss", "sensor_loss"],
            "{name}"
        );
    }
}

/// `evaluation.max_com_drop` (opt-in, docs/notes/reproduction.md): a 19-module chain from the
/// reproduction that stands through the passive settle and then falls over scores ~1 m
/// under the paper's protocol and is refused with the guard; a walker is not touched.
#[test]
fn the_toppling_guard_catches_a_falling_tower_and_spares_a_walker() {
    let t = tempfile::tempdir().unwrap();
    let guard = t.path().join("guard.toml");
    std::fs::write(&guard, "[evaluation]\nmax_com_drop = 0.05\n").unwrap();
    let eval = |genome: &str, config: Option<&std::path::Path>| {
        let mut args = vec!["eval", genome, "--json"];
        if let Some(c) = config {
            args.extend(["--config", c.to_str().unwrap()]);
        }
        let o = modevo(&args);
        let (so, se) = text(&o);
        let v: serde_json::Value =
            serde_json::from_str(&so).unwrap_or_else(|e| panic!("{e}: {so}{se}"));
        (o.status.code(), v)
    };
    let tower = "tests/golden/tower_genome.json";
    let (code, plain) = eval(tower, None);
    assert_eq!(code, Some(0));
    assert!(plain["dis"].as_f64().unwrap() > 0.9, "{plain}");
    assert!(
        plain["rem"].as_f64().unwrap() < 0.1,
        "resilient on paper: {plain}"
    );
    let (code, guarded) = eval(tower, Some(&guard));
    assert_eq!(code, Some(2), "an invalid robot is a reported problem");
    assert_eq!(guarded["stable"], false);
    assert_eq!(guarded["dis"].as_f64(), Some(0.0));
    let note = guarded["note"].as_str().unwrap();
    assert!(
        note.contains("toppled") && note.contains("max_com_drop"),
        "{note}"
    );

    let walker = "tests/golden/walker_genome.json";
    let (_, plain) = eval(walker, None);
    let (code, guarded) = eval(walker, Some(&guard));
    assert_eq!(code, Some(0));
    for k in ["dis", "rem", "failures", "stable"] {
        assert_eq!(plain[k], guarded[k], "{k}");
    }
    // The guard's value is checked like every other key.
    std::fs::write(&guard, "[evaluation]\nmax_com_drop = -1\n").unwrap();
    assert_clean_failure(
        &modevo(&["eval", walker, "--config", guard.to_str().unwrap()]),
        "evaluation.max_com_drop",
    );
}

/// `--threads` far above any machine's cores is refused before any thread starts, by
/// every command that takes it (100 000 threads take minutes to start, if the OS allows
/// them at all).
#[test]
fn absurd_thread_counts_are_refused_by_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let genome = "tests/golden/walker_genome.json";
    let out = d.join("out");
    let out = out.to_str().unwrap();
    let commands: Vec<Vec<&str>> = vec![
        vec![
            "run",
            "--config",
            "configs/quick.toml",
            "--out",
            out,
            "--threads",
            "100000",
        ],
        vec!["damage", genome, "--threads", "100000"],
        vec!["replay", genome, "--out", out, "--threads", "100000"],
        vec![
            "repertoire",
            genome,
            "--out",
            out,
            "--threads",
            "100000",
            "-q",
        ],
        vec!["crossval", genome, "--out", out, "--threads", "100000"],
        vec!["eval", genome, "--threads", "100000"],
    ];
    for args in commands {
        let o = modevo(&args);
        assert_clean_failure(&o, "100000");
        assert_clean_failure(&o, "at most");
    }
    // Other counts that ran until killed.
    let o = modevo(&["eval", genome, "--replicates", "65535"]);
    assert_clean_failure(&o, "--replicates must be between 1 and 1000, got 65535");
    let o = modevo(&["random", "--count", "99999999999", "--out", out]);
    assert_clean_failure(&o, "--count must be at most 100000");
    // A config's experiment.threads too, naming the key.
    let cfg = d.join("threads.toml");
    std::fs::write(&cfg, "[experiment]\nthreads = 100000\n").unwrap();
    let o = modevo(&["run", "--config", cfg.to_str().unwrap(), "--out", out]);
    assert_clean_failure(&o, "experiment.threads");
}

/// Durations and steps with no end are refused, naming the key or flag.
#[test]
fn endless_durations_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let genome = "tests/golden/walker_genome.json";
    for (text, key) in [
        (
            "[evaluation]\nsettle_time = 1e5\n",
            "evaluation.settle_time",
        ),
        (
            "[evaluation]\nduration = 9223372036854775807\n",
            "evaluation.duration",
        ),
        ("[physics]\ntimestep = 1e-300\n", "physics.timestep"),
    ] {
        let cfg = dir.path().join("endless.toml");
        std::fs::write(&cfg, text).unwrap();
        let o = modevo(&["eval", genome, "--config", cfg.to_str().unwrap()]);
        assert_clean_failure(&o, key);
        assert_clean_failure(&o, "endless.toml");
    }
}

/// The repertoire's batch sizes are bounded: `--batch 2147483647` asked for 51 GB at once
/// and aborted.
#[test]
fn repertoire_batch_sizes_are_bounded() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rep");
    for (flag, value) in [
        ("--batch", "2147483647"),
        ("--initial", "2147483647"),
        ("--bins", "65536"),
        ("--evaluations", "18446744073709551615"),
    ] {
        let o = modevo(&[
            "repertoire",
            "tests/golden/walker_genome.json",
            "--out",
            out.to_str().unwrap(),
            flag,
            value,
            "-q",
        ]);
        assert_clean_failure(&o, &format!("{flag} must be at most"));
    }
}

/// `bench --configs`: CPU time per generation of each config on the same seed and
/// population, the runs simulated, and each config's ratio to the last; a missing config
/// is named.
#[test]
fn bench_configs_compares_the_cost_per_generation() {
    let dir = tempfile::tempdir().unwrap();
    let tiny = "[development]\nmax_modules = 4\n[evaluation]\nsettle_time = 0.3\nduration = 0.5\n";
    let a = dir.path().join("robust.toml");
    let b = dir.path().join("plain.toml");
    std::fs::write(&a, format!("{tiny}replicates = 3\naggregate = \"worst\"\n")).unwrap();
    std::fs::write(&b, tiny).unwrap();
    let o = modevo(&[
        "bench",
        "--configs",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--population",
        "4",
        "--generations",
        "2",
        "--json",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("one JSON object");
    let ratios = v["cost_ratios"].as_array().unwrap();
    assert_eq!(ratios.len(), 2);
    assert_eq!(ratios[1].as_f64(), Some(1.0), "{out}");
    assert!(ratios[0].as_f64().unwrap().is_finite(), "{out}");
    for c in v["configs"].as_array().unwrap() {
        assert_eq!(c["cpu_s"].as_array().unwrap().len(), 2, "{out}");
        assert!(c["generation0_cpu_s"].as_f64().unwrap() > 0.0, "{out}");
    }
    let missing = dir.path().join("nope.toml");
    let o = modevo(&[
        "bench",
        "--configs",
        a.to_str().unwrap(),
        missing.to_str().unwrap(),
    ]);
    assert_clean_failure(&o, "nope.toml");
}

/// `bench --terrains`: the time per step of the walker on every benchmark terrain in every
/// engine (both MuJoCos and Rapier), flat first and its ratio 1; a robot that cannot be
/// read is named.
#[test]
fn bench_terrains_times_every_terrain_against_flat() {
    let o = modevo(&[
        "bench",
        "--terrains",
        // The thread's run time advances by scheduler ticks (4 ms): a 1 s run is ≥ 6 of them.
        "--seconds",
        "1",
        "--repeats",
        "1",
        "--json",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("one JSON object");
    assert_eq!(v["modules"].as_u64(), Some(7), "{out}");
    let costs = v["costs"].as_array().unwrap();
    let names: Vec<&str> = costs
        .iter()
        .map(|c| c["terrain"].as_str().unwrap())
        .collect();
    for t in ["flat", "slope_10", "rugged_0.05", "rugged_0.02", "steps"] {
        assert_eq!(names.iter().filter(|n| **n == t).count(), 3, "{t}: {out}");
    }
    let engines: std::collections::BTreeSet<&str> = costs
        .iter()
        .map(|c| c["engine"].as_str().unwrap())
        .collect();
    assert_eq!(engines, ["mujoco", "mujoco-4", "rapier"].into(), "{out}");
    for c in costs {
        assert_eq!(c["steps"].as_u64(), Some(500), "{out}");
        assert!(c["best_us_per_step"].as_f64().unwrap() > 0.0, "{out}");
        assert!(c["ratio_to_flat"].as_f64().unwrap().is_finite(), "{out}");
        if c["terrain"] == "flat" {
            assert_eq!(c["ratio_to_flat"].as_f64(), Some(1.0), "{out}");
        }
    }
    let o = modevo(&[
        "bench",
        "--terrains",
        "--genome",
        "nope.json",
        "--no-rapier",
    ]);
    assert_clean_failure(&o, "nope.json");
}

/// `bench --steps` is bounded: the controls of every step are drawn up front, and
/// `--steps 2147483648` aborted asking for 64 GiB.
#[test]
fn bench_steps_are_bounded() {
    let o = modevo(&[
        "bench",
        "--steps",
        "2147483648",
        "--stepping-only",
        "--no-rapier",
        "--no-stick",
    ]);
    assert_clean_failure(&o, "--steps must be at most 10000000");
}

/// `modevo args…`, killed if it has not ended within `secs` seconds (then the test fails
/// saying so instead of hanging).
fn modevo_within(args: &[&str], secs: u64) -> std::process::Output {
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_modevo"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed().as_secs() >= secs {
            let _ = child.kill();
            let _ = child.wait();
            panic!("modevo {args:?} still ran after {secs} s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// Files that are not regular files — a device that never ends, a FIFO that blocks, a
/// folder — are refused before they are read, wherever modevo reads a user's file: a
/// genome, a config, an MJCF model and what it includes, a height map, render's robot.
#[test]
fn devices_fifos_and_folders_are_refused_unread() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let fifo = d.join("fifo.csv");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.csv")).unwrap();
    std::fs::create_dir(d.join("folder.csv")).unwrap();
    let walker = "tests/golden/walker_genome.json";
    let s = |p: &std::path::Path| p.to_str().unwrap().to_owned();
    let config = |name: &str, body: &str| {
        let p = d.join(name);
        std::fs::write(&p, body).unwrap();
        s(&p)
    };
    let map = |file: &str| {
        format!("[environment]\nterrain = \"file\"\npath = \"{file}\"\nsize = [2, 2]\n")
    };
    let include = config(
        "include.xml",
        "<mujoco><include file=\"/dev/zero\"/></mujoco>",
    );
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["eval".into(), "/dev/zero".into()],
            "genome file /dev/zero: is a character device, not a regular file",
        ),
        (vec!["eval".into(), s(d)], "is a folder, not a regular file"),
        (
            vec![
                "eval".into(),
                walker.into(),
                "--config".into(),
                "/dev/zero".into(),
            ],
            "cannot read config file /dev/zero: is a character device, not a regular file",
        ),
        (
            vec!["sim".into(), "/dev/zero".into()],
            "cannot read MJCF file /dev/zero: is a character device",
        ),
        (
            vec!["sim".into(), include],
            "cannot read MJCF file /dev/zero: is a character device",
        ),
        (
            vec![
                "render".into(),
                "/dev/zero".into(),
                "--out".into(),
                s(&d.join("x.png")),
            ],
            "cannot read /dev/zero: is a character device",
        ),
        (
            vec![
                "eval".into(),
                walker.into(),
                "--config".into(),
                config("zero.toml", &map("zero.csv")),
            ],
            "`environment.path` is \"zero.csv\"",
        ),
        (
            vec![
                "eval".into(),
                walker.into(),
                "--config".into(),
                config("fifo.toml", &map("fifo.csv")),
            ],
            "fifo.csv: is a FIFO, not a regular file",
        ),
        (
            vec![
                "eval".into(),
                walker.into(),
                "--config".into(),
                config("folder.toml", &map("folder.csv")),
            ],
            "folder.csv: is a folder, not a regular file",
        ),
        (
            vec![
                "eval".into(),
                walker.into(),
                "--config".into(),
                config("dev.toml", &map("/dev/zero")),
            ],
            "unknown height-map format",
        ),
    ];
    for (args, needle) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = modevo_within(&args, 60);
        assert_clean_failure(&o, needle);
    }
    let o = modevo_within(&["eval", walker, "--config", &s(&d.join("zero.toml"))], 60);
    assert_clean_failure(&o, "zero.csv: is a character device, not a regular file");
    assert_clean_failure(&o, "zero.toml");
}

/// `repertoire --range 1e308` never drew archive.png (plotters' axis ticks over an
/// infinite span): the range is bounded by what a robot travels in a run. Other flags that
/// were accepted though meaningless, each refused naming the flag, before any file is read.
#[test]
fn meaningless_flags_are_refused_naming_the_flag() {
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("rep");
    let out = out.to_str().unwrap();
    let walker = "tests/golden/walker_genome.json";
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["repertoire", walker, "--out", out, "--range", "1e308", "-q"],
            "--range must be at most 1000 m",
        ),
        (
            vec![
                "repertoire",
                walker,
                "--out",
                out,
                "--evaluations",
                "0",
                "-q",
            ],
            "--evaluations, --bins and --batch must be at least 1",
        ),
        (
            vec!["recover", out, "--fail", "0", "--kappa", "nan"],
            "--kappa must be a finite number ≥ 0, got NaN",
        ),
        (
            vec!["recover", out, "--fail", "0", "--kappa", "inf"],
            "--kappa must be a finite number ≥ 0, got inf",
        ),
        (
            vec!["recover", out, "--fail", "0", "--kappa=-5"],
            "--kappa must be a finite number ≥ 0, got -5",
        ),
        (
            vec!["bench", "--ctrl-noise", "nan", "--stepping-only"],
            "--ctrl-noise must be a finite number ≥ 0, got NaN",
        ),
        (
            vec!["bench", "--ctrl-noise=-1", "--stepping-only"],
            "--ctrl-noise must be a finite number ≥ 0, got -1",
        ),
        (
            vec!["bench", "--seconds", "inf"],
            "--seconds must be a finite number of seconds > 0, got inf",
        ),
        (
            vec!["sim", "benches/models/snake5.xml", "--timestep", "1e308"],
            "--timestep must be at most 0.05 s",
        ),
        (
            vec!["render", walker, "--out", out, "--time", "nan"],
            "--time must be a finite number of seconds ≥ 0, got NaN",
        ),
    ];
    for (args, needle) in cases {
        let o = modevo_within(&args, 60);
        assert_clean_failure(&o, needle);
        assert!(o.stdout.is_empty(), "{args:?}: nothing ran");
    }
    assert!(
        !t.path().join("rep").exists(),
        "no repertoire folder was made"
    );
}

/// Config values docs/config.md says are refused but were accepted: the file, the key and
/// the reason, exit code 1, nothing run.
#[test]
fn unphysical_config_values_name_the_file_and_key() {
    let t = tempfile::tempdir().unwrap();
    let walker = "tests/golden/walker_genome.json";
    for (body, needle) in [
        (
            "[evaluation]\nweak_factor = nan\n",
            "`evaluation.weak_factor` must be a torque factor in (0, 1)",
        ),
        (
            "[evaluation]\nweak_factor = inf\n",
            "`evaluation.weak_factor` must be a torque factor in (0, 1)",
        ),
        (
            "[evaluation]\nweak_factor = -1\n",
            "`evaluation.weak_factor` must be a torque factor in (0, 1)",
        ),
        (
            "[evaluation]\ntarget_distance = 1e308\n",
            "`evaluation.target_distance` must be at most 1000 m",
        ),
        (
            "[environment]\nterrain = \"flat\"\nangle = 5\n",
            "`environment.angle` applies to terrain = \"slope\", not \"flat\"",
        ),
        (
            "[environment]\nterrain = \"slope\"\nangle = \"abc\"\n",
            "line 3, column 9 (`environment.angle`): invalid type: string \"abc\", expected f64",
        ),
        (
            "[environment]\nterrain = \"rugged\"\nsize = 1e-9\n",
            "`environment.size` = 1e-9 m is smaller than the wavelength (0.3 m, the default)",
        ),
    ] {
        let cfg = t.path().join("values.toml");
        std::fs::write(&cfg, body).unwrap();
        let o = modevo_within(&["eval", walker, "--config", cfg.to_str().unwrap()], 60);
        assert_clean_failure(&o, needle);
        assert_clean_failure(&o, "values.toml: ");
    }
}
