//! Studies (`modevo study`, `modevo compare`, crates/evolve/src/study): a tiny study of 2 conditions × 2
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

/// Replaces `from` by `to` in the file at `p`.
fn replace_in(p: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(p).unwrap();
    assert!(text.contains(from), "{from:?} in {}", p.display());
    std::fs::write(p, text.replace(from, to)).unwrap();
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
        "--array-index",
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
            "--task", // the old name of --array-index
            "4",
        ]),
        "array index 4 is out of range",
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
        // The study sets these: an overlay of them would be ignored.
        (
            "[study]\nname = \"s\"\nruns = 1\n[conditions.a.experiment]\nruns = 3\n",
            "`conditions.a.experiment.runs` is set by the study",
        ),
        (
            "[study]\nname = \"s\"\nruns = 1\n[conditions.a.experiment]\nname = \"x\"\n",
            "`conditions.a.experiment.name` is set by the study",
        ),
        // A study folder holds run_* folders and its own files beside the conditions'.
        (
            "[study]\nname = \"s\"\nruns = 1\n[conditions.run_000]\n",
            "cannot name a condition",
        ),
        (
            "[study]\nname = \"s\"\nruns = 1\n[conditions.compare]\n",
            "cannot name a condition",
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
        "--array-index",
        "0",
        "-q",
    ]));
    let other = study_file(t.path(), &STUDY.replace("runs = 2", "runs = 3"));
    assert_clean_failure(
        &modevo(&["study", s(&other), "--out", s(&out)]),
        "holds another study",
    );
    // The same conditions with another value: another study too, naming the key.
    let other = study_file(
        t.path(),
        &format!("{STUDY}\n[conditions.paper.evaluation]\nduration = 0.8\n"),
    );
    assert_clean_failure(
        &modevo(&["study", s(&other), "--out", s(&out)]),
        "condition paper: `evaluation.duration` is 0.8",
    );
}

/// A study folder as a kill leaves it in its first second: the seal written, study.toml
/// and the conditions' configs (or some of them) not yet.
#[test]
fn a_study_killed_in_its_first_second_resumes_to_the_same_results() {
    let t = tempfile::tempdir().unwrap();
    let study = study_file(t.path(), STUDY);
    let reference = t.path().join("reference");
    ok(&modevo(&["study", s(&study), "--out", s(&reference), "-q"]));
    let expected = all_results(&reference);
    for (k, keep_paper) in [false, true].into_iter().enumerate() {
        let out = t.path().join(format!("early_{k}"));
        // Only the first steps of a study's preparation, as modevo takes them.
        ok(&modevo(&[
            "study",
            s(&study),
            "--out",
            s(&out),
            "--task",
            "0",
            "-q",
        ]));
        std::fs::remove_file(out.join("study.toml")).unwrap();
        std::fs::remove_dir_all(out.join("blind")).unwrap();
        if !keep_paper {
            std::fs::remove_dir_all(out.join("paper")).unwrap();
        }
        let st = modevo(&["status", s(&out)]);
        assert_eq!(st.status.code(), Some(2), "{:?}", common::cli::text(&st));
        ok(&modevo(&["resume", s(&out), "-q"]));
        assert!(all_results(&out) == expected, "case {k}");
    }
    // And real kills in the first second: whatever they leave, resume (or the same
    // command again, when nothing was written yet) ends in the same results.
    for (k, ms) in [5u64, 30, 120, 400].into_iter().enumerate() {
        let out = t.path().join(format!("killed_{k}"));
        kill_after(
            &["study", s(&study), "--out", s(&out), "-q"],
            std::time::Duration::from_millis(ms),
        );
        if out.join("study.json").exists() || out.join("study.toml").exists() {
            ok(&modevo(&["resume", s(&out), "-q"]));
        } else {
            ok(&modevo(&["study", s(&study), "--out", s(&out), "-q"]));
        }
        assert!(all_results(&out) == expected, "killed after {ms} ms");
    }
}

#[test]
fn edited_study_records_are_refused_unless_accepted() {
    let t = tempfile::tempdir().unwrap();
    let study = study_file(t.path(), STUDY);
    let base = t.path().join("base_study");
    ok(&modevo(&[
        "study",
        s(&study),
        "--out",
        s(&base),
        "--task",
        "0",
        "-q",
    ]));
    let fresh = |name: &str| {
        let out = t.path().join(name);
        ok(&modevo(&[
            "study",
            s(&study),
            "--out",
            s(&out),
            "--task",
            "0",
            "-q",
        ]));
        out
    };
    // `runs` in study.toml.
    let out = fresh("runs");
    replace_in(&out.join("study.toml"), "runs = 2", "runs = 3");
    assert_clean_failure(
        &modevo(&["resume", s(&out), "-q"]),
        "`runs` is 3, the study was started with 2",
    );
    let st = modevo(&["status", s(&out)]);
    assert_eq!(st.status.code(), Some(2));
    assert!(
        common::cli::text(&st).0.contains("study problem"),
        "{:?}",
        common::cli::text(&st)
    );
    // A value in a condition's config.toml.
    let out = fresh("value");
    replace_in(
        &out.join("blind/config.toml"),
        "duration = 1.0",
        "duration = 0.7",
    );
    assert_clean_failure(
        &modevo(&["resume", s(&out), "-q"]),
        "`evaluation.duration` is 0.7",
    );
    assert_clean_failure(
        &modevo(&["compare", s(&out)]),
        "`evaluation.duration` is 0.7",
    );
    // An empty condition config: refused, and status says so.
    let out = fresh("empty");
    std::fs::write(out.join("blind/config.toml"), "").unwrap();
    assert_clean_failure(&modevo(&["resume", s(&out), "-q"]), "is empty");
    assert_clean_failure(
        &modevo(&["study", s(&study), "--out", s(&out), "-q"]),
        "is empty",
    );
    let st = modevo(&["status", s(&out)]);
    assert_eq!(st.status.code(), Some(2), "{:?}", common::cli::text(&st));
    // Accepted: recorded in study.json and shown by status.
    let out = fresh("accepted");
    replace_in(&out.join("study.toml"), "runs = 2", "runs = 1");
    ok(&modevo(&["resume", s(&out), "--accept-edits", "-q"]));
    let st = ok(&modevo(&["status", s(&out)]));
    assert!(
        st.contains("study amended") && st.contains("`runs` is 1"),
        "{st}"
    );
    assert!(st.contains("2 of 2 runs finished"), "{st}");
}
