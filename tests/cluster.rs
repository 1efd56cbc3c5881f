//! Running on a cluster without the cluster: the contracts the Slurm job scripts rely on
//! (docs/cluster.md). The real single-host Slurm test is scripts/slurm/test-cluster.sh.
//!
//! - `SLURM_ARRAY_TASK_ID` picks the run folder; a repeated `modevo run` continues it;
//! - SIGTERM (scancel, preemption, requeue) checkpoints and stops, and the run continued
//!   afterwards ends identical to an uninterrupted one;
//! - `modevo status` reads run folders, as text and JSON;
//! - scripts/slurm/: the scripts parse, submit.sh turns the config into the right sbatch
//!   call (checked with a stand-in sbatch), experiment.sbatch runs a task outside Slurm.

mod common;

use common::cli::ok;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const TINY: &str = "tests/cluster/tiny.toml";

fn modevo() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_modevo"));
    c.env_remove("SLURM_ARRAY_TASK_ID");
    c
}

fn run_tiny(out: &Path, extra: &[&str]) -> Output {
    modevo()
        .args(["run", "--config", TINY, "--quiet", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

/// What an interruption must not change: every result file (docs/runs.md), wall times
/// aside.
fn results(dir: &Path) -> Vec<(String, String)> {
    common::run_folder::run_results(dir, true)
}

fn generations_done(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("generations.csv"))
        .map(|t| t.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

#[test]
fn slurm_array_task_id_picks_the_run_folder() {
    let t = tempfile::tempdir().unwrap();
    let o = modevo()
        .args(["run", "--config", TINY, "--quiet", "--out"])
        .arg(t.path().join("a"))
        .env("SLURM_ARRAY_TASK_ID", "2")
        .output()
        .unwrap();
    ok(&o);
    let names: Vec<_> = std::fs::read_dir(t.path().join("a"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(names, ["run_002"]);
    let info = std::fs::read_to_string(t.path().join("a/run_002/run.json")).unwrap();
    assert!(info.contains("\"run_index\": 2,"), "{info}");
    ok(&run_tiny(&t.path().join("b"), &["--array-index", "2"]));
    assert_eq!(
        results(&t.path().join("a/run_002")),
        results(&t.path().join("b/run_002"))
    );

    let o = modevo()
        .args(["run", "--config", TINY, "--out"])
        .arg(t.path().join("c"))
        .env("SLURM_ARRAY_TASK_ID", "3")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("array index 3 is out of range"), "{err}");
}

#[test]
fn a_repeated_run_on_a_finished_folder_changes_nothing() {
    let t = tempfile::tempdir().unwrap();
    ok(&run_tiny(t.path(), &["--array-index", "0"]));
    let before = results(&t.path().join("run_000"));
    ok(&run_tiny(t.path(), &["--array-index", "0"]));
    assert_eq!(results(&t.path().join("run_000")), before);
}

#[test]
fn sigterm_checkpoints_and_the_continued_run_is_identical() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("run_001");
    let args = ["--array-index", "1", "--generations", "12"];
    let mut child = modevo()
        .args(["run", "--config", TINY, "--quiet", "--out"])
        .arg(t.path())
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while generations_done(&dir) < 3 {
        assert!(Instant::now() < deadline, "no generation 2 after 120 s");
        assert!(child.try_wait().unwrap().is_none(), "ended before SIGTERM");
        std::thread::sleep(Duration::from_millis(20));
    }
    let kill = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    // Exit 2: interrupted after a checkpoint (a kill would be a signal, no code).
    assert_eq!(o.status.code(), Some(2), "{out}\n{err}");
    assert!(out.contains("interrupted after generation"), "{out}");
    let stopped_at = generations_done(&dir) - 1;
    assert!(stopped_at < 12, "stopped at generation {stopped_at}");
    assert!(!dir.join("final_front.json").exists());

    let o = run_tiny(t.path(), &args);
    ok(&o);
    let r = t.path().join("reference");
    ok(&run_tiny(&r, &args));
    assert_eq!(results(&dir), results(&r.join("run_001")));
}

#[test]
fn status_reads_run_folders_as_text_and_json() {
    let t = tempfile::tempdir().unwrap();
    ok(&run_tiny(t.path(), &["--array-index", "0"]));
    // Run 1 as if stopped before its end: 2 of its 4 generations done, no final files.
    ok(&run_tiny(
        t.path(),
        &["--array-index", "1", "--generations", "2"],
    ));
    let d1 = t.path().join("run_001");
    std::fs::remove_file(d1.join("final_front.json")).unwrap();
    let p = d1.join("config.toml");
    let config = std::fs::read_to_string(&p).unwrap();
    assert!(config.contains("generations = 2\n"));
    std::fs::write(&p, config.replace("generations = 2\n", "generations = 4\n")).unwrap();

    let text = ok(&modevo().arg("status").arg(t.path()).output().unwrap());
    assert!(
        text.contains("1 of 2 runs finished; 6/8 generations (75%)"),
        "{text}"
    );
    let rows: Vec<&str> = text.lines().filter(|l| l.starts_with("run_")).collect();
    assert_eq!(rows.len(), 2, "{text}");
    assert!(
        rows[0].contains("4/4") && rows[0].contains("finished"),
        "{text}"
    );
    assert!(
        rows[1].contains("2/4") && rows[1].contains("unfinished"),
        "{text}"
    );

    let json = ok(&modevo()
        .args(["status", "--json"])
        .arg(t.path())
        .output()
        .unwrap());
    let v: serde_json::Value = serde_json::from_str(&json).expect("one JSON object");
    assert_eq!(v["runs"], 2);
    assert_eq!(v["finished"], 1);
    let r = &v["run_states"][1];
    assert_eq!(r["run_index"], 1);
    assert_eq!(r["generation"], 2);
    assert_eq!(r["generations"], 4);
    assert_eq!(r["finished"], false);
    assert!(r["best_dis"].as_f64().unwrap().is_finite());
    assert!(r["best_rem"].as_f64().unwrap().is_finite());
    assert!(r["checkpoint_time"].as_str().unwrap().ends_with('Z'));
    assert!(r["checkpoint_age_s"].as_f64().unwrap() >= 0.0);

    // One run folder on its own works too.
    let one = ok(&modevo().arg("status").arg(&d1).output().unwrap());
    assert!(one.contains("0 of 1 runs finished"), "{one}");
}

#[test]
fn status_of_a_folder_without_runs_is_a_clear_error() {
    let t = tempfile::tempdir().unwrap();
    for (dir, needle) in [
        (t.path().to_owned(), "nor an experiment folder"),
        (t.path().join("missing"), "does not exist"),
    ] {
        let o = modevo().arg("status").arg(&dir).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(err.contains(needle) && !err.contains("panicked"), "{err}");
    }
}

fn scripts() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/slurm")
}

#[test]
fn slurm_scripts_parse() {
    for s in [
        "experiment.sbatch",
        "submit.sh",
        "local-cluster.sh",
        "test-cluster.sh",
    ] {
        let o = Command::new("bash")
            .arg("-n")
            .arg(scripts().join(s))
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{s}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

/// submit.sh with a stand-in `sbatch` that records its arguments; returns them.
fn submit(args: &[&str]) -> Vec<String> {
    let t = tempfile::tempdir().unwrap();
    let bin = t.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    let record = t.path().join("sbatch-args");
    std::fs::write(
        bin.join("sbatch"),
        format!(
            "#!/bin/sh\nprintf '%s\\n' \"$@\" > '{}'\necho '4242;cluster'\n",
            record.display()
        ),
    )
    .unwrap();
    Command::new("chmod")
        .arg("+x")
        .arg(bin.join("sbatch"))
        .status()
        .unwrap();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap());
    let o = Command::new("bash")
        .arg(scripts().join("submit.sh"))
        .args(args)
        .env("PATH", path)
        .env("MODEVO", env!("CARGO_BIN_EXE_modevo"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert_eq!(ok(&o).trim(), "4242", "submit.sh prints the job id");
    std::fs::read_to_string(record)
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect()
}

#[test]
fn submit_sets_the_array_from_the_config() {
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("exp");
    let out_s = out.to_str().unwrap();
    let a = submit(&[TINY, out_s, "--time=10", "--", "--generations", "7"]);
    let manifest = env!("CARGO_MANIFEST_DIR");
    assert!(a.contains(&"--array=0-2".to_owned()), "{a:?}");
    assert!(a.contains(&"--time=10".to_owned()), "{a:?}");
    assert!(a.contains(&format!("--chdir={out_s}")), "{a:?}");
    assert!(a
        .iter()
        .any(|x| x.starts_with("--output=") && x.contains("/slurm/")));
    let n = a.len();
    assert!(
        a[n - 5].ends_with("scripts/slurm/experiment.sbatch"),
        "{a:?}"
    );
    assert_eq!(a[n - 4], format!("{manifest}/{TINY}"));
    assert_eq!(a[n - 3], out_s);
    assert_eq!(a[n - 2..], ["--generations", "7"]);
    assert!(out.join("slurm").is_dir());

    let a = submit(&["configs/paper.toml", out_s]);
    assert!(a.contains(&"--array=0-24".to_owned()), "{a:?}");
    let a = submit(&[TINY, out_s, "--array=1,2"]);
    assert!(a.contains(&"--array=1,2".to_owned()), "{a:?}");
    assert!(!a.iter().any(|x| x == "--array=0-2"), "{a:?}");
}

#[test]
fn the_batch_script_runs_a_task_outside_slurm() {
    let t = tempfile::tempdir().unwrap();
    let o = Command::new("bash")
        .arg(scripts().join("experiment.sbatch"))
        .arg(TINY)
        .arg(t.path())
        .env("MODEVO", env!("CARGO_BIN_EXE_modevo"))
        .env("SLURM_ARRAY_TASK_ID", "1")
        .env("SLURM_CPUS_PER_TASK", "1")
        .output()
        .unwrap();
    let out = ok(&o);
    assert!(out.contains("run finished"), "{out}");
    assert!(t.path().join("run_001/final_front.json").exists());
    assert!(!t.path().join("run_000").exists());
}
