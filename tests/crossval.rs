//! `modevo crossval` and `modevo eval --engine rapier` as a user runs them.

mod common;

use common::cli::{assert_clean_failure, modevo, ok};
use modevo::genome::examples::{quadruped_genome, snake_genome};

const SHORT: &str = "[evaluation]\nsettle_time = 0.5\nduration = 1.0\n";

#[test]
fn eval_in_rapier_reports_the_engine() {
    let t = tempfile::tempdir().unwrap();
    let g = t.path().join("snake.json");
    snake_genome().save(&g).unwrap();
    let cfg = t.path().join("short.toml");
    std::fs::write(&cfg, SHORT).unwrap();
    let args = |engine| {
        vec![
            "eval".to_string(),
            g.display().to_string(),
            "--config".into(),
            cfg.display().to_string(),
            "--json".into(),
            "--engine".into(),
            engine,
        ]
    };
    let run = |engine: &str| {
        let a = args(engine.to_string());
        let v: serde_json::Value = serde_json::from_str(
            ok(&modevo(&a.iter().map(|s| s.as_str()).collect::<Vec<_>>())).trim(),
        )
        .unwrap();
        v
    };
    let r = run("rapier");
    assert_eq!(r["engine"], "rapier");
    assert_eq!(r["stable"], true);
    assert_eq!(r["failures"].as_array().unwrap().len(), 4);
    assert_eq!(run("mujoco")["engine"], "mujoco");
    let o = modevo(&["eval", g.to_str().unwrap(), "--engine", "bullet"]);
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn crossval_of_genome_files_writes_table_summary_and_plots() {
    let t = tempfile::tempdir().unwrap();
    let (a, b) = (t.path().join("snake.json"), t.path().join("quadruped.json"));
    snake_genome().save(&a).unwrap();
    quadruped_genome().save(&b).unwrap();
    // A front file: a list of {genome, evaluation}; the evaluation is not read.
    let front = t.path().join("final_front.json");
    let item = |g: modevo::Genome| serde_json::json!({ "genome": g, "evaluation": null });
    std::fs::write(
        &front,
        serde_json::to_string(&vec![item(snake_genome()), item(quadruped_genome())]).unwrap(),
    )
    .unwrap();
    let cfg = t.path().join("short.toml");
    std::fs::write(&cfg, SHORT).unwrap();
    let out = t.path().join("cv");
    let o = modevo(&[
        "crossval",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        front.to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let s: serde_json::Value = serde_json::from_str(ok(&o).trim()).unwrap();
    // The front's two items are the two files' robots again: two distinct robots.
    assert_eq!(s["genomes"], 4);
    assert_eq!(s["robots"], 2);
    assert_eq!(s["stable_both"], 2);
    assert_eq!(s["engines"], serde_json::json!(["mujoco", "rapier"]));
    for k in [
        "spearman_dis",
        "spearman_rem",
        "spearman_failure_progress",
        "heading_agreement",
        "resilient_kept",
        "walk_in_one_only",
    ] {
        assert!(s.get(k).is_some(), "summary lacks {k}: {s}");
    }
    let csv = std::fs::read_to_string(out.join("crossval.csv")).unwrap();
    assert!(csv.starts_with("robot,copies,modules,joints,"));
    assert_eq!(csv.lines().count(), 3, "{csv}");
    assert!(csv.contains("\nsnake,1,5,4,true,true,"), "{csv}");
    assert!(csv.contains("\nquadruped,1,10,9,"), "{csv}");
    let md = std::fs::read_to_string(out.join("crossval.md")).unwrap();
    assert!(md.contains("Spearman"));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("crossval.json")).unwrap()).unwrap();
    let rows = j["robots"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    // Front items are numbered, and named as the copies they are.
    assert_eq!(rows[0]["copies"], serde_json::json!(["00"]));
    assert_eq!(rows[1]["copies"], serde_json::json!(["01"]));
    for png in ["dis_scatter.png", "rem_scatter.png"] {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG"), "{png}");
        let svg = std::fs::read_to_string(out.join(png).with_extension("svg")).unwrap();
        assert!(svg.contains("<svg") && svg.contains("rapier"), "{png}");
    }
}

#[test]
fn crossval_counts_a_population_of_copies_once_in_any_two_engines() {
    let t = tempfile::tempdir().unwrap();
    // A final population as selection leaves it: five copies of one robot, one other.
    let front = t.path().join("final_front.json");
    let item = |g: modevo::Genome| serde_json::json!({ "genome": g, "evaluation": null });
    let mut population = vec![item(snake_genome()); 5];
    population.insert(2, item(quadruped_genome()));
    std::fs::write(&front, serde_json::to_string(&population).unwrap()).unwrap();
    let cfg = t.path().join("short.toml");
    std::fs::write(&cfg, SHORT).unwrap();
    let out = t.path().join("cv");
    let args = |engines: &str| {
        modevo(&[
            "crossval",
            front.to_str().unwrap(),
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--engines",
            engines,
            "--json",
        ])
    };
    let s: serde_json::Value = serde_json::from_str(ok(&args("mujoco-4,mujoco")).trim()).unwrap();
    assert_eq!(s["genomes"], 6);
    assert_eq!(s["robots"], 2, "{s}");
    assert_eq!(s["engines"], serde_json::json!(["mujoco-4", "mujoco"]));
    assert_eq!(s["versions"][1], "2.2.2");
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("crossval.json")).unwrap()).unwrap();
    let rows = j["robots"].as_array().unwrap();
    assert_eq!(rows[0]["label"], "00");
    assert_eq!(
        rows[0]["copies"],
        serde_json::json!(["01", "03", "04", "05"])
    );
    assert_eq!(rows[1]["label"], "02");
    // Each side is its engine's `eval`, bit for bit.
    let snake = t.path().join("snake.json");
    snake_genome().save(&snake).unwrap();
    for (engine, side) in [("mujoco-4", "reference"), ("mujoco", "other")] {
        let e: serde_json::Value = serde_json::from_str(
            ok(&modevo(&[
                "eval",
                snake.to_str().unwrap(),
                "--config",
                cfg.to_str().unwrap(),
                "--engine",
                engine,
                "--json",
            ]))
            .trim(),
        )
        .unwrap();
        assert_eq!(rows[0][side]["dis"], e["dis"], "{engine}");
        assert_eq!(rows[0][side]["rem"], e["rem"], "{engine}");
    }
    let md = std::fs::read_to_string(out.join("crossval.md")).unwrap();
    assert!(md.contains("2 distinct robots (of 6 genomes)"), "{md}");
    for bad in ["rapier,rapier", "mujoco-4", "mujoco,bullet"] {
        let o = args(bad);
        assert_eq!(o.status.code(), Some(1), "{bad}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("--engines"),
            "{bad}"
        );
    }
}

#[test]
fn crossval_refuses_what_is_not_a_genome() {
    let t = tempfile::tempdir().unwrap();
    let p = t.path().join("notes.json");
    std::fs::write(&p, "[1, 2, 3]").unwrap();
    let o = modevo(&["crossval", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    // The file and the item: "notes.json: invalid genome: `[0]` is not a genome: …".
    assert!(
        err.contains("notes.json") && err.contains("`[0]` is not a genome"),
        "{err}"
    );
    let o = modevo(&["crossval", t.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn rapier_refuses_a_failure_mode_it_cannot_simulate() {
    let t = tempfile::tempdir().unwrap();
    let genome = t.path().join("snake.json");
    snake_genome().save(&genome).unwrap();
    let config = t.path().join("locked.toml");
    std::fs::write(&config, "[evaluation]\nfailure_modes = [\"locked\"]\n").unwrap();
    let o = modevo(&[
        "crossval",
        genome.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
        "--out",
        t.path().join("cv").to_str().unwrap(),
    ]);
    assert_clean_failure(&o, "locked.toml: evaluation.failure_modes");
    assert!(!t.path().join("cv").exists(), "nothing written");
    let eval = |engine: &str| {
        modevo(&[
            "eval",
            genome.to_str().unwrap(),
            "--config",
            config.to_str().unwrap(),
            "--engine",
            engine,
        ])
    };
    assert_clean_failure(&eval("rapier"), "locked.toml: evaluation.failure_modes");
    ok(&eval("mujoco"));
}
