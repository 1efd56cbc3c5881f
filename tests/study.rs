//! Studies (`modevo study`, `modevo compare`, src/study): a tiny study of 2 conditions × 2
//! runs × 2 generations end to end — run, kill -9 and resume, status, compare, Slurm — and
//! clear errors for bad study files.

mod common;

use common::cli::{assert_clean_failure, kill_after, modevo, ok, submit_task_0};
use common::run_folder::run_results;
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};

const BASE: &str = r#"
[experiment]
name = "tiny"
seed = 7
population = 4
generations = 2
[evaluation]
settle_time = 0.5
duration = 1.0
[development]
max_modules = 4
"#;

const STUDY: &str = r#"
[study]
name = "tiny"
base = "base.toml"
runs = 2

[conditions.paper]

[conditions.blind.task]
kind = "damage_blind"
"#;

/// The study file (and its base) in `dir`.
fn study_file(dir: &Path, study: &str) -> PathBuf {
    std::fs::write(dir.join("base.toml"), BASE).unwrap();
    let p = dir.join("study.toml");
    std::fs::write(&p, study).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Every run folder's result files, condition by condition.
fn all_results(out: &Path) -> Vec<Vec<(String, String)>> {
    ["blind", "paper"]
        .iter()
        .flat_map(|c| (0..2).map(move |r| out.join(c).join(format!("run_00{r}"))))
        .map(|d| run_results(&d, true))
        .collect()
}

#[test]
fn a_tiny_study_runs_resumes_after_kill_9_and_compares() {
    let t = tempfile::tempdir().unwrap();
    let study = study_file(t.path(), STUDY);
    let reference = t.path().join("reference");
    let start = std::time::Instant::now();
    ok(&modevo(&["study", s(&study), "--out", s(&reference), "-q"]));
    let whole = start.elapsed();
    let expected = all_results(&reference);
    // Conditions share seeds: generation 0 of run k is the same population in both.
    let gen0 = |c: &str| {
        let csv =
            std::fs::read_to_string(reference.join(c).join("run_000/generations.csv")).unwrap();
        csv.lines()
            .nth(1)
            .unwrap()
            .split(',')
            .nth(4)
            .unwrap()
            .to_owned()
    };
    assert_eq!(gen0("paper"), gen0("blind"), "best dis of generation 0");
    // Killed at random moments, then resumed: the same files.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(27);
    let mut kills = 0;
    for k in 0..2 {
        let out = t.path().join(format!("killed_{k}"));
        let at = whole.mul_f64(rng.random_range(0.1..0.8));
        if !kill_after(&["study", s(&study), "--out", s(&out), "-q"], at) {
            kills += 1;
        }
        if out.join("study.toml").exists() {
            ok(&modevo(&["resume", s(&out), "-q"]));
        } else {
            ok(&modevo(&["study", s(&study), "--out", s(&out), "-q"]));
        }
        assert!(all_results(&out) == expected, "killed after {at:?}");
    }
    assert!(kills >= 1, "no kill landed before the end ({whole:?})");
    // status lists every run of every condition.
    let st = ok(&modevo(&["status", s(&reference)]));
    for label in [
        "blind/run_000",
        "blind/run_001",
        "paper/run_000",
        "paper/run_001",
    ] {
        assert!(st.contains(label), "{st}");
    }
    assert!(st.contains("4 of 4 runs finished"), "{st}");
    // compare: figures, CSVs and the table.
    let cmp = t.path().join("cmp");
    ok(&modevo(&["compare", s(&reference), "--out", s(&cmp)]));
    for f in [
        "compare.md",
        "runs.csv",
        "robots.csv",
        "comparisons.csv",
        "hypervolume.png",
        "box_hypervolume.png",
    ] {
        assert!(cmp.join(f).is_file(), "{f}");
    }
    let runs = std::fs::read_to_string(cmp.join("runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 1 + 4, "{runs}");
    let table = std::fs::read_to_string(cmp.join("comparisons.csv")).unwrap();
    let mut rows = 0;
    for line in table.lines().skip(1) {
        rows += 1;
        let f: Vec<&str> = line.split(',').collect();
        let (p, holm, a12): (f64, f64, f64) = (
            f[12].parse().unwrap(),
            f[13].parse().unwrap(),
            f[15].parse().unwrap(),
        );
        assert!(
            (0.0..=1.0).contains(&p) && holm >= p && holm <= 1.0,
            "{line}"
        );
        assert!((0.0..=1.0).contains(&a12), "{line}");
        assert_eq!((f[1], f[2]), ("blind", "paper"), "{line}");
    }
    assert!(rows >= 2, "{table}");
    let robots = std::fs::read_to_string(cmp.join("robots.csv")).unwrap();
    assert!(
        robots.lines().next().unwrap().contains("snake_likeness"),
        "{robots}"
    );
    // compare refuses what is not a study.
    assert_clean_failure(
        &modevo(&["compare", s(&reference.join("paper"))]),
        "not a study folder",
    );
}

#[test]
fn one_task_of_a_study_as_slurm_runs_it() {
    let t = tempfile::tempdir().unwrap();
    study_file(t.path(), STUDY);
    // Task 3 = condition 1 (paper, in name order), run 1.
    ok(&modevo(&[
        "run",
        "--config",
        s(&t.path().join("study.toml")),
        "--out",
        s(&t.path().join("one")),
        "--run-index",
        "3",
        "-q",
    ]));
    assert!(t
        .path()
        .join("one/paper/run_001/final_front.json")
        .is_file());
    assert!(!t.path().join("one/paper/run_000").exists());
    assert!(!t.path().join("one/blind/run_001").exists());
    assert_clean_failure(
        &modevo(&[
            "study",
            s(&t.path().join("study.toml")),
            "--out",
            s(&t.path().join("x")),
            "--task",
            "4",
        ]),
        "task 4 is out of range",
    );
    // submit.sh sizes the array from the study and task 0 runs blind/run_000.
    let o = submit_task_0(t.path(), "study.toml", "slurm");
    assert_eq!(ok(&o).trim(), "4242");
    let log = std::fs::read_to_string(t.path().join("slurm/task.log")).unwrap();
    assert!(
        t.path()
            .join("slurm/blind/run_000/final_front.json")
            .is_file(),
        "{log}"
    );
}

#[test]
fn bad_study_files_are_clear_errors() {
    let t = tempfile::tempdir().unwrap();
    let cases = [
        ("[conditions.a]\n", "`study` is missing"),
        (
            "[study]\nname = \"s\"\nbase = \"base.toml\"\nruns = 0\n[conditions.a]\n",
            "study.runs",
        ),
        (
            "[study]\nname = \"s\"\nbase = \"base.toml\"\nruns = 1\n",
            "`conditions`",
        ),
        (
            "[study]\nname = \"s\"\nbase = \"nope.toml\"\nruns = 1\n[conditions.a]\n",
            "nope.toml",
        ),
        (
            "[study]\nname = \"s\"\nruns = 1\n[experiment]\nseed = 1\n[conditions.a]\n",
            "`experiment` is not a study key",
        ),
        (
            "[study]\nname = \"s\"\nruns = 1\n[conditions.a.evaluation]\nduraton = 1\n",
            "condition a",
        ),
        (
            "[study]\nname = \"s\"\nruns = 1\n[conditions.a.task]\nkind = \"nope\"\n",
            "unknown task",
        ),
        (
            "[study]\nname = \"s s\"\nruns = 1\n[conditions.a]\n",
            "study.name",
        ),
    ];
    for (text, needle) in cases {
        let p = study_file(t.path(), text);
        let o = modevo(&["study", s(&p), "--out", s(&t.path().join("out"))]);
        assert_clean_failure(&o, needle);
    }
    // Another study into a folder that holds one.
    let p = study_file(t.path(), STUDY);
    let out = t.path().join("taken");
    ok(&modevo(&[
        "study",
        s(&p),
        "--out",
        s(&out),
        "--task",
        "0",
        "-q",
    ]));
    let other = study_file(t.path(), &STUDY.replace("runs = 2", "runs = 3"));
    assert_clean_failure(
        &modevo(&["study", s(&other), "--out", s(&out)]),
        "holds another study",
    );
}
