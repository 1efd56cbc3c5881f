//! Resume against damaged history: every way a history file can lose or break a row ends
//! in a resume identical to an uninterrupted run or in a clear refusal that changes
//! nothing — never in a silent continuation (docs/runs.md, "Checkpoints and resume").
//! And kill -9 at random moments of `run`, `resume` and `repertoire`, generation 0
//! included, resumes to the files of an uninterrupted run.

mod common;

use common::cli::{kill_after, modevo, text};
use common::run_folder::{full_run, run_results, tiny, TINY_TOML};
use modevo::experiment::{Run, RunStatus};
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap()
}

/// Every file of a folder with its bytes, to show that a refusal changed nothing.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut v: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .filter(|e| e.path().is_file())
        .map(|e| (e.path(), std::fs::read(e.path()).unwrap()))
        .collect();
    v.sort();
    v
}

/// The tiny run stopped after `generations` generations, as a kill after that checkpoint
/// leaves it.
fn stopped_after(dir: &Path, generations: usize) {
    let mut run = Run::create(&tiny(), 0, dir).unwrap();
    for g in 1..=generations {
        assert_eq!(
            run.advance(&AtomicBool::new(true), |_| {}).unwrap(),
            RunStatus::Interrupted(g)
        );
    }
}

/// Rewrites `dir/name` through `edit` of its lines (each without its newline).
fn edit_lines(dir: &Path, name: &str, edit: impl FnOnce(&mut Vec<String>)) {
    let p = dir.join(name);
    let mut lines: Vec<String> = read(&p).lines().map(str::to_owned).collect();
    edit(&mut lines);
    let mut text = lines.join("\n");
    text.push('\n');
    std::fs::write(&p, text).unwrap();
}

/// Cuts the last line of `dir/name` in the middle (no newline after it).
fn cut_last_line(dir: &Path, name: &str) {
    let p = dir.join(name);
    let text = read(&p);
    let body = text.trim_end_matches('\n');
    let start = body.rfind('\n').map_or(0, |i| i + 1);
    let cut = start + (body.len() - start) / 2;
    std::fs::write(&p, &text[..cut]).unwrap();
}

/// Cuts line `k` (0-based) in the middle, keeping the lines after it.
fn cut_line(dir: &Path, name: &str, k: usize) {
    edit_lines(dir, name, |l| {
        let n = l[k].len() / 2;
        l[k].truncate(n);
    });
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Expect {
    /// Resume repairs it: the run ends identical to an uninterrupted one.
    Repaired,
    /// Resume refuses, naming this text (the file and the line), and changes nothing.
    Refused(&'static str),
}
use Expect::*;

type Damage = fn(&Path);

/// The history damage an outside tester found resumed silently, and the neighbours of
/// each: (name, damage, outcome). The run is checkpointed at generation 2.
fn cases() -> Vec<(&'static str, Damage, Expect)> {
    const G: &str = "generations.csv";
    const F: &str = "fronts.jsonl";
    const C: &str = "costs.jsonl";
    vec![
        (
            "csv: last row cut mid-row",
            |d| cut_last_line(d, G),
            Repaired,
        ),
        (
            "csv: last row lost",
            |d| edit_lines(d, G, |l| drop(l.pop())),
            Repaired,
        ),
        (
            "csv: deleted",
            |d| std::fs::remove_file(d.join(G)).unwrap(),
            Refused("generations.csv is missing"),
        ),
        (
            "csv: header lost",
            |d| edit_lines(d, G, |l| drop(l.remove(0))),
            Refused("generations.csv, line 1"),
        ),
        (
            "csv: a middle row lost",
            |d| edit_lines(d, G, |l| drop(l.remove(2))),
            Refused("generations.csv, line 3: generation 2 where generation 1 was expected"),
        ),
        (
            "csv: a middle row cut",
            |d| cut_line(d, G, 2),
            Refused("generations.csv, line 3"),
        ),
        (
            "csv: a row duplicated",
            |d| edit_lines(d, G, |l| l.insert(2, l[1].clone())),
            Refused("generations.csv, line 3: generation 0 where generation 1 was expected"),
        ),
        (
            "csv: a torn row past the checkpoint",
            |d| {
                let p = d.join(G);
                std::fs::write(&p, read(&p) + "3,1").unwrap()
            },
            Repaired,
        ),
        ("fronts: last line cut", |d| cut_last_line(d, F), Repaired),
        (
            "fronts: last line lost",
            |d| edit_lines(d, F, |l| drop(l.pop())),
            Repaired,
        ),
        (
            "fronts: deleted",
            |d| std::fs::remove_file(d.join(F)).unwrap(),
            Refused("fronts.jsonl is missing"),
        ),
        (
            "fronts: first line lost",
            |d| edit_lines(d, F, |l| drop(l.remove(0))),
            Refused("fronts.jsonl, line 1"),
        ),
        (
            "fronts: first line cut",
            |d| cut_line(d, F, 0),
            Refused("fronts.jsonl, line 1: not a front line"),
        ),
        ("costs: last line cut", |d| cut_last_line(d, C), Repaired),
        (
            "costs: last line lost",
            |d| edit_lines(d, C, |l| drop(l.pop())),
            Repaired,
        ),
        (
            "costs: deleted",
            |d| std::fs::remove_file(d.join(C)).unwrap(),
            Refused("costs.jsonl is missing"),
        ),
        (
            "costs: first line lost",
            |d| edit_lines(d, C, |l| drop(l.remove(0))),
            Refused("costs.jsonl, line 1: generation 1 where generation 0 was expected"),
        ),
        (
            "costs: a line past the checkpoint cut",
            |d| {
                let p = d.join(C);
                std::fs::write(&p, read(&p) + "{\"generation\":3,\"rob").unwrap()
            },
            Repaired,
        ),
    ]
}

#[test]
fn damaged_history_is_repaired_exactly_or_refused_without_change() {
    let t = tempfile::tempdir().unwrap();
    let reference = t.path().join("reference");
    full_run(&tiny(), &reference);
    let expected = run_results(&reference, true);
    let base = t.path().join("base");
    stopped_after(&base, 2);
    for (k, (name, damage, expect)) in cases().into_iter().enumerate() {
        let dir = t.path().join(format!("case_{k:02}"));
        std::fs::create_dir(&dir).unwrap();
        for (p, bytes) in snapshot(&base) {
            std::fs::write(dir.join(p.file_name().unwrap()), bytes).unwrap();
        }
        damage(&dir);
        let before = snapshot(&dir);
        if expect == Repaired {
            // Until resume repairs it, the report refuses a history that lacks what the
            // checkpoint holds (rows past the checkpoint are what a run being written has).
            let report = modevo::report::load_run(&dir);
            if name.contains("past the checkpoint") {
                assert!(report.is_ok(), "{name}: {:?}", report.err());
            } else {
                let e = report.expect_err("report refuses").to_string();
                assert!(e.contains("lacks generation 2"), "{name}: {e}");
            }
        }
        match (Run::open(&dir), expect) {
            (Ok((mut run, warning)), Repaired) => {
                if warning.is_some() {
                    // What it continues from is on disk too.
                    let ck = modevo::experiment::history::checkpoint_generation(
                        &dir.join("checkpoint.json"),
                    );
                    assert_eq!(ck, Some(run.checkpoint.generation), "{name}");
                }
                let status = run.advance(&AtomicBool::new(false), |_| {}).unwrap();
                assert_eq!(status, RunStatus::Finished, "{name}");
                assert!(
                    run_results(&dir, true) == expected,
                    "{name}: resumed files differ from an uninterrupted run"
                );
            }
            (Err(e), Refused(needle)) => {
                let e = e.to_string();
                assert!(e.contains(needle), "{name}: {e}");
                assert!(e.contains("nothing was changed"), "{name}: {e}");
                assert!(
                    snapshot(&dir) == before,
                    "{name}: the refusal changed files"
                );
                // status and report see it too.
                let o = modevo(&["status", dir.to_str().unwrap()]);
                let (out, err) = text(&o);
                assert_eq!(o.status.code(), Some(2), "{name}: {out}{err}");
                assert!(
                    out.contains("unreadable") || out.contains("damaged"),
                    "{out}"
                );
                let e = modevo::report::load_run(&dir).unwrap_err().to_string();
                assert!(e.contains(needle.split(',').next().unwrap()), "{name}: {e}");
            }
            (Ok(_), Refused(_)) => panic!("{name}: resumed a damaged history"),
            (Err(e), Repaired) => panic!("{name}: refused: {e}"),
        }
    }
}

#[test]
fn a_run_stopped_before_its_first_checkpoint_starts_over() {
    let t = tempfile::tempdir().unwrap();
    let reference = t.path().join("reference");
    full_run(&tiny(), &reference);
    // Before the first checkpoint: run.json, config.toml, the headers, maybe a torn row.
    let dir = t.path().join("killed");
    std::fs::create_dir(&dir).unwrap();
    for f in ["run.json", "config.toml"] {
        std::fs::copy(reference.join(f), dir.join(f)).unwrap();
    }
    let header = read(&reference.join("generations.csv"));
    let header = header.lines().next().unwrap();
    std::fs::write(dir.join("generations.csv"), format!("{header}\n0,4,0.1")).unwrap();
    std::fs::write(dir.join("fronts.jsonl"), "").unwrap();
    let (mut run, warning) = Run::open(&dir).unwrap();
    assert!(warning.unwrap().contains("generation 0 over"));
    run.advance(&AtomicBool::new(false), |_| {}).unwrap();
    assert!(run_results(&dir, true) == run_results(&reference, true));
    // Checkpointed at generation 0, its row lost: also started over.
    let dir = t.path().join("row_lost");
    stopped_after(&dir, 0);
    edit_lines(&dir, "generations.csv", |l| drop(l.pop()));
    let (mut run, warning) = Run::open(&dir).unwrap();
    let w = warning.unwrap();
    assert!(
        w.contains("generations.csv holds no generation: started generation 0 over"),
        "{w}"
    );
    run.advance(&AtomicBool::new(false), |_| {}).unwrap();
    assert!(run_results(&dir, true) == run_results(&reference, true));
}

// ------------------------------------------------------------------ kill -9, for real

/// A config whose generations take a fraction of a second each, so that kills land in
/// every phase: 6 robots, 6 generations.
fn kill_config(dir: &Path) -> PathBuf {
    let p = dir.join("kill.toml");
    let toml = TINY_TOML
        .replace("population = 4", "population = 6")
        .replace("generations = 3", "generations = 6");
    std::fs::write(&p, toml).unwrap();
    p
}

fn ok(args: &[&str]) {
    let o = modevo(args);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{args:?}: {out}{err}");
}

#[test]
fn kill_9_at_random_moments_resumes_to_the_uninterrupted_files() {
    let t = tempfile::tempdir().unwrap();
    let config = kill_config(t.path());
    let c = config.to_str().unwrap();
    let reference = t.path().join("reference");
    let r = reference.to_str().unwrap();
    let start = std::time::Instant::now();
    ok(&[
        "run",
        "--config",
        c,
        "--out",
        r,
        "--quiet",
        "--threads",
        "1",
    ]);
    let whole = start.elapsed();
    let expected = run_results(&reference.join("run_000"), true);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(25);
    // Six runs, each killed twice (once in `run`, once in `resume`), at random moments
    // over the whole run's length: generation 0 is in the first tenth.
    let mut kills = 0;
    for k in 0..6 {
        let out = t.path().join(format!("killed_{k}"));
        let o = out.to_str().unwrap();
        let first = whole.mul_f64(rng.random_range(0.02..0.6));
        if !kill_after(&["run", "--config", c, "--out", o, "--threads", "1"], first) {
            kills += 1;
        }
        let second = whole.mul_f64(rng.random_range(0.02..0.5));
        // Alternate the two ways back: `resume`, and the same `run` again (a requeue).
        let again: Vec<&str> = if k % 2 == 0 {
            vec!["resume", o, "--threads", "1"]
        } else {
            vec!["run", "--config", c, "--out", o, "--threads", "1"]
        };
        if out.join("run_000").exists() && !kill_after(&again, second) {
            kills += 1;
        }
        let mut finish = again.clone();
        finish.push("--quiet");
        ok(&finish);
        assert!(
            run_results(&out.join("run_000"), true) == expected,
            "run {k} (killed after {first:?} and {second:?}) differs from the uninterrupted run"
        );
    }
    assert!(kills >= 10, "only {kills} kills landed before the end");
}

#[test]
fn kill_9_of_a_repertoire_resumes_to_the_uninterrupted_files() {
    let t = tempfile::tempdir().unwrap();
    let genome = "tests/golden/walker_genome.json";
    // Short trials, so that a repertoire takes seconds.
    let config = t.path().join("short.toml");
    std::fs::write(&config, "[evaluation]\nsettle_time = 0.5\nduration = 2.0\n").unwrap();
    let config = config.to_str().unwrap().to_owned();
    let args = |out: &str| -> Vec<String> {
        [
            "repertoire",
            genome,
            "--config",
            &config,
            "--out",
            out,
            "--evaluations",
            "160",
            "--batch",
            "16",
            "--initial",
            "32",
            "--threads",
            "1",
            "--quiet",
        ]
        .map(String::from)
        .to_vec()
    };
    let reference = t.path().join("reference");
    let a = args(reference.to_str().unwrap());
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let start = std::time::Instant::now();
    ok(&a);
    let whole = start.elapsed();
    let strip = |dir: &Path| -> Vec<String> {
        // progress.csv without its wall-time column, and the archive and checkpoint.
        let mut v: Vec<String> = read(&dir.join("progress.csv"))
            .lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_owned())
            .collect();
        v.push(read(&dir.join("archive.csv")));
        v.push(read(&dir.join("repertoire.json")));
        v
    };
    let expected = strip(&reference);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(26);
    let mut kills = 0;
    for k in 0..3 {
        let out = t.path().join(format!("killed_{k}"));
        let a = args(out.to_str().unwrap());
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        for _ in 0..2 {
            if !kill_after(&a, whole.mul_f64(rng.random_range(0.05..0.7))) {
                kills += 1;
            }
        }
        ok(&a);
        assert!(
            strip(&out) == expected,
            "repertoire {k} differs after its kills"
        );
    }
    assert!(kills >= 4, "only {kills} kills landed before the end");
}

#[test]
fn two_repertoires_in_one_folder_at_once_are_refused() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("rep");
    let d = d.to_str().unwrap();
    let a = [
        "repertoire",
        "tests/golden/walker_genome.json",
        "--out",
        d,
        "--evaluations",
        "4096",
        "--threads",
        "1",
        "--quiet",
    ];
    let mut first = Command::new(env!("CARGO_BIN_EXE_modevo"))
        .args(a)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the first holds the folder (its lock file exists once it has it).
    let lock = Path::new(d).join("lock");
    for _ in 0..200 {
        if lock.exists() {
            break;
        }
        std::thread::sleep(Duration::from_millis(25));
    }
    std::thread::sleep(Duration::from_millis(200));
    let o = modevo(&a);
    let _ = first.kill();
    let _ = first.wait();
    common::cli::assert_clean_failure(&o, "in use by another modevo process");
}

#[test]
fn an_empty_config_toml_is_named_not_the_checkpoint() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("run");
    stopped_after(&dir, 1);
    let (mut run, _) = Run::open(&dir).unwrap();
    let e = run.set_generations(usize::MAX).unwrap_err().to_string();
    assert!(e.contains("above modevo's limit"), "{e}");
    drop(run);
    std::fs::write(dir.join("config.toml"), "\n").unwrap();
    let before = snapshot(&dir);
    let e = Run::open(&dir).err().expect("refused").to_string();
    assert!(e.contains("config.toml: is empty"), "{e}");
    assert!(!e.contains("checkpoint"), "{e}");
    assert!(snapshot(&dir) == before);
}

// ---------------------------------------------------------------------------------------
// Records nobody can change silently (docs/runs.md, "What is checked on resume").

/// Changes one digit of the first number after `after` in `dir/name` (to another digit).
fn change_digit(dir: &Path, name: &str, after: &str) {
    let p = dir.join(name);
    let mut text = read(&p).into_bytes();
    let start = String::from_utf8_lossy(&text)
        .find(after)
        .unwrap_or_else(|| panic!("{after:?} in {name}"))
        + after.len();
    let k = (start..text.len())
        .find(|&k| text[k].is_ascii_digit() && text[k] != b'0')
        .unwrap();
    text[k] = if text[k] == b'7' { b'3' } else { b'7' };
    std::fs::write(&p, text).unwrap();
}

/// Replaces the line of `config.toml` that sets `key` by `line`.
fn set_line(dir: &Path, key: &str, line: &str) {
    edit_lines(dir, "config.toml", |l| {
        let k = l.iter().position(|x| x.starts_with(key)).unwrap();
        l[k] = line.into();
    })
}

/// The tiny run finished, through the CLI, in `dir`.
fn finished_run(root: &Path, name: &str) -> PathBuf {
    let config = root.join("tiny.toml");
    std::fs::write(&config, TINY_TOML).unwrap();
    let out = root.join(name);
    let o = modevo(
        &["run", "--config", &config.display().to_string(), "--out"]
            .into_iter()
            .chain([out.to_str().unwrap(), "--quiet"])
            .collect::<Vec<_>>(),
    );
    assert!(o.status.success(), "{:?}", text(&o));
    out.join("run_000")
}

#[test]
fn edits_of_valid_values_are_refused_naming_the_file_and_nothing_changes() {
    let t = tempfile::tempdir().unwrap();
    let base = finished_run(t.path(), "base");
    type Edit = (&'static str, fn(&Path), &'static str);
    let edits: [Edit; 9] = [
        (
            "duration",
            |d| set_line(d, "duration", "duration = 0.9"),
            "`evaluation.duration` is 0.9, the run was started with 1.0",
        ),
        (
            "timestep",
            |d| set_line(d, "timestep", "timestep = 0.001"),
            "`physics.timestep` is 0.001",
        ),
        (
            "checkpoint",
            |d| change_digit(d, "checkpoint.json", "\"dis\":"),
            "checkpoint.json: its contents are not the ones digests.json records",
        ),
        (
            "csv",
            |d| change_digit(d, "generations.csv", "\n1,"),
            "generations.csv: its lines of generations 0 to 3",
        ),
        (
            "fronts",
            |d| change_digit(d, "fronts.jsonl", "\"rem\":"),
            "fronts.jsonl: its lines of generations 0 to 3",
        ),
        (
            "costs",
            |d| change_digit(d, "costs.jsonl", "\"runs_simulated\":"),
            "costs.jsonl: its lines of generations 0 to 3",
        ),
        (
            "digests",
            |d| change_digit(d, "digests.json", "\"generation\":"),
            "digests.json: its contents do not match its digest",
        ),
        (
            "digests gone",
            |d| std::fs::remove_file(d.join("digests.json")).unwrap(),
            "digests.json is missing",
        ),
        (
            "engine",
            |d| {
                let p = d.join("run.json");
                std::fs::write(
                    &p,
                    read(&p).replace("\"engine_version\": \"2.2", "\"engine_version\": \"2.1"),
                )
                .unwrap();
            },
            "the run was started on mujoco 2.1",
        ),
    ];
    for (what, edit, needle) in edits {
        let dir = t.path().join(what.replace(' ', "_"));
        copy_dir(&base, &dir);
        edit(&dir);
        let before = snapshot(&dir);
        let d = dir.to_str().unwrap();
        let o = modevo(&["resume", d, "--generations", "4", "--quiet"]);
        common::cli::assert_clean_failure(&o, needle);
        assert!(
            text(&o).1.contains("--accept-edits"),
            "{what}: {:?}",
            text(&o)
        );
        assert_eq!(
            snapshot(&dir),
            before,
            "{what}: the refusal changed the folder"
        );
        let o = modevo(&["status", d]);
        assert_eq!(o.status.code(), Some(2), "{what}: {:?}", text(&o));
        assert!(text(&o).0.contains(needle), "{what}: {:?}", text(&o));
        let o = modevo(&["report", d, "--out", &format!("{d}/report")]);
        common::cli::assert_clean_failure(&o, needle);
    }
}

#[test]
fn accepted_edits_continue_and_are_recorded_for_status_and_the_report() {
    let t = tempfile::tempdir().unwrap();
    let dir = finished_run(t.path(), "run");
    set_line(&dir, "duration", "duration = 0.9");
    let d = dir.to_str().unwrap();
    let o = modevo(&[
        "resume",
        d,
        "--generations",
        "4",
        "--accept-edits",
        "--quiet",
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    let info = read(&dir.join("run.json"));
    assert!(
        info.contains("amendments") && info.contains("`evaluation.duration` is 0.9"),
        "{info}"
    );
    // Sealed anew: a plain resume and status accept it now, and say what was amended.
    let o = modevo(&["resume", d, "--generations", "5", "--quiet"]);
    assert!(o.status.success(), "{:?}", text(&o));
    let o = modevo(&["status", d]);
    let (out, _) = text(&o);
    assert!(
        o.status.success() && out.contains("amended:") && out.contains("evaluation.duration"),
        "{out}"
    );
    let rep = t.path().join("report");
    let o = modevo(&["report", d, "--out", rep.to_str().unwrap()]);
    assert!(o.status.success(), "{:?}", text(&o));
    let md = read(&rep.join("summary.md"));
    assert!(
        md.contains("## Records amended") && md.contains("evaluation.duration"),
        "{md}"
    );
}

#[test]
fn both_checkpoints_deleted_recompute_the_run_and_keep_its_history() {
    let t = tempfile::tempdir().unwrap();
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    full_run(&tiny(), &a);
    stopped_after(&b, 2);
    let csv_before = read(&b.join("generations.csv"));
    std::fs::remove_file(b.join("checkpoint.json")).unwrap();
    std::fs::remove_file(b.join("checkpoint.prev.json")).unwrap();
    let o = modevo(&["status", b.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{:?}", text(&o));
    assert!(
        text(&o).0.contains("both checkpoints are missing"),
        "{:?}",
        text(&o)
    );
    let o = modevo(&["resume", b.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{:?}", text(&o));
    assert!(
        text(&o).1.contains("both checkpoints are missing"),
        "{:?}",
        text(&o)
    );
    assert_eq!(run_results(&a, true), run_results(&b, true));
    // The recorded rows are kept as they were, wall times included.
    assert!(read(&b.join("generations.csv")).starts_with(&csv_before));
}

#[test]
fn a_replay_that_differs_from_the_history_is_refused() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("run");
    stopped_after(&dir, 2);
    change_digit(
        &dir,
        "fronts.jsonl",
        "\"generation\":1,\"index\":0,\"dis\":",
    );
    std::fs::remove_file(dir.join("checkpoint.json")).unwrap();
    std::fs::remove_file(dir.join("checkpoint.prev.json")).unwrap();
    let before = snapshot(&dir);
    let o = modevo(&["resume", dir.to_str().unwrap(), "--quiet"]);
    common::cli::assert_clean_failure(&o, "fronts.jsonl: generation 1, recomputed");
    assert_eq!(snapshot(&dir), before);
}

#[test]
fn a_kill_between_the_checkpoint_and_its_digest_resumes_identically() {
    let t = tempfile::tempdir().unwrap();
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    full_run(&tiny(), &a);
    stopped_after(&b, 1);
    let digests = read(&b.join("digests.json"));
    let (mut run, _) = Run::open(&b).unwrap();
    run.advance(&AtomicBool::new(true), |_| {}).unwrap();
    drop(run);
    // As if killed after checkpoint.json (generation 2) was written, before digests.json.
    std::fs::write(b.join("digests.json"), digests).unwrap();
    let (mut run, warning) = Run::open(&b).unwrap();
    assert!(warning
        .unwrap()
        .contains("a kill kept it from being recorded"));
    run.advance(&AtomicBool::new(false), |_| {}).unwrap();
    assert_eq!(run_results(&a, true), run_results(&b, true));
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}

#[test]
fn a_replaced_terrain_file_is_refused() {
    let t = tempfile::tempdir().unwrap();
    let map = |v: f64| {
        let rows: Vec<String> = (0..5)
            .map(|r| {
                (0..5)
                    .map(|c| format!("{}", v * (r * c) as f64))
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect();
        std::fs::write(t.path().join("map.csv"), rows.join("\n") + "\n").unwrap();
    };
    map(1.0);
    let config = t.path().join("terrain.toml");
    std::fs::write(
        &config,
        format!(
            "{TINY_TOML}\n[environment]\nterrain = \"file\"\npath = \"map.csv\"\nsize = [3, 3]\nheight = 0.002\n"
        )
        .replace("generations = 3", "generations = 1"),
    )
    .unwrap();
    let out = t.path().join("out");
    let o = modevo(&[
        "run",
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    map(2.0);
    let o = modevo(&[
        "resume",
        out.to_str().unwrap(),
        "--generations",
        "2",
        "--quiet",
    ]);
    common::cli::assert_clean_failure(
        &o,
        "the file that `environment.path` names has other contents than when the run started",
    );
}

/// `status` used to call these finished (exit 0): each is now a problem (exit 2), saying
/// what `resume` would do.
#[test]
fn status_sees_what_resume_would_refuse_or_repair() {
    let t = tempfile::tempdir().unwrap();
    let base = finished_run(t.path(), "base");
    type Case = (&'static str, fn(&Path), &'static str);
    let cases: [Case; 3] = [
        (
            "empty_config",
            |d| std::fs::write(d.join("config.toml"), "").unwrap(),
            "config.toml: is empty",
        ),
        (
            "garbage_checkpoints",
            |d| {
                std::fs::write(d.join("checkpoint.json"), "{\"gar").unwrap();
                std::fs::write(d.join("checkpoint.prev.json"), "bage").unwrap();
            },
            "no usable checkpoint",
        ),
        (
            "checkpoint_deleted",
            |d| std::fs::remove_file(d.join("checkpoint.json")).unwrap(),
            "continuing from",
        ),
    ];
    for (name, damage, needle) in cases {
        let dir = t.path().join(name);
        copy_dir(&base, &dir);
        damage(&dir);
        let o = modevo(&["status", dir.to_str().unwrap()]);
        let (out, _) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {out}");
        assert!(
            out.contains(needle) && !out.contains(" finished "),
            "{name}: {out}"
        );
    }
}

#[test]
fn an_external_task_from_the_command_line_names_the_config() {
    let t = tempfile::tempdir().unwrap();
    let config = t.path().join("external.toml");
    std::fs::write(
        &config,
        format!("{TINY_TOML}\n[task]\nkind = \"external\"\n"),
    )
    .unwrap();
    let c = config.to_str().unwrap();
    let o = modevo(&[
        "run",
        "--config",
        c,
        "--out",
        t.path().join("o").to_str().unwrap(),
    ]);
    common::cli::assert_clean_failure(&o, &format!("{c}: `task.kind` is \"external\""));
}
