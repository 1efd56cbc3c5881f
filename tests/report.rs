//! `modevo report` and `modevo replay`: every output file on hand-made run folders, the
//! band statistics, and clear messages for bad input.

use modevo::config::Config;
use modevo::experiment::{Individual, CSV_HEADER};
use modevo::genome::examples::snake_genome;
use modevo::report::{band, bands_per_generation};
use std::path::Path;
use std::process::Command;

mod common;

use common::cli::{assert_clean_failure, eval_json, modevo, text};
use common::synthetic::{front_line, front_robot, start_run, write_costs};

const TINY: &str = r#"
[experiment]
name = "tiny"
seed = 7
runs = 2
population = 4
generations = 2
[evaluation]
settle_time = 0.5
duration = 1.0
[development]
max_modules = 6
"#;

/// A front robot of the snake: intact distance `dis`, worst failure progress `worst`.
fn individual(dis: f64, worst: f64) -> Individual {
    front_robot(snake_genome(), dis, worst)
}

/// generations.csv rows: (generation, best_dis, best_dis_worst_progress, best_rem_dis,
/// best_rem_worst_progress, hypervolume).
fn write_run(dir: &Path, index: usize, rows: &[(usize, f64, f64, f64, f64, f64)]) {
    let config = Config::from_toml(TINY, "tiny").unwrap();
    start_run(dir, "tiny", index, 100 + index as u64, &config);
    let mut csv = format!("{CSV_HEADER}\n");
    for &(g, bd, bdw, brd, brw, hv) in rows {
        csv.push_str(&format!(
            "{g},{},{hv},2,{bd},{bdw},0.9,{},{brd},{brw},0.1,1.2,0.01,40,10\n",
            4 * (g + 1),
            1.0 - brw
        ));
    }
    std::fs::write(dir.join("generations.csv"), csv).unwrap();
    // The other history files, consistent with the rows (front_size 2).
    let fronts: String = rows
        .iter()
        .flat_map(|&(g, ..)| (0..2).map(move |k| front_line(g, k, &individual(0.1, 0.05))))
        .collect();
    std::fs::write(dir.join("fronts.jsonl"), fronts).unwrap();
    write_costs(dir, rows.iter().map(|&(g, ..)| g));
}

/// An experiment folder: run_000 finished (final_front.json), run_001 still running (its
/// front only in fronts.jsonl, one generation behind).
fn synthetic_experiment(root: &Path) {
    let r0 = root.join("run_000");
    write_run(
        &r0,
        0,
        &[
            (0, 0.10, -0.05, 0.05, 0.01, 0.01),
            (1, 0.30, 0.10, 0.20, 0.10, 0.05),
            (2, 0.50, -0.20, 0.25, 0.12, 0.08),
        ],
    );
    // Mid-range robots (0.2 ≤ dis ≤ 0.4): 0.25 kept (ratio 0.4), 0.30 turned (ratio -0.2).
    let front = vec![
        individual(0.50, -0.20),
        individual(0.30, -0.06),
        individual(0.25, 0.10),
        individual(0.05, 0.04),
    ];
    std::fs::write(
        r0.join("final_front.json"),
        serde_json::to_string_pretty(&front).unwrap(),
    )
    .unwrap();
    let r1 = root.join("run_001");
    write_run(
        &r1,
        1,
        &[
            (0, 0.20, 0.05, 0.10, 0.03, 0.03),
            (1, 0.40, -0.10, 0.30, 0.15, 0.07),
        ],
    );
    // fronts.jsonl: generation 0's front, then generation 1's (the one the report uses).
    let mut jsonl = front_line(0, 0, &individual(0.9, 0.9));
    jsonl.push_str(&front_line(0, 1, &individual(0.8, 0.8)));
    for (k, ind) in [individual(0.40, 0.24), individual(0.20, 0.02)]
        .iter()
        .enumerate()
    {
        jsonl.push_str(&front_line(1, k, ind));
    }
    std::fs::write(r1.join("fronts.jsonl"), jsonl).unwrap();
}

fn csv_rows(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}

#[test]
fn report_on_synthetic_runs_writes_every_file() {
    let tmp = tempfile::tempdir().unwrap();
    let exp = tmp.path().join("exp");
    synthetic_experiment(&exp);
    let out = tmp.path().join("report");
    let o = modevo(&[
        "report",
        exp.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stdout}{stderr}");
    assert!(stdout.contains("report of 2 run(s)"), "{stdout}");
    // The interactive page, listed and self-contained (tests/browser.rs opens it).
    assert!(stdout.contains("index.html"), "{stdout}");
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(page.contains("data:image/png;base64,") && !page.contains("<script src"));
    for stem in [
        "fig3a_best_dis",
        "fig3b_best_rem",
        "fig4_fronts",
        "hypervolume",
    ] {
        let png = std::fs::read(out.join(format!("{stem}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}.png is a PNG");
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{stem}.svg"
        );
        assert!(
            svg.contains("generation") || stem == "fig4_fronts",
            "{stem}: axis label"
        );
    }
    for name in ["most_resilient", "fastest"] {
        for f in [
            "robot.xml",
            "controller.json",
            "genome.json",
            "config.toml",
            "pick.json",
        ] {
            let p = out.join("robots").join(name).join(f);
            assert!(p.is_file(), "{} missing", p.display());
        }
    }
    let fastest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("robots/fastest/pick.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(
        (fastest["run"].as_str(), fastest["dis"].as_f64()),
        (Some("run_000"), Some(0.5))
    );

    // bands.csv: generation 1 of best_dis over the two runs (0.30, 0.40); generation 2 has
    // only run_000.
    let bands = csv_rows(&out.join("bands.csv"));
    assert_eq!(
        bands[0].join(","),
        "column,generation,runs,median,q1,q3,min,max"
    );
    let row = |col: &str, g: &str| {
        bands
            .iter()
            .find(|r| r[0] == col && r[1] == g)
            .unwrap_or_else(|| panic!("no {col} {g}"))
            .iter()
            .skip(2)
            .map(|x| x.parse::<f64>().unwrap())
            .collect::<Vec<f64>>()
    };
    let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
    let r = row("best_dis", "1");
    assert!(close(&r, &[2.0, 0.35, 0.325, 0.375, 0.30, 0.40]), "{r:?}");
    let r = row("best_dis_worst_progress", "2");
    assert!(close(&r, &[1.0, -0.2, -0.2, -0.2, -0.2, -0.2]), "{r:?}");
    let r = row("hypervolume", "0");
    assert!(close(&r, &[2.0, 0.02, 0.015, 0.025, 0.01, 0.03]), "{r:?}");

    // fronts.csv: 4 robots of run_000, the 2 of run_001's generation 1 (not generation 0's).
    let fronts = csv_rows(&out.join("fronts.csv"));
    assert_eq!(fronts.len(), 1 + 4 + 2);
    assert!(
        fronts[5..].iter().all(|r| r[0] == "run_001" && r[1] == "1"),
        "{fronts:?}"
    );

    // summary.csv: the extremes and the check of the paper's reading.
    let summary = csv_rows(&out.join("summary.csv"));
    let header = &summary[0];
    assert!(
        summary.iter().all(|r| r.len() == header.len()),
        "{summary:?}"
    );
    let col =
        |row: &[String], name: &str| row[header.iter().position(|h| h == name).unwrap()].clone();
    let r0 = &summary[1];
    assert_eq!(col(r0, "run"), "run_000");
    assert_eq!(col(r0, "fastest_dis"), "0.5");
    assert_eq!(col(r0, "fastest_worst_progress"), "-0.2");
    assert_eq!(col(r0, "resilient_dis"), "0.25");
    assert_eq!(
        (col(r0, "mid_n"), col(r0, "mid_kept_direction")),
        ("2".into(), "1".into())
    );
    let ratio: f64 = col(r0, "mid_median_ratio").parse().unwrap();
    assert!(
        (ratio - 0.1).abs() < 1e-12,
        "median of 0.4 and -0.2: {ratio}"
    );
    let r1 = &summary[2];
    assert_eq!(
        (col(r1, "generation"), col(r1, "front_size")),
        ("1".into(), "2".into())
    );
    assert_eq!(col(r1, "front_distinct"), "2");
    // Pooled: 0.25 (0.4), 0.30 (-0.2), 0.40 (0.6), 0.20 (0.1) → 3 of 4 kept, median 0.25.
    let all = &summary[3];
    assert_eq!(col(all, "run"), "all");
    assert_eq!(
        (col(all, "mid_n"), col(all, "mid_kept_direction")),
        ("4".into(), "3".into())
    );
    let ratio: f64 = col(all, "mid_median_ratio").parse().unwrap();
    assert!((ratio - 0.25).abs() < 1e-12, "{ratio}");

    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    for needle in [
        "![Fig. 3a](fig3a_best_dis.png)",
        "![Fig. 4](fig4_fronts.png)",
        "| run_000 |",
        "3 of them (75 %)",
        "in progress",
        "robots/most_resilient/robot.xml",
    ] {
        assert!(md.contains(needle), "summary.md lacks {needle:?}:\n{md}");
    }
}

#[test]
fn a_single_run_folder_reports_into_its_own_report_folder() {
    let tmp = tempfile::tempdir().unwrap();
    synthetic_experiment(tmp.path());
    let run = tmp.path().join("run_000");
    let o = modevo(&["report", run.to_str().unwrap()]);
    assert!(o.status.success(), "{:?}", text(&o));
    assert!(run.join("report/summary.md").is_file());
    assert!(run.join("report/fig3a_best_dis.png").is_file());
}

#[test]
fn band_statistics_on_hand_made_data() {
    // numpy.percentile([0.1, 0.4, 0.2, 0.3], [25, 50, 75]) == [0.175, 0.25, 0.325]
    let b = band(&[0.1, 0.4, 0.2, 0.3]).unwrap();
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    assert!(
        close(b.q1, 0.175) && close(b.median, 0.25) && close(b.q3, 0.325),
        "{b:?}"
    );
    assert_eq!((b.n, b.min, b.max), (4, 0.1, 0.4));
    let runs = vec![
        vec![(0, 1.0), (1, 5.0)],
        vec![(0, 3.0)],
        vec![(0, 2.0), (1, 7.0)],
    ];
    let per_gen = bands_per_generation(&runs);
    assert_eq!(per_gen.len(), 2);
    let (g0, b0) = per_gen[0];
    assert_eq!((g0, b0.n, b0.median, b0.q1, b0.q3), (0, 3, 2.0, 1.5, 2.5));
    let (g1, b1) = per_gen[1];
    assert_eq!((g1, b1.n, b1.median, b1.min, b1.max), (1, 2, 6.0, 5.0, 7.0));
}

#[test]
fn a_folder_that_is_not_a_run_is_refused_clearly() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("notes.txt"), "hello").unwrap();
    let o = modevo(&["report", tmp.path().to_str().unwrap()]);
    assert_clean_failure(&o, "is not a modevo run folder (no run.json)");
    // An experiment folder whose run_* folder is not a run either.
    std::fs::create_dir(tmp.path().join("run_000")).unwrap();
    let o = modevo(&["report", tmp.path().to_str().unwrap()]);
    assert_clean_failure(&o, "run_000 is not a modevo run folder");
    let o = modevo(&["report", "/no/such/folder"]);
    assert_clean_failure(&o, "/no/such/folder does not exist");
}

#[test]
fn a_run_with_no_generations_yet_is_refused_clearly() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run_000");
    write_run(&run, 0, &[]);
    let o = modevo(&["report", run.to_str().unwrap()]);
    assert_clean_failure(&o, "has no generations yet");
    assert_clean_failure(&o, "generations.csv");
}

#[test]
fn an_unreadable_generations_file_names_the_file_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run_000");
    write_run(&run, 0, &[(0, 0.1, 0.0, 0.1, 0.0, 0.0)]);
    let p = run.join("generations.csv");
    let mut csv = std::fs::read_to_string(&p).unwrap();
    csv.push_str("1,8,oops,2,0.1,0,0.9,0.9,0.1,0,0.1,1.2,0.01,40,10\n");
    std::fs::write(&p, csv).unwrap();
    let o = modevo(&["report", run.to_str().unwrap()]);
    assert_clean_failure(&o, "generations.csv, line 3");
    assert_clean_failure(&o, "hypervolume");
    std::fs::write(run.join("final_front.json"), "[{\"genome\": 3}]").unwrap();
    write_run(&run, 0, &[(0, 0.1, 0.0, 0.1, 0.0, 0.0)]);
    assert_clean_failure(
        &modevo(&["report", run.to_str().unwrap()]),
        "final_front.json",
    );
}

#[test]
fn a_bad_font_is_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    synthetic_experiment(tmp.path());
    let not_a_font = tmp.path().join("font.ttf");
    std::fs::write(&not_a_font, "not a font").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_modevo"))
        .args(["report", tmp.path().to_str().unwrap()])
        .env("MODEVO_FONT", &not_a_font)
        .output()
        .unwrap();
    assert_clean_failure(&o, "font.ttf is not a TrueType/OpenType font");
}

#[test]
fn replay_writes_trajectories_and_a_top_view() {
    let tmp = tempfile::tempdir().unwrap();
    let genome = tmp.path().join("snake.json");
    snake_genome().save(&genome).unwrap();
    let config = tmp.path().join("short.toml");
    std::fs::write(&config, "[evaluation]\nsettle_time = 0.5\nduration = 1.0\n").unwrap();
    let out = tmp.path().join("replay");
    let args = |extra: &[&str]| {
        let mut v = vec![
            "replay",
            genome.to_str().unwrap(),
            "--config",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        v.extend_from_slice(extra);
        v.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let run = |extra: &[&str]| {
        let a = args(extra);
        modevo(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let o = run(&[]);
    assert!(o.status.success(), "{:?}", text(&o));
    let csv = csv_rows(&out.join("trajectories.csv"));
    assert_eq!(csv[0].join(","), "run,mode,joint,t,x,y,z");
    assert!(csv.iter().all(|r| r.len() == 7));
    let runs: std::collections::BTreeSet<String> = csv[1..]
        .iter()
        .map(|r| format!("{}{}{}", r[0], r[1], r[2]))
        .collect();
    let expected: std::collections::BTreeSet<String> = [
        "intact",
        "damagedpassive0",
        "damagedpassive1",
        "damagedpassive2",
        "damagedpassive3",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    assert_eq!(runs, expected, "the snake has 4 joints");
    // 1 s at the control rate, plus the start sample, per run.
    let last_t: f64 = csv[1..].iter().rev().find(|r| r[0] == "intact").unwrap()[3]
        .parse()
        .unwrap();
    assert!((last_t - 1.0).abs() < 0.02, "{last_t}");
    let png = std::fs::read(out.join("paths.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(out.join("paths.svg").is_file());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("replay.json")).unwrap()).unwrap();
    assert_eq!(summary["joints"], 4);
    assert_eq!(summary["damaged_runs"].as_array().unwrap().len(), 4);

    // Only joint 2's failure.
    let o = run(&["--fail", "2"]);
    assert!(o.status.success(), "{:?}", text(&o));
    let csv = csv_rows(&out.join("trajectories.csv"));
    assert!(csv[1..].iter().all(|r| r[0] == "intact" || r[2] == "2"));
    assert!(csv[1..].iter().any(|r| r[2] == "2"));

    assert_clean_failure(
        &run(&["--fail", "9"]),
        "no joint 9: the robot has 4 joint(s), numbered 0–3",
    );
}

/// The luck checks re-run what `modevo eval` runs: the replicates' range of dis is that of
/// `eval --replicates 8` with the held-out replicate seed, Rapier's dis that of `eval
/// --engine rapier`; the fastest robots are checked first, as many as asked.
#[test]
fn luck_checks_repeat_eval_in_both_engines() {
    let tmp = tempfile::tempdir().unwrap();
    let exp = tmp.path().join("exp");
    synthetic_experiment(&exp);
    let out = tmp.path().join("report");
    let o = modevo(&[
        "report",
        exp.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--luck-checks",
        "2",
    ]);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stdout}{stderr}");
    assert!(stdout.contains("luck checks: "), "{stdout}");
    let rows = csv_rows(&out.join("luck.csv"));
    assert_eq!(rows.len(), 3, "a header and two robots: {rows:?}");
    // The two fastest of both fronts: run_000's 0.50 m and run_001's 0.40 m.
    assert_eq!(rows[1][..3], ["run_000", "0", "0.5"]);
    assert_eq!(rows[2][..3], ["run_001", "0", "0.4"]);
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains("## Luck checks"), "{summary}");

    let genome = tmp.path().join("snake.json");
    snake_genome().save(&genome).unwrap();
    let config = tmp.path().join("held_out.toml");
    std::fs::write(
        &config,
        TINY.replace("[evaluation]\n", "[evaluation]\nreplicate_seed = 1000\n"),
    )
    .unwrap();
    let eval = |extra: &[&str]| -> serde_json::Value {
        let (code, v) = eval_json(&genome, &config, extra);
        assert_eq!(code, Some(0), "{v}");
        v
    };
    let m = eval(&["--replicates", "8"]);
    let dis: Vec<f64> = m["replicates"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["dis"].as_f64().unwrap())
        .collect();
    assert_eq!(dis.len(), 8);
    let lo = dis.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = dis.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let r = eval(&["--engine", "rapier"]);
    for row in &rows[1..] {
        let num = |k: usize| row[k].parse::<f64>().unwrap();
        assert_eq!(num(4), dis[0], "nominal dis");
        assert_eq!([num(5), num(6)], [lo, hi], "replicate range");
        assert_eq!(num(8), r["dis"].as_f64().unwrap(), "Rapier dis");
        assert!((num(9) - r["dis"].as_f64().unwrap() / dis[0]).abs() < 1e-12);
    }
}
